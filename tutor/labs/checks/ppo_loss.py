"""Cases of the `ppo-loss` lab: the ppo-batch calculator's minibatch, ratios past both edges of
the band, the entropy bonus on and off, a critic far from its targets, advantages on a large
scale, random minibatches.

Expected values are ``calculators.losses.ppo_batch``; each mistake is the same calculator with
one term's sign, weight or input changed, worked the way the mistake works it.
"""

from __future__ import annotations

import math

from calculators.losses import ppo_batch
from tutor.labs.checks import RANDOM_CASES, make, rng


def _calc(a, **change):
    """ppo_batch's total for the case's arguments (``change`` overrides some)."""
    v = {"logp_new": a["logp_new"], "logp_old": a["logp_old"], "adv": a["advantages"],
         "value": a["values"], "ret": a["returns"], "entropy": a["entropy"], "eps": a["eps"],
         "vf_coef": a["vf_coef"], "ent_coef": a["ent_coef"]} | change
    return ppo_batch(**v)


def _parts(a, **change):
    d = _calc(a, **change)
    return d.value("policy_loss"), d.value("value_loss"), d.value("entropy")


def _with(policy=1.0, value=1.0, entropy=-1.0, **change):
    """The loss with each averaged term taken with the given sign (the weights stay)."""
    def model(a):
        p, v, h = _parts(a, **change)
        return policy * p + value * a["vf_coef"] * v + entropy * a["ent_coef"] * h
    return model


def _unclipped(a):
    """The loss with r·Â in place of the min: the ratio never clipped."""
    d = _calc(a)
    ratios, adv = d.value("ratios"), d.value("adv_norm")
    policy = -math.fsum(r * x for r, x in zip(ratios, adv, strict=True)) / len(adv)
    return policy + a["vf_coef"] * d.value("value_loss") - a["ent_coef"] * d.value("entropy")


MISTAKES = {
    "policy_sign": _with(policy=-1.0),
    "value_sign": _with(value=-1.0),
    "entropy_sign": _with(entropy=1.0),
    "ratio_inverted": lambda a: _calc(a, logp_new=a["logp_old"], logp_old=a["logp_new"])
    .value("total"),
    "not_normalised": lambda a: _calc(a, raw=True).value("total"),
    "no_half": _with(value=2.0),
    "no_clip": _unclipped,
}


def _inputs():
    base = {"eps": 0.2, "vf_coef": 0.5, "ent_coef": 0.0}
    out = [
        ("the ppo-batch calculator's minibatch, c_H = 0.01",
         {"logp_new": [-0.5, -1.0, -0.2], "logp_old": [-0.7, -0.9, -0.2],
          "advantages": [1.0, -0.5, 2.0], "values": [0.3, 0.1, 0.8], "returns": [0.5, 0.0, 1.2],
          "entropy": [0.6, 0.6, 0.5], "eps": 0.2, "vf_coef": 0.5, "ent_coef": 0.01}, False),
        ("ratios past both edges of the band", base | {
            "logp_new": [-0.2, -1.5, -0.3, -2.0], "logp_old": [-0.6, -1.0, -0.9, -1.2],
            "advantages": [2.0, 1.0, -1.5, -0.5], "values": [1.0, 0.5, 0.0, 0.2],
            "returns": [1.5, 0.5, -0.5, 1.0], "entropy": [0.4, 0.5, 0.6, 0.7]}, False),
        ("a big entropy bonus, c_H = 0.5, c_v = 1", {
            "logp_new": [-0.7, -0.6, -0.8], "logp_old": [-0.7, -0.65, -0.75],
            "advantages": [0.5, -1.0, 1.5], "values": [2.0, 1.0, 0.0],
            "returns": [1.0, 1.0, 1.0], "entropy": [0.69, 0.5, 0.1], "eps": 0.1,
            "vf_coef": 1.0, "ent_coef": 0.5}, False),
        ("advantages in the hundreds (normalising matters)", base | {
            "logp_new": [-0.5, -0.4, -0.9, -0.1], "logp_old": [-0.55, -0.45, -0.8, -0.15],
            "advantages": [300.0, 120.0, -80.0, 250.0], "values": [10.0, 20.0, 5.0, 8.0],
            "returns": [12.0, 18.0, 9.0, 8.5], "entropy": [0.6, 0.6, 0.6, 0.6]}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("ppo-loss", i)
        n = 6
        old = [-abs(g.gauss(0.7, 0.4)) for _ in range(n)]
        out.append((f"random {i + 1}", {
            "logp_new": [x + g.gauss(0, 0.3) for x in old], "logp_old": old,
            "advantages": [g.gauss(0, 2) for _ in range(n)],
            "values": [g.gauss(5, 2) for _ in range(n)],
            "returns": [g.gauss(5, 2) for _ in range(n)],
            "entropy": [g.uniform(0.1, 0.69) for _ in range(n)],
            "eps": round(g.uniform(0.1, 0.3), 2), "vf_coef": round(g.uniform(0.25, 1.0), 2),
            "ent_coef": round(g.uniform(0.0, 0.05), 3)}, i == 0))
    return out


def cases():
    return [make("ppo_loss", label, args, lambda a: _calc(a).value("total"), MISTAKES, jax)
            for label, args, jax in _inputs()]
