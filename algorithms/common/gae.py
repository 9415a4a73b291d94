"""Generalised advantage estimation (GAE) and its λ = 1 special case, reward-to-go."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def gae(
    rewards: jax.Array,
    values: jax.Array,
    dones: jax.Array,
    last_value: jax.Array,
    gamma: float,
    lam: float,
) -> tuple[jax.Array, jax.Array]:
    """Advantages and value targets for a rollout of shape ``[T, ...]`` (time first).

    ``dones[t]`` marks that the episode ended at step t (terminated *or* truncated), so nothing is
    bootstrapped across it; a truncated step should already carry γ·V(final obs) in its reward.
    ``last_value`` is V(s_T) for the state after the last step. Returns ``(advantages, returns)``
    with returns = advantages + values (the TD(λ) targets).
    """
    next_values = jnp.concatenate([values[1:], last_value[None]], axis=0)
    not_done = 1.0 - dones.astype(jnp.float32)
    # δ_t = r_t + γ V(s_{t+1}) − V(s_t)
    deltas = rewards + gamma * next_values * not_done - values

    def backward(next_adv, inputs):
        delta, nd = inputs
        # Â_t = δ_t + γλ Â_{t+1}
        adv = delta + gamma * lam * nd * next_adv
        return adv, adv

    _, advantages = jax.lax.scan(
        backward, jnp.zeros_like(last_value), (deltas, not_done), reverse=True
    )
    return advantages, advantages + values


def reward_to_go(
    rewards: jax.Array, dones: jax.Array, last_value: jax.Array, gamma: float
) -> jax.Array:
    """Ĝ_t = Σ_{k≥t} γ^{k−t} r_k within the episode, bootstrapped with V(s_T) if it is cut off."""

    def backward(next_return, inputs):
        reward, done = inputs
        # Ĝ_t = r_t + γ Ĝ_{t+1}
        ret = reward + gamma * (1.0 - done.astype(jnp.float32)) * next_return
        return ret, ret

    _, returns = jax.lax.scan(backward, last_value, (rewards, dones), reverse=True)
    return returns
