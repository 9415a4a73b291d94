"""Code lab `squashed-logp`: the reference solution."""

import math


def squashed_log_prob(xp, u, mu, log_std):
    """log π(tanh u) = Σᵢ [log N(uᵢ; μᵢ, σᵢ²) − ln(1 − tanh² uᵢ)]."""
    z = (u - mu) / xp.exp(log_std)
    gaussian = -0.5 * z**2 - log_std - 0.5 * math.log(2 * math.pi)
    # ln(1 − tanh²u) = 2(ln 2 − u − softplus(−2u)), finite even where
    # tanh u rounds to ±1
    log_det = 2.0 * (math.log(2.0) - u - xp.logaddexp(0.0, -2.0 * u))
    return xp.sum(gaussian - log_det, axis=-1)
