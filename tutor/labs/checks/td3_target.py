"""Cases of the `td3-target` lab: the README's and chapter 6's numbers, done = 1, γ = 0, noise past
its clip, noise past the box itself, actions past the box, random batches. Expected values are
``calculators.td3_target``.
"""

from __future__ import annotations

import calculators as calc
from tutor.labs.checks import RANDOM_CASES, clamp, each, make, rng


def _target(a):
    return each(lambda r, d, q1, q2: calc.td3_target(r, a["gamma"], q1, q2, bool(d)).value("target"),
                a["r"], a["done"], a["q1"], a["q2"])


def _smoothed(a):
    return each(lambda mu, z: calc.td3_target(0.0, 0.99, 0.0, 0.0, mu_next=mu, noise=a["sigma"],
                                              noise_clip=a["c"], z=z, low=a["low"],
                                              high=a["high"]).value("target_action"),
                a["mu_next"], a["z"])


def _t(f):
    return lambda a: each(lambda r, d, q1, q2: f(r, a["gamma"], d, q1, q2),
                          a["r"], a["done"], a["q1"], a["q2"])


def _s(f):
    return lambda a: each(lambda mu, z: f(mu, z, a["sigma"], a["c"], a["low"], a["high"]),
                          a["mu_next"], a["z"])


TARGET_MISTAKES = {
    "no_done_mask": _t(lambda r, g, d, q1, q2: r + g * min(q1, q2)),
    "max_not_min": _t(lambda r, g, d, q1, q2: r + g * (1 - d) * max(q1, q2)),
    "q1_only": _t(lambda r, g, d, q1, q2: r + g * (1 - d) * q1),
    "mask_on_reward": _t(lambda r, g, d, q1, q2: (1 - d) * (r + g * min(q1, q2))),
    "no_gamma": _t(lambda r, g, d, q1, q2: r + (1 - d) * min(q1, q2)),
}
SMOOTHING_MISTAKES = {
    "noise_not_clipped": _s(lambda mu, z, s, c, lo, hi: clamp(mu + s * z, lo, hi)),
    "action_not_clipped": _s(lambda mu, z, s, c, lo, hi: mu + clamp(s * z, -c, c)),
    "clip_noise_to_box": _s(lambda mu, z, s, c, lo, hi: clamp(mu + clamp(s * z, lo, hi), lo, hi)),
    "z_unscaled": _s(lambda mu, z, s, c, lo, hi: clamp(mu + clamp(z, -c, c), lo, hi)),
}


def _target_inputs():
    out = [
        ("chapter 6: r = 1, γ = 0.99, Q′ = 12 and 10", {"r": [1.0], "done": [0.0], "q1": [12.0],
                                                      "q2": [10.0], "gamma": 0.99}, False),
        ("the README's: Q′ = 10 and 9, then done = 1", {"r": [1.0, 1.0], "done": [0.0, 1.0],
                                                       "q1": [10.0, 10.0], "q2": [9.0, 9.0],
                                                       "gamma": 0.99}, False),
        ("done = 1 in a batch", {"r": [0.5, -1.0, 2.0, 0.0], "done": [1.0, 0.0, 1.0, 0.0],
                                 "q1": [3.0, -2.0, 5.0, 1.0], "q2": [4.0, -3.0, 1.0, 2.0],
                                 "gamma": 0.99}, False),
        ("γ = 0", {"r": [1.0, -0.5], "done": [0.0, 0.0], "q1": [7.0, 3.0], "q2": [6.0, 4.0],
                   "gamma": 0.0}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("td3-target", i)
        n = 6
        out.append((f"random {i + 1}", {
            "r": [g.gauss(0, 1) for _ in range(n)],
            "done": [float(g.random() < 0.3) for _ in range(n)],
            "q1": [g.gauss(5, 3) for _ in range(n)], "q2": [g.gauss(5, 3) for _ in range(n)],
            "gamma": round(g.uniform(0.9, 0.999), 3)}, i == 0))
    return out


def _smoothing_inputs():
    box = {"sigma": 0.2, "c": 0.5, "low": -1.0, "high": 1.0}
    out = [
        ("the README's: μ′ = 0.3, σ = 0.2, z = 1.5", {"mu_next": [0.3], "z": [1.5]} | box, False),
        ("noise past its clip (z = ±4)", {"mu_next": [0.0, 0.1], "z": [4.0, -4.0]} | box, False),
        ("actions past the box", {"mu_next": [0.9, -0.95, 0.6], "z": [2.0, -1.0, 2.2]} | box,
         False),
        # σz = ±1.6 lies outside the box itself: clipping the noise to [low, high] instead of
        # [−c, c] gives a third answer, apart from the right one and from no noise clip at all
        ("noise beyond the box itself (σz = ±1.6)", {"mu_next": [-0.9, 0.8], "z": [4.0, -4.0],
                                                     "sigma": 0.4, "c": 0.5, "low": -1.0,
                                                     "high": 1.0}, False),
        ("a wider box, σ = 0.4, c = 0.3", {"mu_next": [1.5, -1.8, 0.2], "z": [1.0, -0.5, 3.0],
                                           "sigma": 0.4, "c": 0.3, "low": -2.0, "high": 2.0},
         False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("td3-smoothing", i)
        n = 6
        out.append((f"random {i + 1}", {
            "mu_next": [g.uniform(-1, 1) for _ in range(n)], "z": [g.gauss(0, 1.5) for _ in range(n)],
            "sigma": 0.2, "c": 0.5, "low": -1.0, "high": 1.0}, i == 0))
    return out


def cases():
    return ([make("smoothed_target_action", label, args, _smoothed, SMOOTHING_MISTAKES, jax)
             for label, args, jax in _smoothing_inputs()]
            + [make("td3_target", label, args, _target, TARGET_MISTAKES, jax)
               for label, args, jax in _target_inputs()])
