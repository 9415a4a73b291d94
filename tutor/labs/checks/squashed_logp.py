"""Cases of the `squashed-logp` lab: one coordinate at 0.3, two coordinates, a batch, u = ±20
(where tanh rounds to ±1), random ones. Expected values are
``calculators.squashed_gaussian_log_prob``.
"""

from __future__ import annotations

import math

import calculators as calc
from tutor.labs.checks import RANDOM_CASES, make, rng, rows


def _expected(a):
    return rows(calc.squashed_gaussian_log_prob, a["u"], a["mu"], a["log_std"])


def _gaussian(u, m, ls):
    z = (u - m) * math.exp(-ls)
    return -0.5 * z * z - ls - 0.5 * math.log(2 * math.pi)


def _with(correction):
    """log N(u) minus ``correction(u)`` per coordinate, summed over the last axis."""
    return lambda a: rows(lambda u, m, s: math.fsum(
        _gaussian(ui, mi, si) - correction(ui) for ui, mi, si in zip(u, m, s, strict=True)),
        a["u"], a["mu"], a["log_std"])


MISTAKES = {
    "no_correction": _with(lambda u: 0.0),
    "correction_sign": _with(lambda u: -math.log(1 - math.tanh(u) ** 2)),
    "u_not_tanh": _with(lambda u: math.log(1 - u * u)),
    "no_square": _with(lambda u: math.log(1 - math.tanh(u))),
}


def _inputs():
    out = [
        ("one coordinate: u = 0.3, μ = 0, σ = 1", {"u": [0.3], "mu": [0.0], "log_std": [0.0]},
         False),
        ("two coordinates", {"u": [0.5, -1.2], "mu": [0.1, -0.5], "log_std": [-0.5, 0.2]}, False),
        ("a batch of three actions", {"u": [[0.1, 0.2], [-0.7, 1.1], [2.0, -0.4]],
                                      "mu": [[0.0, 0.0], [-0.5, 0.5], [1.5, 0.0]],
                                      "log_std": [[0.0, 0.0], [-1.0, -0.5], [0.3, -0.2]]}, False),
        ("far out: u = ±20, where tanh u rounds to ±1", {"u": [20.0, -20.0], "mu": [19.0, -18.5],
                                                         "log_std": [0.5, 0.3]}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("squashed-logp", i)
        mu = [[g.gauss(0, 1) for _ in range(2)] for _ in range(3)]
        log_std = [[g.uniform(-1.5, 0.5) for _ in range(2)] for _ in range(3)]
        u = [[m + math.exp(s) * g.gauss(0, 1) for m, s in zip(mr, sr, strict=True)]
             for mr, sr in zip(mu, log_std, strict=True)]
        out.append((f"random {i + 1}", {"u": u, "mu": mu, "log_std": log_std}, i == 0))
    return out


def cases():
    return [make("squashed_log_prob", label, args, _expected, MISTAKES, jax)
            for label, args, jax in _inputs()]
