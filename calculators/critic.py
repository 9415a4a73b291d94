"""The critic's action gradient ∇aQ that drives DDPG's actor, analytic beside finite differences (ch. 6)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp


def _fine(x: float, paren: bool = False) -> str:
    """Eight significant digits: central differences subtract nearly equal numbers."""
    text = f"{x:.8g}".replace("-", "−")
    return f"({text})" if paren and x < 0 else text


def quadratic_q(action: Sequence[float], target: Sequence[float], curvature: Sequence[float],
                c: float = 0.0) -> float:
    """Q(s, a) = c − ½ Σᵢ kᵢ (aᵢ − a*ᵢ)²: a critic whose best action is a*."""
    return c - 0.5 * math.fsum(k * (a - t) ** 2 for a, t, k in zip(action, target, curvature,
                                                                     strict=True))


def action_grad(action: Sequence[float], target: Sequence[float], curvature: Sequence[float],
                c: float = 0.0, lr: float = 0.1, h: float = 1e-4) -> Derivation:
    """∇aQ = k ⊙ (a* − a) analytically and by central differences, and the actor's step along it."""
    action = checks.vector("action", action)
    target = checks.vector("target", target)
    curvature = checks.vector("curvature", curvature)
    checks.same_length(("action", "target", "curvature"), action, target, curvature)
    if any(k <= 0 for k in curvature):
        raise checks.CalcInputError("curvature", "every kᵢ must be > 0 (the critic has one peak)")
    c = checks.finite("c", c)
    lr = checks.positive("lr", lr)
    h = checks.positive("h", h)
    q = quadratic_q(action, target, curvature, c)
    analytic = [k * (t - a) for a, t, k in zip(action, target, curvature, strict=True)]
    steps: list[Step] = [Step("q_value", "critic at the actor's action", "Q(s,a) = c − ½Σ kᵢ(aᵢ − a*ᵢ)²",
                              f"a = {fmt(tuple(action))}", q)]
    fd = []
    for i in range(len(action)):
        up = list(action)
        down = list(action)
        up[i] += h
        down[i] -= h
        q_up, q_down = quadratic_q(up, target, curvature, c), quadratic_q(down, target, curvature, c)
        fd.append((q_up - q_down) / (2 * h))
        steps.append(Step(f"analytic_{i + 1}", f"∂Q/∂a{i + 1}, analytic", f"k{i + 1}(a*{i + 1} − a{i + 1})",
                          f"{fmt(curvature[i])} × ({fmt(target[i])} − {fmtp(action[i])})", analytic[i]))
        steps.append(Step(f"fd_{i + 1}", f"∂Q/∂a{i + 1}, central difference",
                          "(Q(a + h eᵢ) − Q(a − h eᵢ)) / 2h",
                          f"({_fine(q_up)} − {_fine(q_down, True)}) / (2 × {fmt(h)})", fd[-1]))
    diff = max(abs(x - y) for x, y in zip(analytic, fd, strict=True))
    nxt = [a + lr * g for a, g in zip(action, analytic, strict=True)]
    q_next = quadratic_q(nxt, target, curvature, c)
    steps += [
        Step("analytic", "∇aQ, analytic", "k ⊙ (a* − a)", "", tuple(analytic)),
        Step("finite_difference", "∇aQ, central differences", f"h = {fmt(h)}", "", tuple(fd)),
        Step("max_difference", "largest disagreement", "maxᵢ |analytic − numeric|", "", diff,
             display=f"{diff:.2e}"),
        Step("next_action", "the action after one actor step", "a + η ∇aQ",
             f"{fmt(tuple(action))} + {fmtp(lr)} × {fmtp(tuple(analytic))}", tuple(nxt)),
        Step("q_next", "critic at the new action", "Q(s, a + η∇aQ)", "", q_next),
    ]
    meaning = (f"The critic says: move the action along {fmt(tuple(analytic))}. One step of size "
               f"{fmt(lr)} raises Q from {fmt(q)} to {fmt(q_next)}; DDPG's actor gets this signal "
               "through the chain rule ∇aQ · ∇θμθ(s).")
    inputs = {"action": tuple(action), "target": tuple(target), "curvature": tuple(curvature),
              "c": c, "lr": lr}
    return Derivation("action-grad", "The critic's action gradient", inputs, tuple(steps), "analytic",
                      meaning)
