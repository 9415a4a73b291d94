"""Cases of the `clip` lab: chapter 5's two tables, the band's edges, ε ≠ 0.2, A = 0, random rows.

Expected values are ``calculators.clip``'s objective and its "flat" step (∂L/∂r = 0 away from a
kink; at a kink the slope from inside the band, A, counts).
"""

from __future__ import annotations

import math

import calculators as calc
from tutor.labs.checks import RANDOM_CASES, clamp, each, make, rng


def _calc(step: str):
    return lambda a: each(lambda r, A: calc.clip(r, A, a["eps"]).value(step), a["r"], a["A"])


def _surrogate(f):
    return lambda a: each(lambda r, A: f(r, A, a["eps"]), a["r"], a["A"])


SURROGATE_MISTAKES = {
    "clip_advantage": _surrogate(lambda r, A, e: min(r * A, r * clamp(A, 1 - e, 1 + e))),
    "no_min": _surrogate(lambda r, A, e: clamp(r, 1 - e, 1 + e) * A),
    "max_not_min": _surrogate(lambda r, A, e: max(r * A, clamp(r, 1 - e, 1 + e) * A)),
    "loss_sign": _surrogate(lambda r, A, e: -min(r * A, clamp(r, 1 - e, 1 + e) * A)),
    "fixed_eps": _surrogate(lambda r, A, e: min(r * A, clamp(r, 0.8, 1.2) * A)),
}
FLAT_MISTAKES = {
    "outside_band": _surrogate(lambda r, A, e: r > 1 + e or r < 1 - e),
    "edge_inclusive": _surrogate(lambda r, A, e: A == 0 or (A > 0 and r >= 1 + e)
                                 or (A < 0 and r <= 1 - e)),
    "sides_swapped": _surrogate(lambda r, A, e: A == 0 or (A > 0 and r < 1 - e)
                                or (A < 0 and r > 1 + e)),
    "zero_advantage": _surrogate(lambda r, A, e: (A > 0 and r > 1 + e) or (A < 0 and r < 1 - e)),
}


def _inputs() -> list[tuple[str, dict, bool]]:
    edges = [1 - 0.2, 1 + 0.2, 1 - 0.2, 1 + 0.2]
    out = [
        ("chapter 5, A = +2", {"r": [0.9, 1.0, 1.1, 1.2, 1.5, 2.0], "A": [2.0] * 6}, False),
        ("chapter 5, A = −2", {"r": [1.0, 0.8, 0.5, 1.5], "A": [-2.0] * 4}, False),
        ("r exactly at 1 ± ε, A of both signs", {"r": edges, "A": [2.0, 2.0, -2.0, -2.0]}, False),
        ("ε = 0.1", {"r": [0.85, 0.95, 1.05, 1.15, 0.85, 1.15], "A": [1.0, -1.0] * 3,
                     "eps": 0.1}, False),
        ("A = 0", {"r": [0.5, 1.0, 1.5], "A": [0.0, 0.0, 0.0]}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("clip", i)
        n = 6
        out.append((f"random {i + 1}", {
            "r": [math.exp(g.gauss(0.0, 0.35)) for _ in range(n)],
            "A": [g.gauss(0.0, 2.0) for _ in range(n)],
            "eps": round(g.uniform(0.1, 0.3), 2)}, i == 0))
    return [(label, {"eps": 0.2} | args, jax) for label, args, jax in out]


def cases():
    out = []
    for function, step, mistakes in (("clipped_surrogate", "loss", SURROGATE_MISTAKES),
                                      ("zero_gradient", "flat", FLAT_MISTAKES)):
        for label, args, jax in _inputs():
            out.append(make(function, label, args, _calc(step), mistakes, jax))
    return out
