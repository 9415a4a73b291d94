"""SAC: soft actor-critic, maximising return plus α times the policy's entropy (chapter 7).

Pseudo-code (chapter 7, "Soft actor-critic"), which this module follows:

    for each env step:
        a ~ πθ(·|s), a tanh-squashed Gaussian (uniform during warm-up); store (s, a, r, s′, done)
        every ``update_every`` steps, ``update_every · updates_per_step`` times, on a minibatch B:
            a′ ~ πθ(·|s′)
            y = r + γ (1 − done) (minⱼ Qφ′ⱼ(s′, a′) − α log πθ(a′|s′))     the soft target
            φⱼ ← φⱼ − ∇φⱼ mean (Qφⱼ(s, a) − y)²,  j = 1, 2
            θ ← θ − ∇θ mean (α log πθ(ã|s) − minⱼ Qφⱼ(s, ã)),  ã = fθ(ε; s) reparameterised
            log α ← log α − ∇ mean(−log α · (log πθ(ã|s) + H̄))              only if autotuning
            φ′ⱼ ← τ φⱼ + (1 − τ) φ′ⱼ

The temperature α trades reward for entropy. With ``autotune_alpha`` it is learned so that the
policy's entropy H = −E[log π] stays near the target H̄ = −dim(A): α grows when H < H̄ and shrinks
when H > H̄. With ``autotune_alpha=False`` it stays at ``alpha``.
"""

from __future__ import annotations

from collections.abc import Iterator
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from algorithms.common import squashed
from algorithms.common.mlp import apply_mlp, host_relu, init_mlp
from algorithms.common.offpolicy import (
    ActionBox,
    fused_updates,
    run_off_policy,
    saved_actor_policy,
)
from algorithms.common.optim import init_optimizer
from algorithms.common.params_io import flatten_params
from algorithms.common.polyak import polyak_update
from algorithms.config.sac import Config

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0  # keeps σ in [0.007, 7.4]: no collapse, no blow-up


class State(NamedTuple):
    actor: Any  # θ: MLP s ↦ (mean, log σ) of the pre-squash Gaussian
    critics: tuple  # (φ₁, φ₂)
    critics_target: tuple  # (φ′₁, φ′₂)
    log_alpha: jax.Array  # log α, so α = e^{log α} stays positive
    actor_opt: Any
    critic_opt: Any
    alpha_opt: Any
    key: jax.Array  # draws the actions sampled inside the update


def sac_target(reward, discount, done, q1_next, q2_next, alpha, logp_next):
    """y = r + γ (1 − done) (min(Q′₁(s′, a′), Q′₂(s′, a′)) − α log π(a′|s′))."""
    return reward + discount * (1.0 - done) * (jnp.minimum(q1_next, q2_next) - alpha * logp_next)


def alpha_loss(log_alpha, logp, target_entropy):
    """L(α) = mean(−log α · (log π(a|s) + H̄)): its gradient raises α when H = −E log π < H̄."""
    return jnp.mean(-log_alpha * jax.lax.stop_gradient(logp + target_entropy))


def target_entropy(config: Config, box: ActionBox) -> float:
    """H̄: the configured target, or −dim(A), the usual choice."""
    return -float(box.dim) if config.target_entropy is None else config.target_entropy


def init_actor(rng, obs_dim: int, act_dim: int, hidden) -> list:
    return init_mlp(rng, [obs_dim, *hidden, 2 * act_dim], final_scale=0.01)


def init_critic(rng, obs_dim: int, act_dim: int, hidden) -> list:
    return init_mlp(rng, [obs_dim + act_dim, *hidden, 1])


def squash_log_std(raw, tanh):
    """log σ squashed smoothly into [LOG_STD_MIN, LOG_STD_MAX]."""
    return LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (tanh(raw) + 1.0)


def gaussian_params(actor, obs):
    """(μ, log σ) of the pre-squash Gaussian."""
    mean, raw = jnp.split(apply_mlp(actor, obs, jax.nn.relu), 2, axis=-1)
    return mean, squash_log_std(raw, jnp.tanh)


def q_value(critic, obs, action):
    """Qφ(s, a), one number per row."""
    return apply_mlp(critic, jnp.concatenate([obs, action], axis=-1), jax.nn.relu)[..., 0]


def sample_action(actor, obs, key, box: ActionBox):
    """ã = bias + scale · tanh(μ + σ ε) and log πθ(ã|s) with the tanh correction."""
    mean, log_std = gaussian_params(actor, obs)
    return squashed.sample(key, mean, log_std, box.scale, box.bias)


def init_state(config: Config, rng, obs_dim: int, box: ActionBox) -> State:
    actor = init_actor(rng, obs_dim, box.dim, config.hidden_sizes)
    critics = tuple(init_critic(rng, obs_dim, box.dim, config.hidden_sizes) for _ in range(2))
    log_alpha = jnp.log(jnp.float32(config.alpha))
    return State(actor, critics, critics, log_alpha,
                 init_optimizer(optax.adam(config.actor_lr), actor),
                 init_optimizer(optax.adam(config.critic_lr), critics),
                 init_optimizer(optax.adam(config.alpha_lr), log_alpha),
                 jax.random.PRNGKey(config.seed))


def critic_target(state: State, batch, key, config: Config, box: ActionBox):
    """The soft target y for a minibatch, a′ ~ π(·|s′) drawn with ``key``, and its parts."""
    alpha = jnp.exp(state.log_alpha)
    next_action, logp_next = sample_action(state.actor, batch["next_obs"], key, box)
    q1_next, q2_next = (q_value(phi, batch["next_obs"], next_action) for phi in state.critics_target)
    y = sac_target(batch["reward"], config.gamma, batch["done"], q1_next, q2_next, alpha, logp_next)
    return y, {"q1_next": q1_next, "q2_next": q2_next, "logp_next": logp_next}


def update_one(state: State, batch, config: Config, box: ActionBox):
    """One step each for the critics, the actor and (if autotuning) α, then the Polyak step."""
    key, k_next, k_pi = jax.random.split(state.key, 3)
    alpha = jnp.exp(state.log_alpha)

    # critics: regress both onto the soft target y
    y, _ = critic_target(state, batch, k_next, config, box)
    y = jax.lax.stop_gradient(y)

    def critic_loss(critics):
        qs = [q_value(phi, batch["obs"], batch["action"]) for phi in critics]
        return sum(jnp.mean((q - y) ** 2) for q in qs), qs[0]  # Σⱼ mean (Qφⱼ(s, a) − y)²

    critic_optim = optax.adam(config.critic_lr)
    (loss_q, q1), grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critics)
    updates, critic_opt = critic_optim.update(grads, state.critic_opt, state.critics)
    critics = optax.apply_updates(state.critics, updates)

    # actor: minimise α log π(ã|s) − min Q(s, ã), the gradient flowing through ã = fθ(ε; s)
    def actor_loss(theta):
        action, logp = sample_action(theta, batch["obs"], k_pi, box)
        q = jnp.minimum(*(q_value(phi, batch["obs"], action) for phi in critics))
        return jnp.mean(alpha * logp - q), logp

    actor_optim = optax.adam(config.actor_lr)
    (loss_pi, logp), grads = jax.value_and_grad(actor_loss, has_aux=True)(state.actor)
    updates, actor_opt = actor_optim.update(grads, state.actor_opt, state.actor)
    actor = optax.apply_updates(state.actor, updates)

    # temperature: move log α so that −E[log π] approaches H̄
    loss_alpha, grad_alpha = jax.value_and_grad(alpha_loss)(
        state.log_alpha, logp, target_entropy(config, box))
    if config.autotune_alpha:
        alpha_optim = optax.adam(config.alpha_lr)
        updates, alpha_opt = alpha_optim.update(grad_alpha, state.alpha_opt, state.log_alpha)
        log_alpha = optax.apply_updates(state.log_alpha, updates)
    else:
        log_alpha, alpha_opt = state.log_alpha, state.alpha_opt

    state = State(actor, critics, polyak_update(state.critics_target, critics, config.tau),
                  log_alpha, actor_opt, critic_opt, alpha_opt, key)
    metrics = {
        "critic_loss": loss_q,
        "actor_loss": loss_pi,
        "alpha_loss": loss_alpha,
        "alpha": jnp.exp(log_alpha),
        "entropy": -jnp.mean(logp),  # H ≈ −mean log π(ã|s), a one-sample estimate per state
        "q_mean": jnp.mean(q1),
    }
    return state, metrics


@partial(jax.jit, static_argnames=("config", "box"))
def update(state: State, batches, config: Config, box: ActionBox):
    """``update_one`` on each minibatch of ``batches`` in turn; the metrics are their means."""
    return fused_updates(update_one, state, batches, config, box)


#: The chapter table `tutor inspect` fills from ``probe``: chapter 7's soft target.
PROBE_TABLE = "soft-target"


@partial(jax.jit, static_argnames=("config", "box"))
def probe(before: State, after: State, batch, config: Config, box: ActionBox) -> dict:
    """The first minibatch of an update call as its first update saw it (from ``before``, with
    the same draws): per sample the soft target's parts (both target critics, log π(a′|s′), α)
    and y, Q₁, Q₂; the policy's entropy against its target."""
    n = config.probe_samples
    _, k_next, k_pi = jax.random.split(before.key, 3)
    y, parts = critic_target(before, batch, k_next, config, box)
    _, logp = sample_action(before.actor, batch["obs"], k_pi, box)
    return {"reward": batch["reward"][:n], "done": batch["done"][:n],
            **{k: v[:n] for k, v in parts.items()}, "alpha": jnp.exp(before.log_alpha),
            "target": y[:n], "q1": q_value(before.critics[0], batch["obs"][:n], batch["action"][:n]),
            "q2": q_value(before.critics[1], batch["obs"][:n], batch["action"][:n]),
            "entropy": -jnp.mean(logp), "target_entropy": jnp.float32(target_entropy(config, box))}



def act(actor, obs: np.ndarray, config: Config, box: ActionBox, rng=None) -> np.ndarray:
    """With numpy on a host copy of θ: a = bias + scale · tanh(μ + σ ε), ε ~ N(0, I); the
    squashed mean bias + scale · tanh(μ) when ``rng`` is None (evaluation)."""
    mean, raw = np.split(apply_mlp(actor, obs, host_relu), 2, axis=-1)
    u = mean
    if rng is not None:
        u = mean + np.exp(squash_log_std(raw, np.tanh)) * rng.standard_normal(mean.shape)
    return (box.bias + box.scale * np.tanh(u)).astype(np.float32)


@partial(jax.jit, static_argnames=("config", "box"))
def q_of_policy(state: State, obs, config: Config, box: ActionBox):
    """Q₁(s, ·) at the squashed mean action, for a batch of states."""
    mean, _ = gaussian_params(state.actor, obs)
    return q_value(state.critics[0], obs, squashed.mode(mean, box.scale, box.bias))


def export(state: State) -> dict[str, np.ndarray]:
    tree = {"actor": state.actor, "critics": list(state.critics), "log_alpha": state.log_alpha}
    return flatten_params(jax.device_get(tree))


def train(config: Config, env_id: str) -> Iterator:
    """Train SAC on ``env_id`` for ``config.total_steps`` env steps, yielding interface events."""
    yield from run_off_policy(config, env_id, init_state=init_state, update=update, probe=probe,
                              act=act, q_value=q_of_policy, export=export)


def make_policy(params: dict[str, Any], env_id: str, config: Config):
    """Deterministic evaluation policy: the squashed mean, a = bias + scale · tanh(μθ(s))."""
    return saved_actor_policy(params, env_id, config, act)
