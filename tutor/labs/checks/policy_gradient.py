"""Cases of the `policy-gradient` lab: the pg-loss calculator's rollout, an episode that ends
inside the rollout, γ = 0 and γ = 1, two envs side by side, random rollouts.

Expected values are ``calculators.losses.policy_gradient`` (its rewards-to-go and its loss, one
env column at a time); the mistakes are the same recursion with one piece changed.
"""

from __future__ import annotations

import math

from calculators.losses import policy_gradient, reward_to_go
from tutor.labs.checks import RANDOM_CASES, make, rng


def _columns(a: dict) -> list[dict]:
    """A [T] rollout as one column, a [T, N] one as N (each a dict of lists)."""
    if not isinstance(a["rewards"][0], list):
        return [a]
    n = len(a["rewards"][0])
    return [{"rewards": [row[j] for row in a["rewards"]], "dones": [row[j] for row in a["dones"]],
             "last_value": a["last_value"][j], "gamma": a["gamma"]} for j in range(n)]


def _rejoin(a: dict, cols: list[list[float]]) -> list:
    if not isinstance(a["rewards"][0], list):
        return cols[0]
    return [[col[i] for col in cols] for i in range(len(cols[0]))]


def _rtg(model):
    return lambda a: _rejoin(a, [model(c) for c in _columns(a)])


def _expected_rtg(c):
    return list(policy_gradient(c["rewards"], [0.0] * len(c["rewards"]), c["dones"], None,
                                c["gamma"], c["last_value"]).value("returns"))


def _total(c):
    """Each step weighed by its episode's whole return (the episode's first reward-to-go)."""
    g = _expected_rtg(c)
    out, start = [], 0
    for t, done in enumerate(c["dones"]):
        if done or t == len(g) - 1:
            out += [g[start]] * (t + 1 - start)
            start = t + 1
    return out


def _forward(c):
    """A running sum carried forward in time, reset after an episode's end."""
    out, running = [], 0.0
    for r, d in zip(c["rewards"], c["dones"], strict=True):
        running = r + c["gamma"] * running
        out.append(running)
        if d:
            running = 0.0
    return out


RTG_MISTAKES = {
    "total_return": _rtg(_total),
    "crosses_episodes": _rtg(lambda c: reward_to_go(c["rewards"], [0.0] * len(c["rewards"]),
                                                    c["gamma"], c["last_value"])),
    "no_bootstrap": _rtg(lambda c: reward_to_go(c["rewards"], c["dones"], c["gamma"], 0.0)),
    "undiscounted": _rtg(lambda c: reward_to_go(c["rewards"], c["dones"], 1.0, c["last_value"])),
    "forward_in_time": _rtg(_forward),
}


def _flat(x):
    return [v for row in x for v in row] if x and isinstance(x[0], list) else list(x)


def _loss(weight):
    """The loss with each log π weighed by ``weight(G, V)``, averaged (or summed)."""
    def model(a, total=False):
        logp, g, v = _flat(a["logp"]), _flat(a["returns"]), _flat(a["values"])
        terms = [lp * weight(gi, vi) for lp, gi, vi in zip(logp, g, v, strict=True)]
        return -math.fsum(terms) / (1 if total else len(terms))
    return model


def _expected_loss(a):
    # with γ = 0 the calculator's rewards-to-go are the rewards themselves: here, the returns
    return policy_gradient(_flat(a["returns"]), _flat(a["logp"]), None, _flat(a["values"]),
                           0.0).value("loss")


LOSS_MISTAKES = {
    "loss_sign": lambda a: -_expected_loss(a),
    "no_baseline": _loss(lambda g, v: g),
    "baseline_added": _loss(lambda g, v: g + v),
    "sum_not_mean": lambda a: _loss(lambda g, v: g - v)(a, total=True),
}


def _rtg_inputs():
    out = [
        ("the pg-loss calculator's rollout: an episode ends after step 1",
         {"rewards": [1.0, 1.0, 1.0, 1.0], "dones": [0.0, 1.0, 0.0, 0.0], "last_value": 2.0,
          "gamma": 0.9}, False),
        ("no episode ends: the last value carries it", {"rewards": [1.0, 0.0, 1.0],
                                                        "dones": [0.0, 0.0, 0.0],
                                                        "last_value": 5.0, "gamma": 0.5}, False),
        ("the rollout ends with its episode (last value unused)",
         {"rewards": [0.5, -1.0, 2.0], "dones": [0.0, 0.0, 1.0], "last_value": 7.0,
          "gamma": 0.9}, False),
        ("γ = 0: each step's own reward", {"rewards": [1.0, 2.0, 3.0], "dones": [0.0, 1.0, 0.0],
                                            "last_value": 4.0, "gamma": 0.0}, False),
        ("γ = 1", {"rewards": [1.0, 1.0, 1.0, 1.0], "dones": [0.0, 0.0, 1.0, 0.0],
                   "last_value": 3.0, "gamma": 1.0}, False),
        ("two envs side by side, shape [T, N]",
         {"rewards": [[1.0, 0.5], [1.0, -1.0], [1.0, 2.0]],
          "dones": [[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]], "last_value": [3.0, -2.0],
          "gamma": 0.9}, True),
    ]
    for i in range(RANDOM_CASES):
        g = rng("policy-gradient", i)
        t = 8
        out.append((f"random {i + 1}", {
            "rewards": [g.choice([0.0, 1.0, round(g.gauss(0, 1), 3)]) for _ in range(t)],
            "dones": [1.0 if g.random() < 0.2 else 0.0 for _ in range(t)],
            "last_value": round(g.gauss(0, 3), 3), "gamma": round(g.uniform(0.8, 0.999), 3)},
            False))
    return out


def _loss_inputs():
    out = [
        ("the pg-loss calculator's rollout",
         {"logp": [-0.5, -0.7, -0.2, -0.9], "returns": [1.9, 1.0, 3.52, 2.8],
          "values": [0.5, 0.2, 0.8, 0.4]}, False),
        ("advantages of both signs", {"logp": [-0.1, -2.0, -0.7], "returns": [1.0, 0.0, 2.0],
                                      "values": [2.0, -1.0, 2.0]}, False),
        ("a [T, N] batch", {"logp": [[-0.3, -1.2], [-0.8, -0.05]],
                            "returns": [[2.0, 1.5], [0.5, 3.0]],
                            "values": [[1.0, 1.5], [1.0, 2.0]]}, True),
    ]
    for i in range(RANDOM_CASES):
        g = rng("pg-loss", i)
        n = 6
        out.append((f"random {i + 1}", {
            "logp": [-abs(g.gauss(0.7, 0.5)) for _ in range(n)],
            "returns": [g.uniform(0, 10) for _ in range(n)],
            "values": [g.uniform(0, 10) for _ in range(n)]}, False))
    return out


def _expected_rtg_all(a):
    return _rejoin(a, [_expected_rtg(c) for c in _columns(a)])


def cases():
    return ([make("reward_to_go", label, args, _expected_rtg_all, RTG_MISTAKES, jax)
             for label, args, jax in _rtg_inputs()]
            + [make("pg_loss", label, args, _expected_loss, LOSS_MISTAKES, jax)
               for label, args, jax in _loss_inputs()])
