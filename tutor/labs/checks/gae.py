"""Cases of the `gae` lab: the returns calculator's example, γ = 0, λ = 0 and 1, a termination, a
time-limit cut, both, two envs side by side, random rollouts.

Expected values are ``calculators.gae_episodes``; most mistakes are the same calculator with a
mask or λ changed, which is exactly what the mistake does.
"""

from __future__ import annotations

import calculators as calc
from tutor.labs.checks import RANDOM_CASES, make, rng


def _columns(a: dict, **change) -> tuple[list, list]:
    """(advantages, advantages + values) from gae_episodes, per env for [T, N] inputs."""
    a = a | change
    two_d = isinstance(a["rewards"][0], list)
    keys = ("rewards", "values", "next_values", "terminated", "truncated")
    if not two_d:
        _, adv = calc.gae_episodes(*(a[k] for k in keys), a["gamma"], a["lam"])
        return adv, [x + v for x, v in zip(adv, a["values"], strict=True)]
    n = len(a["rewards"][0])
    cols = [_columns({k: [row[j] for row in a[k]] for k in keys}
                     | {"gamma": a["gamma"], "lam": a["lam"]}) for j in range(n)]
    t = len(a["rewards"])
    return ([[cols[j][0][i] for j in range(n)] for i in range(t)],
            [[cols[j][1][i] for j in range(n)] for i in range(t)])


def _zeros(x):
    return [_zeros(v) for v in x] if isinstance(x, list) else 0.0


def _either(x, y):
    if isinstance(x, list):
        return [_either(a, b) for a, b in zip(x, y, strict=True)]
    return max(x, y)


def _shifted(a: dict) -> list:
    """values[t+1] where next_values[t] belongs: what bootstrapping from the next row reads."""
    return a["values"][1:] + a["next_values"][-1:]


def _forward(a: dict) -> tuple[list, list]:
    """The recursion run forward in time, Ât = δt + γλ·mask·Ât−1 (one env)."""
    if isinstance(a["rewards"][0], list):
        raise ValueError("one env only")
    deltas, _ = calc.gae_episodes(a["rewards"], a["values"], a["next_values"], a["terminated"],
                                  a["truncated"], a["gamma"], 0.0)
    running, adv = 0.0, []
    for t, d in enumerate(deltas):
        keep = 1.0 if t == 0 else (1 - a["terminated"][t - 1]) * (1 - a["truncated"][t - 1])
        running = d + a["gamma"] * a["lam"] * keep * running
        adv.append(running)
    return adv, [x + v for x, v in zip(adv, a["values"], strict=True)]


MISTAKES = {
    "no_masks": lambda a: _columns(a, terminated=_zeros(a["terminated"]),
                                   truncated=_zeros(a["truncated"])),
    "truncation_as_termination": lambda a: _columns(
        a, terminated=_either(a["terminated"], a["truncated"]), truncated=_zeros(a["truncated"])),
    "carries_across_cut": lambda a: _columns(a, truncated=_zeros(a["truncated"])),
    "next_from_values": lambda a: _columns(a, next_values=_shifted(a)),
    "forward_in_time": _forward,
    "lambda_missing": lambda a: _columns(a, lam=1.0),
    "returns_without_values": lambda a: (_columns(a)[0], _columns(a)[0]),
}


def _random(i: int) -> dict:
    g = rng("gae", i)
    t = 8
    values = [g.gauss(0, 1) for _ in range(t)]
    terminated = [1.0 if g.random() < 0.15 else 0.0 for _ in range(t)]
    truncated = [1.0 if g.random() < 0.15 and not e else 0.0 for e in terminated]
    # next_values[t] is V of the state step t reached: values[t+1] unless the episode ended
    nxt = [values[k + 1] if k + 1 < t and not (terminated[k] or truncated[k]) else g.gauss(0, 1)
           for k in range(t)]
    return {"rewards": [g.choice([0.0, 1.0, g.gauss(0, 1)]) for _ in range(t)],
            "values": values, "next_values": nxt, "terminated": terminated,
            "truncated": truncated, "gamma": round(g.uniform(0.9, 0.999), 3),
            "lam": round(g.uniform(0.5, 1.0), 2)}


def _inputs() -> list[tuple[str, dict, bool]]:
    r6 = [1.0, 1.0, 0.0, 1.0, 0.0, 1.0]
    v6 = [0.6, 0.5, 0.4, 0.7, 0.3, 0.2]
    # no episode ends: each step reaches the state the next one starts from, so next_values[t]
    # is values[t+1] (and V of the state after the rollout's last step at the end)
    nv6 = [0.5, 0.4, 0.7, 0.3, 0.2, 0.1]
    z6 = [0.0] * 6

    def at(i: int) -> list[float]:
        return [1.0 if k == i else 0.0 for k in range(6)]

    out = [
        ("the returns calculator's example (ends after step 2)",
         {"rewards": [1.0, 0.0, 1.0], "values": [0.5, 0.4, 0.3], "next_values": [0.4, 0.3, 0.0],
          "terminated": [0.0, 0.0, 1.0], "truncated": [0.0, 0.0, 0.0], "gamma": 0.99,
          "lam": 0.95}, False),
        ("γ = 0", {"rewards": r6, "values": v6, "next_values": nv6, "terminated": z6,
                   "truncated": z6, "gamma": 0.0, "lam": 0.95}, False),
        ("λ = 0 (one-step TD errors)", {"rewards": r6, "values": v6, "next_values": nv6,
                                        "terminated": z6, "truncated": z6, "gamma": 0.99,
                                        "lam": 0.0}, False),
        ("λ = 1 (Monte Carlo minus V)", {"rewards": r6, "values": v6, "next_values": nv6,
                                         "terminated": z6, "truncated": z6, "gamma": 0.99,
                                         "lam": 1.0}, False),
        # a critic still gives the terminal state a value (0.9 here): it must not be used
        ("terminated after step 2", {"rewards": r6, "values": v6,
                                     "next_values": [0.5, 0.4, 0.9, 0.3, 0.2, 0.1],
                                     "terminated": at(2), "truncated": z6, "gamma": 0.99,
                                     "lam": 0.95}, False),
        ("time limit after step 2 (V of the cut state 2.5)",
         {"rewards": r6, "values": v6, "next_values": [0.5, 0.4, 2.5, 0.3, 0.2, 0.1],
          "terminated": z6, "truncated": at(2), "gamma": 0.99, "lam": 0.95}, False),
        ("terminated after step 1, cut after step 4",
         {"rewards": r6, "values": v6, "next_values": [0.5, 0.8, 0.7, 0.3, 1.5, 0.1],
          "terminated": at(1), "truncated": at(4), "gamma": 0.99, "lam": 0.95}, False),
    ]
    two = [_random(10 + j) for j in range(2)]
    keys = ("rewards", "values", "next_values", "terminated", "truncated")
    out.append(("two envs side by side, shape [T, N]",
                {k: [[two[0][k][i], two[1][k][i]] for i in range(8)] for k in keys}
                | {"gamma": 0.99, "lam": 0.95}, True))
    out += [(f"random {i + 1}", _random(i), False) for i in range(RANDOM_CASES)]
    return out


def cases():
    return [make("gae", label, args, _columns, MISTAKES, jax) for label, args, jax in _inputs()]
