"""Cases of the `sac-alpha` lab: the target entropy for one to six action coordinates; α's loss on
chapter 7's sample, on a policy more and less random than its target, with α above and below 1
(log α of both signs), random batches.

Expected values are ``calculators.alpha_step`` (chapter 7's temperature step): its target
entropy, and its loss for the batch's mean log π (the loss is linear in log π, so its mean over
the batch is the loss at the mean).
"""

from __future__ import annotations

import math

import calculators as calc
from tutor.labs.checks import RANDOM_CASES, make, rng


def _step(a, logp=None, target=None):
    logp = math.fsum(a["logp"]) / len(a["logp"]) if logp is None else logp
    target = a["target_entropy"] if target is None else target
    return calc.alpha_step(math.exp(a["log_alpha"]), logp, target=target)


def _loss(a):
    return _step(a).value("loss")


TARGET_MISTAKES = {
    "target_positive": lambda a: float(a["action_dim"]),
    "target_log": lambda a: -math.log(a["action_dim"]),
}
LOSS_MISTAKES = {
    "loss_sign": lambda a: -_loss(a),
    "target_subtracted": lambda a: _step(a, target=-a["target_entropy"]).value("loss"),
    "alpha_not_log": lambda a: -math.exp(a["log_alpha"]) * _step(a).value("gap"),
    "sum_not_mean": lambda a: _loss(a) * len(a["logp"]),
}


def _target(a):
    return calc.alpha_step(1.0, 0.0, dim=a["action_dim"]).value("target")


def _loss_inputs():
    out = [
        ("chapter 7's sample: log π = 0.4, H̄ = −1, α = 0.2",
         {"log_alpha": math.log(0.2), "logp": [0.4], "target_entropy": -1.0}, False),
        ("a policy less random than its target (α must rise)",
         {"log_alpha": math.log(0.2), "logp": [1.5, 2.0, 1.2, 1.8], "target_entropy": -1.0},
         False),
        ("a policy more random than its target (α must fall)",
         {"log_alpha": math.log(0.5), "logp": [-0.5, -1.2, -0.9], "target_entropy": -2.0}, False),
        ("α = 3, above 1 (log α > 0)", {"log_alpha": math.log(3.0), "logp": [-1.5, 0.5],
                                        "target_entropy": -1.0}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("sac-alpha", i)
        dim = g.randint(1, 4)
        out.append((f"random {i + 1}", {
            "log_alpha": round(g.uniform(-4, 1), 3), "logp": [g.gauss(0, 1.5) for _ in range(8)],
            "target_entropy": -float(dim)}, i == 0))
    return out


def _target_inputs():
    return [(f"{n} action coordinate{'s' if n > 1 else ''}", {"action_dim": n}, n == 1)
            for n in (1, 2, 6)]


def cases():
    return ([make("target_entropy", label, args, _target, TARGET_MISTAKES, jax)
             for label, args, jax in _target_inputs()]
            + [make("alpha_loss", label, args, _loss, LOSS_MISTAKES, jax)
               for label, args, jax in _loss_inputs()])
