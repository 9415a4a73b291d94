"""Cases of the `soft-target` lab: chapter 7's policies and target, the fill-in lab's policy, a
uniform one, a deterministic one (0·ln 0), tiny probabilities, a batch, done = 1, α = 0, random
ones. Expected values are ``calculators.categorical_entropy`` and ``calculators.sac_target``.
"""

from __future__ import annotations

import math

import calculators as calc
from calculators.information import softmax
from tutor.labs.checks import RANDOM_CASES, each, make, rng, rows


def _entropy(a):
    return rows(calc.categorical_entropy, a["p"])


def _h(f):
    return lambda a: rows(lambda p: math.fsum(f(x) for x in p), a["p"])


def _target(a):
    return each(lambda r, d, q1, q2, lp: calc.sac_target(r, a["gamma"], q1, q2, a["alpha"], lp,
                                                         bool(d)).value("target"),
                a["r"], a["done"], a["q1"], a["q2"], a["logp_next"])


def _t(f):
    return lambda a: each(lambda r, d, q1, q2, lp: f(r, a["gamma"], d, q1, q2, a["alpha"], lp),
                          a["r"], a["done"], a["q1"], a["q2"], a["logp_next"])


ENTROPY_MISTAKES = {
    "bits": lambda a: each(lambda h: h / math.log(2), _entropy(a)),
    "log10": lambda a: each(lambda h: h / math.log(10), _entropy(a)),
    "no_minus": lambda a: each(lambda h: -h, _entropy(a)),
    "unweighted": _h(lambda p: -math.log(p)),
}
TARGET_MISTAKES = {
    "entropy_sign": _t(lambda r, g, d, q1, q2, al, lp: r + g * (1 - d) * (min(q1, q2) + al * lp)),
    "no_done_mask": _t(lambda r, g, d, q1, q2, al, lp: r + g * (min(q1, q2) - al * lp)),
    "max_not_min": _t(lambda r, g, d, q1, q2, al, lp: r + g * (1 - d) * (max(q1, q2) - al * lp)),
    "bonus_outside": _t(lambda r, g, d, q1, q2, al, lp: r + g * (1 - d) * min(q1, q2) - al * lp),
}


def _entropy_inputs():
    out = [
        ("chapter 7: p = (0.9, 0.05, 0.05)", {"p": [0.9, 0.05, 0.05]}, False),
        ("chapter 7: p = (0.34, 0.33, 0.33)", {"p": [0.34, 0.33, 0.33]}, False),
        ("the fill-in lab's p = (0.7, 0.2, 0.1)", {"p": [0.7, 0.2, 0.1]}, False),
        ("uniform over 4 actions: ln 4", {"p": [0.25] * 4}, False),
        ("deterministic, p = (1, 0, 0): 0·ln 0 = 0", {"p": [1.0, 0.0, 0.0]}, False),
        ("a tiny probability, 1e−12", {"p": [1 - 1e-12, 1e-12]}, False),
        ("a batch of three policies", {"p": [[0.5, 0.5, 0.0], [0.9, 0.05, 0.05],
                                             [0.2, 0.3, 0.5]]}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("entropy", i)
        out.append((f"random {i + 1}", {
            "p": [softmax([g.gauss(0, 1.5) for _ in range(4)]) for _ in range(3)]}, i == 0))
    return out


def _target_inputs():
    one = {"gamma": 0.99, "alpha": 0.2}
    out = [
        ("chapter 7: Q′ = 12 and 10, α = 0.2, log π = −1.5",
         {"r": [1.0], "done": [0.0], "q1": [12.0], "q2": [10.0], "logp_next": [-1.5]} | one, False),
        ("the README's: Q′ = 10 and 9, log π = −1.2, then done = 1",
         {"r": [1.0, 1.0], "done": [0.0, 1.0], "q1": [10.0, 10.0], "q2": [9.0, 9.0],
          "logp_next": [-1.2, -1.2]} | one, False),
        ("α = 0: TD3's target without smoothing", {"r": [0.5, -1.0], "done": [0.0, 0.0],
                                                   "q1": [3.0, 2.0], "q2": [4.0, 1.0],
                                                   "logp_next": [-2.0, 0.5], "gamma": 0.99,
                                                   "alpha": 0.0}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("soft-target", i)
        n = 6
        out.append((f"random {i + 1}", {
            "r": [g.gauss(0, 1) for _ in range(n)], "done": [float(g.random() < 0.3) for _ in range(n)],
            "q1": [g.gauss(5, 3) for _ in range(n)], "q2": [g.gauss(5, 3) for _ in range(n)],
            "logp_next": [g.uniform(-3, 1) for _ in range(n)],
            "gamma": round(g.uniform(0.9, 0.999), 3), "alpha": round(g.uniform(0.05, 0.5), 2)},
            i == 0))
    return out


def cases():
    return ([make("entropy", label, args, _entropy, ENTROPY_MISTAKES, jax)
             for label, args, jax in _entropy_inputs()]
            + [make("soft_target", label, args, _target, TARGET_MISTAKES, jax)
               for label, args, jax in _target_inputs()])
