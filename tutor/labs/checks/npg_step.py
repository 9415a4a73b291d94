"""Cases of the `npg-step` lab: chapter 2's example, F = I, a 3×3 Fisher, a tiny δ, random
positive-definite F. Expected values are ``calculators.npg``'s natural direction, TRPO's step
size (the chapter's α) and step.
"""

from __future__ import annotations

import math

import calculators as calc
from tutor.labs.checks import RANDOM_CASES, dot, make, matvec, rng


def _expected(a):
    d = calc.npg(a["F"], a["g"], a["delta"])
    return list(d.value("natural")), d.value("max_step"), list(d.value("trpo_step"))


def _step(direction, alpha_of):
    """A mistaken step: x from ``direction``, α from ``alpha_of(x)``, step α·x."""
    def model(a):
        x = direction(a)
        alpha = alpha_of(a, x)
        return x, alpha, [alpha * v for v in x]
    return model


def _x(a):
    return calc.solve_spd(a["F"], a["g"])


def _alpha(a, x):
    return math.sqrt(2 * a["delta"] / dot(a["g"], x))


def _vanilla_direction(a):
    x, alpha, _ = _step(_x, _alpha)(a)
    return x, alpha, [alpha * v for v in a["g"]]


MISTAKES = {
    "no_sqrt": _step(_x, lambda a, x: 2 * a["delta"] / dot(a["g"], x)),
    "vanilla_norm": _step(_x, lambda a, x: math.sqrt(2 * a["delta"] / dot(a["g"], a["g"]))),
    "multiplied_by_F": _step(lambda a: matvec(a["F"], a["g"]), _alpha),
    "no_two": _step(_x, lambda a, x: math.sqrt(a["delta"] / dot(a["g"], x))),
    "vanilla_direction": _vanilla_direction,
}


def _spd(g, n: int) -> list[list[float]]:
    """B·Bᵀ + ½I for a random B: symmetric positive definite."""
    b = [[g.gauss(0, 1) for _ in range(n)] for _ in range(n)]
    return [[dot(b[i], b[j]) + (0.5 if i == j else 0.0) for j in range(n)] for i in range(n)]


def _inputs():
    out = [
        ("chapter 2: F = diag(4, 0.5), g = (1, 1), δ = 0.01",
         {"F": [[4.0, 0.0], [0.0, 0.5]], "g": [1.0, 1.0], "delta": 0.01}, False),
        ("F = I: the natural step is the vanilla one", {"F": [[1.0, 0.0], [0.0, 1.0]],
                                                        "g": [0.3, -0.4], "delta": 0.02}, False),
        ("a 3×3 Fisher with correlations", {"F": [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2],
                                                  [0.5, 0.2, 2.0]],
                                            "g": [1.0, -2.0, 0.5], "delta": 0.05}, False),
        ("a tiny budget, δ = 1e-6", {"F": [[2.0, 0.3], [0.3, 1.0]], "g": [0.5, 0.5],
                                     "delta": 1e-6}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("npg-step", i)
        n = 3
        out.append((f"random {i + 1}", {"F": _spd(g, n), "g": [g.gauss(0, 1) for _ in range(n)],
                                        "delta": round(g.uniform(0.005, 0.05), 3)}, i == 0))
    return out


def cases():
    return [make("natural_step", label, args, _expected, MISTAKES, jax)
            for label, args, jax in _inputs()]
