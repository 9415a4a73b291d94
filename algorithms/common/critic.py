"""Fitting the value baseline V_φ by regression on the returns (REINFORCE, NPG, TRPO).

    φ ← argmin_φ ½ E_t[(V_φ(s_t) − R̂_t)²]   approximately: a few epochs of minibatch Adam.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from algorithms.common.policy import value


def value_loss(value_params, obs: jax.Array, returns: jax.Array) -> jax.Array:
    """½ E[(V_φ(s) − R̂)²]."""
    return 0.5 * jnp.mean((value(value_params, obs) - returns) ** 2)


def fit_value(
    value_params,
    opt_state,
    optimizer: optax.GradientTransformation,
    obs: jax.Array,
    returns: jax.Array,
    shuffles: jax.Array,
    minibatches: int,
):
    """One pass per row of ``shuffles`` (a permutation of the batch indices), each of
    ``minibatches`` Adam steps on (s, R̂); jit-compatible.

    Returns ``(value_params, opt_state, loss before fitting, loss after)``.
    """
    n = obs.shape[0]
    size = n // minibatches
    grad_fn = jax.grad(value_loss)

    def step(carry, indices):
        params, state = carry
        grads = grad_fn(params, obs[indices], returns[indices])
        updates, state = optimizer.update(grads, state, params)
        return (optax.apply_updates(params, updates), state), None

    def epoch(carry, perm):
        return jax.lax.scan(step, carry, perm[: size * minibatches].reshape(minibatches, size))

    before = value_loss(value_params, obs, returns)
    (value_params, opt_state), _ = jax.lax.scan(epoch, (value_params, opt_state), shuffles)
    return value_params, opt_state, before, value_loss(value_params, obs, returns)
