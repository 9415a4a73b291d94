"""Cases of the `twin-critic` lab: the twin-td calculator's sample, a batch with done = 1, online
critics far from the target ones, target critics in both orders, random batches; Polyak steps
with τ = 0.005, 0.05, 0 and 1, and random weights.

Expected values are ``calculators.losses``: ``twin_td`` per sample (the loss is the mean of its
per-sample sums, mean(a) + mean(b) = mean(a + b)) and ``polyak``.
"""

from __future__ import annotations

import math

from calculators.losses import polyak, twin_td
from tutor.labs.checks import RANDOM_CASES, make, rng


def _rows(a):
    keys = ("q1", "q2", "r", "done", "q1_next", "q2_next", "q1_next_target", "q2_next_target")
    return [dict(zip(keys, values, strict=True)) for values in zip(*(a[k] for k in keys),
                                                                   strict=True)]


def _loss(a):
    return math.fsum(twin_td(x["r"], x["q1"], x["q2"], x["q1_next_target"],
                             x["q2_next_target"], a["gamma"], bool(x["done"])).value("loss")
                     for x in _rows(a)) / len(a["r"])


def _model(target, critics=("q1", "q2")):
    """The loss with each critic's target ``target(row, critic)``, over the given critics."""
    def model(a):
        total = 0.0
        for x in _rows(a):
            total += sum((x[c] - target(a, x, c)) ** 2 for c in critics)
        return total / len(a["r"])
    return model


def _y(a, x, value, mask=True):
    return x["r"] + a["gamma"] * ((1.0 - x["done"]) if mask else 1.0) * value


LOSS_MISTAKES = {
    "online_in_target": _model(lambda a, x, c: _y(a, x, min(x["q1_next"], x["q2_next"]))),
    "max_not_min": _model(lambda a, x, c: _y(a, x, max(x["q1_next_target"],
                                                       x["q2_next_target"]))),
    "independent_targets": _model(lambda a, x, c: _y(a, x, x[f"{c}_next_target"])),
    "one_critic": _model(lambda a, x, c: _y(a, x, min(x["q1_next_target"], x["q2_next_target"])),
                         critics=("q1",)),
    "averaged_critics": _model(lambda a, x, c: _y(a, x, 0.5 * (x["q1_next_target"]
                                                               + x["q2_next_target"]))),
    "no_done_mask": _model(lambda a, x, c: _y(a, x, min(x["q1_next_target"],
                                                        x["q2_next_target"]), mask=False)),
}


def _blend(a, w):
    return [w * o + (1 - w) * t for t, o in zip(a["target"], a["online"], strict=True)]


POLYAK_MISTAKES = {
    "tau_swapped": lambda a: _blend(a, 1 - a["tau"]),
    "hard_copy": lambda a: list(a["online"]),
    "frozen": lambda a: list(a["target"]),
}


def _loss_inputs():
    one = {"gamma": 0.99}
    out = [
        ("the twin-td calculator's sample: Q′ = 12 and 10",
         {"q1": [5.0], "q2": [6.0], "r": [1.0], "done": [0.0], "q1_next": [12.0],
          "q2_next": [10.0], "q1_next_target": [12.0], "q2_next_target": [10.0]} | one, False),
        ("online critics at s′ far from the target ones",
         {"q1": [5.0, 2.0], "q2": [6.0, 1.0], "r": [1.0, 0.5], "done": [0.0, 0.0],
          "q1_next": [30.0, -4.0], "q2_next": [28.0, -6.0], "q1_next_target": [12.0, 3.0],
          "q2_next_target": [10.0, 4.0]} | one, False),
        ("done = 1 in a batch", {"q1": [1.0, 3.0, -1.0], "q2": [1.5, 2.0, 0.0],
                                 "r": [1.0, -1.0, 0.5], "done": [1.0, 0.0, 1.0],
                                 "q1_next": [4.0, 5.0, 6.0], "q2_next": [3.0, 6.0, 2.0],
                                 "q1_next_target": [4.5, 5.5, 3.0],
                                 "q2_next_target": [2.5, 6.5, 7.0], "gamma": 0.9}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("twin-critic", i)
        n = 6

        def draw(mu, sd, g=g, n=n):
            return [g.gauss(mu, sd) for _ in range(n)]

        out.append((f"random {i + 1}", {
            "q1": draw(5, 3), "q2": draw(5, 3), "r": draw(0, 1),
            "done": [float(g.random() < 0.3) for _ in range(n)], "q1_next": draw(8, 3),
            "q2_next": draw(8, 3), "q1_next_target": draw(5, 3), "q2_next_target": draw(5, 3),
            "gamma": round(g.uniform(0.9, 0.999), 3)}, i == 0))
    return out


def _polyak_inputs():
    out = [
        ("the polyak calculator's example: τ = 0.05", {"target": [0.0, 1.0], "online": [1.0, 0.0],
                                                        "tau": 0.05}, False),
        ("τ = 0.005, the usual value", {"target": [0.2, -0.4, 1.0], "online": [0.5, 0.1, -1.0],
                                        "tau": 0.005}, False),
        ("τ = 1: a hard copy", {"target": [3.0, 4.0], "online": [-1.0, 2.0], "tau": 1.0}, False),
        ("τ = 0: a frozen target", {"target": [3.0, 4.0], "online": [-1.0, 2.0], "tau": 0.0},
         False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("polyak", i)
        out.append((f"random {i + 1}", {"target": [g.gauss(0, 1) for _ in range(5)],
                                        "online": [g.gauss(0, 1) for _ in range(5)],
                                        "tau": round(g.uniform(0.001, 0.2), 3)}, i == 0))
    return out


def cases():
    return ([make("critic_loss", label, args, _loss, LOSS_MISTAKES, jax)
             for label, args, jax in _loss_inputs()]
            + [make("polyak_update", label, args,
                    lambda a: list(polyak(a["target"], a["online"], a["tau"]).value()),
                    POLYAK_MISTAKES, jax)
               for label, args, jax in _polyak_inputs()])
