"""Code lab `squashed-logp` (chapter 7): the log-probability of SAC's
tanh-squashed Gaussian.

SAC draws u ~ N(μ, σ²) and acts a = tanh(u), inside (−1, 1). `xp` is
numpy in the checks (jax.numpy in the jax check).

    tutor lab check squashed-logp        tutor lab hint squashed-logp
"""

import math  # noqa: F401 (math.log and math.pi may help)


def squashed_log_prob(xp, u, mu, log_std):
    """log π(a) for a = tanh(u), summed over the last axis:

        log π(a) = Σᵢ [log N(uᵢ; μᵢ, σᵢ²) − ln(1 − tanh² uᵢ)]

    with σᵢ = exp(log σᵢ). u, mu and log_std have one shape, [n] or
    [batch, n]. Returns shape [] or [batch], finite even at u = ±20.
    """
    raise NotImplementedError("write squashed_log_prob")
