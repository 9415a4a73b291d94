"""Categorical and diagonal-Gaussian action distributions: log-prob, entropy, KL (sampling
happens on the host, ``policy.sample_on_host``).

Plain functions on arrays; the last axis is the action axis. A categorical is given by its logits,
a diagonal Gaussian by ``(mean, log_std)`` with ``log_std`` broadcastable to ``mean``.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

_LOG_2PI = math.log(2.0 * math.pi)


# --- categorical ----------------------------------------------------------------------------------
def categorical_log_prob(logits: jax.Array, actions: jax.Array) -> jax.Array:
    """log π(a) = logits_a − logsumexp(logits)."""
    log_p = jax.nn.log_softmax(logits, axis=-1)
    return jnp.take_along_axis(log_p, actions[..., None].astype(jnp.int32), axis=-1)[..., 0]


def categorical_entropy(logits: jax.Array) -> jax.Array:
    """H(π) = −Σ_a π(a) log π(a)."""
    log_p = jax.nn.log_softmax(logits, axis=-1)
    return -jnp.sum(jnp.exp(log_p) * log_p, axis=-1)


def categorical_kl(logits_p: jax.Array, logits_q: jax.Array) -> jax.Array:
    """KL(p‖q) = Σ_a p(a) (log p(a) − log q(a))."""
    log_p = jax.nn.log_softmax(logits_p, axis=-1)
    log_q = jax.nn.log_softmax(logits_q, axis=-1)
    return jnp.sum(jnp.exp(log_p) * (log_p - log_q), axis=-1)


# --- diagonal Gaussian ----------------------------------------------------------------------------
def gaussian_log_prob(mean: jax.Array, log_std: jax.Array, actions: jax.Array) -> jax.Array:
    """log π(a) = −½ Σ_i [((a_i − μ_i)/σ_i)² + 2 log σ_i + log 2π]."""
    log_std = jnp.broadcast_to(log_std, jnp.shape(mean))
    z = (actions - mean) * jnp.exp(-log_std)
    return -0.5 * jnp.sum(z**2 + 2.0 * log_std + _LOG_2PI, axis=-1)


def gaussian_entropy(mean: jax.Array, log_std: jax.Array) -> jax.Array:
    """H = Σ_i (log σ_i + ½ log 2πe)."""
    log_std = jnp.broadcast_to(log_std, jnp.shape(mean))
    return jnp.sum(log_std + 0.5 * (_LOG_2PI + 1.0), axis=-1)


def gaussian_kl(
    mean_p: jax.Array, log_std_p: jax.Array, mean_q: jax.Array, log_std_q: jax.Array
) -> jax.Array:
    """KL(p‖q) = Σ_i [log σ_q/σ_p + (σ_p² + (μ_p − μ_q)²) / (2σ_q²) − ½]."""
    log_std_p = jnp.broadcast_to(log_std_p, jnp.shape(mean_p))
    log_std_q = jnp.broadcast_to(log_std_q, jnp.shape(mean_q))
    var_p = jnp.exp(2.0 * log_std_p)
    var_q = jnp.exp(2.0 * log_std_q)
    return jnp.sum(
        log_std_q - log_std_p + (var_p + (mean_p - mean_q) ** 2) / (2.0 * var_q) - 0.5, axis=-1
    )
