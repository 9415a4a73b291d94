"""Code lab `squashed-logp` (chapter 7): the log-probability of SAC's
tanh-squashed Gaussian.

SAC draws u from a Gaussian and acts a = tanh(u), inside (−1, 1). `xp`
is numpy in the checks (jax.numpy in the jax check).

    tutor lab check squashed-logp        tutor lab hint squashed-logp
"""

import math  # noqa: F401 (math.log and math.pi may help)


def squashed_log_prob(xp, u, mu, log_std):
    """The log-probability of the action a = tanh(u), u drawn from the
    Gaussian with mean mu and standard deviation exp(log_std), summed
    over the action's coordinates (chapter 7, "Squashing actions into
    the box").

    u, mu, log_std  one shape, [n] or [batch, n]

    Returns shape [] or [batch], finite even at u = ±20, where tanh u
    rounds to ±1 in floating point.
    """
    raise NotImplementedError("write squashed_log_prob")
