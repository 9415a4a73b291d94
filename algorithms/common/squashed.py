"""The tanh-squashed diagonal Gaussian policy of SAC, with its log-probability correction.

SAC (chapter 7) samples u ~ N(μ, σ²) and acts a = bias + scale · tanh(u), so actions stay inside a
Box. The density of a follows from the change of variables a = g(u), applied per action dimension:

    log π(a|s) = log N(u; μ, σ²) − Σᵢ log(scaleᵢ · (1 − tanh²uᵢ))

and 1 − tanh²u is written as 4 / (e^u + e^−u)², i.e. log(1 − tanh²u) = 2 (log 2 − u − softplus(−2u)),
which stays finite when tanh u rounds to ±1 in float32.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

_LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


def gaussian_log_prob(u, mean, log_std):
    """log N(u; μ, σ²) summed over the last axis."""
    z = (u - mean) * jnp.exp(-log_std)
    return jnp.sum(-0.5 * z**2 - log_std - _LOG_SQRT_2PI, axis=-1)


def log_det_tanh_jacobian(u):
    """Σᵢ log(1 − tanh²uᵢ) over the last axis, computed stably."""
    return jnp.sum(2.0 * (math.log(2.0) - u - jax.nn.softplus(-2.0 * u)), axis=-1)


def log_prob_from_pre_tanh(u, mean, log_std, scale=1.0):
    """log π(a) for a = bias + scale·tanh(u): log N(u) − Σ log(scale·(1 − tanh²u))."""
    log_scale = jnp.sum(jnp.log(jnp.broadcast_to(jnp.asarray(scale, u.dtype), u.shape)), axis=-1)
    return gaussian_log_prob(u, mean, log_std) - log_det_tanh_jacobian(u) - log_scale


def log_prob(action, mean, log_std, scale=1.0, bias=0.0, eps: float = 1e-6):
    """log π(a) of a given action (inverts the squash with atanh; clipped just inside ±1)."""
    y = jnp.clip((action - bias) / scale, -1.0 + eps, 1.0 - eps)
    return log_prob_from_pre_tanh(jnp.arctanh(y), mean, log_std, scale)


def sample(key, mean, log_std, scale=1.0, bias=0.0):
    """Reparameterised sample a = bias + scale·tanh(μ + σ ε), ε ~ N(0, I); returns (a, log π(a))."""
    u = mean + jnp.exp(log_std) * jax.random.normal(key, mean.shape, mean.dtype)
    action = bias + scale * jnp.tanh(u)
    return action, log_prob_from_pre_tanh(u, mean, log_std, scale)


def mode(mean, scale=1.0, bias=0.0):
    """The deterministic action used for evaluation: bias + scale·tanh(μ)."""
    return bias + scale * jnp.tanh(mean)
