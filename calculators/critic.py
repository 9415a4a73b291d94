"""The critic's action gradient ∇aQ that drives DDPG's actor, analytic beside finite differences (ch. 6)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp

#: Central differences subtract nearly equal numbers: Q(a ± h eᵢ) are shown to eight digits.
_FINE = 8


def _term(k: float, a: float, t: float) -> float:
    """½ k (a − t)²: one coordinate's share of how far Q falls below its peak c."""
    d = a - t
    return 0.5 * k * d * d


def quadratic_q(action: Sequence[float], target: Sequence[float], curvature: Sequence[float],
                c: float = 0.0) -> float:
    """Q(s, a) = c − ½ Σᵢ kᵢ (aᵢ − a*ᵢ)²: a critic whose best action is a*."""
    return c - math.fsum(_term(k, a, t) for a, t, k in zip(action, target, curvature, strict=True))


def action_grad(action: Sequence[float], target: Sequence[float], curvature: Sequence[float],
                c: float = 0.0, lr: float = 0.1, h: float = 1e-4) -> Derivation:
    """∇aQ = k ⊙ (a* − a) analytically and by central differences, and the actor's step along it.

    Q is a sum over coordinates, so Q(a ± h eᵢ) is Q(a) with one term swapped: n central
    differences cost O(n) evaluations of a term, not n evaluations of all n terms.
    """
    action = checks.vector("action", action)
    target = checks.vector("target", target)
    curvature = checks.vector("curvature", curvature)
    checks.same_length(("action", "target", "curvature"), action, target, curvature)
    if any(k <= 0 for k in curvature):
        raise checks.CalcInputError("curvature", "every kᵢ must be > 0 (the critic has one peak)")
    c = checks.finite("c", c)
    lr = checks.positive("lr", lr)
    h = checks.positive("h", h)
    sources = {"action": action, "target": target, "curvature": curvature, "c": c, "lr": lr}
    terms = checks.all_fit("½kᵢ(aᵢ − a*ᵢ)²", map(_term, curvature, action, target), sources)
    shortfall = checks.total("½Σ kᵢ(aᵢ − a*ᵢ)²", terms, sources)
    q = checks.fits("Q(s,a)", c - shortfall, sources)
    analytic = checks.all_fit("∇aQ = k ⊙ (a* − a)",
                              (k * (t - a) for a, t, k in zip(action, target, curvature, strict=True)),
                              sources)
    steps: list[Step] = [Step("q_value", "critic at the actor's action", "Q(s,a) = c − ½Σ kᵢ(aᵢ − a*ᵢ)²",
                              f"a = {fmt(tuple(action))}", q)]
    fd = []
    for i, (a, t, k) in enumerate(zip(action, target, curvature, strict=True)):
        # Q(a ± h eᵢ) = c − (½Σ kⱼ(aⱼ − a*ⱼ)² − term i + term i moved by ±h)
        q_up = c - checks.total("Q(a + h eᵢ)", (shortfall, -terms[i], _term(k, a + h, t)), sources)
        q_down = c - checks.total("Q(a − h eᵢ)", (shortfall, -terms[i], _term(k, a - h, t)), sources)
        fd.append(checks.fits("a central difference of Q", (q_up - q_down) / (2 * h), sources))
        steps.append(Step(f"analytic_{i + 1}", f"∂Q/∂a{i + 1}, analytic", f"k{i + 1}(a*{i + 1} − a{i + 1})",
                          f"{fmt(k)} × ({fmt(t)} − {fmtp(a)})", analytic[i]))
        steps.append(Step(f"fd_{i + 1}", f"∂Q/∂a{i + 1}, central difference",
                          "(Q(a + h eᵢ) − Q(a − h eᵢ)) / 2h",
                          f"({fmt(q_up, digits=_FINE)} − {fmtp(q_down, digits=_FINE)}) / (2 × {fmt(h)})", fd[-1]))
    diff = checks.fits("the disagreement", max(abs(x - y) for x, y in zip(analytic, fd, strict=True)),
                       sources)
    nxt = checks.all_fit("a + η∇aQ", (a + lr * g for a, g in zip(action, analytic, strict=True)),
                         sources)
    q_next = checks.fits("Q(s, a + η∇aQ)", c - checks.total(
        "Q(s, a + η∇aQ)", map(_term, curvature, nxt, target), sources), sources)
    steps += [
        Step("analytic", "∇aQ, analytic", "k ⊙ (a* − a)", "", tuple(analytic)),
        Step("finite_difference", "∇aQ, central differences", f"h = {fmt(h)}", "", tuple(fd)),
        Step("max_difference", "largest disagreement", "maxᵢ |analytic − numeric|", "", diff,
             display=fmt(diff, digits=3)),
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
