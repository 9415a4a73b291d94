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
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from algorithms.common import squashed
from algorithms.common.mlp import apply_mlp, init_mlp
from algorithms.common.params_io import flatten_params, unflatten_params
from algorithms.common.polyak import polyak_update
from algorithms.common.replay import (
    OffPolicyAgent,
    check_continuous_spaces,
    make_continuous_env,
    observation_normalizer,
    run_off_policy,
)

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0  # keeps σ in [0.007, 7.4]: no collapse, no blow-up


@dataclass(frozen=True)
class Config:
    """SAC's knobs. The defaults solve mini_envs/CartPoleContinuous-v0.

    Why τ = 0.05 and not the papers' 0.005: the target network lags the critic, so a value
    ~1/(1 − γ) = 100 (cart-pole's +1 per step) is approached with a time constant of about
    1/(τ (1 − γ)) updates: 20 000 at τ = 0.005, longer than the whole budget, but 2 000 at τ = 0.05.
    The ``q_estimate`` metric shows the lag directly.
    """

    total_steps: int = 30_000  # env steps to train for
    seed: int = 0  # seeds the env, the networks, the action samples and the replay sampling
    gamma: float = 0.99  # discount γ in the soft target y (chapter 7, "The machinery around it")
    tau: float = 0.05  # Polyak rate φ′ ← τφ + (1 − τ)φ′ (chapter 6); see the note on τ below
    actor_lr: float = 1e-3  # Adam step size for θ (chapter 7, "Two changes to DDPG")
    critic_lr: float = 1e-3  # Adam step size for the critics φ₁, φ₂ (chapter 6)
    alpha_lr: float = 1e-3  # Adam step size for log α (autotuning only; chapter 7)
    hidden_sizes: tuple[int, ...] = (64, 64)  # ReLU layers of the actor and of each critic
    batch_size: int = 256  # transitions per minibatch
    buffer_size: int = 100_000  # replay capacity, oldest dropped first (chapter 6, "Keep every transition")
    warmup_steps: int = 1_000  # uniform random actions before the first update (fills D; chapter 6)
    update_every: int = 50  # env steps between fused update calls (speed only, not the UTD ratio)
    updates_per_step: float = 1.0  # gradient updates per env step: the update-to-data ratio (ch. 6)
    probe_episodes: int = 10  # last episodes whose Q(s₀, μ(s₀)) vs return is logged (ch. 6, overestimation)
    normalize_observations: bool = False  # feed the networks (s − running mean) / running std
    autotune_alpha: bool = True  # learn α toward the target entropy (ch. 7, "The temperature dial"); False: fixed
    alpha: float = 0.2  # the fixed α, or the starting α when autotuning (chapter 7, "The temperature dial")
    target_entropy: float | None = None  # H̄; None means −dim(A), the usual choice (chapter 7)


class State(NamedTuple):
    actor: Any  # θ: MLP s ↦ (mean, log σ) of the pre-squash Gaussian
    critics: tuple  # (φ₁, φ₂)
    critics_target: tuple  # (φ′₁, φ′₂)
    log_alpha: jax.Array  # log α, so α = e^{log α} stays positive
    actor_opt: Any
    critic_opt: Any
    alpha_opt: Any
    key: jax.Array


def sac_target(reward, discount, done, q1_next, q2_next, alpha, logp_next):
    """y = r + γ (1 − done) (min(Q′₁(s′, a′), Q′₂(s′, a′)) − α log π(a′|s′))."""
    return reward + discount * (1.0 - done) * (jnp.minimum(q1_next, q2_next) - alpha * logp_next)


def alpha_loss(log_alpha, logp, target_entropy):
    """L(α) = mean(−log α · (log π(a|s) + H̄)): its gradient raises α when H = −E log π < H̄."""
    return jnp.mean(-log_alpha * jax.lax.stop_gradient(logp + target_entropy))


def init_actor(key, obs_dim: int, act_dim: int, hidden) -> list:
    return init_mlp(key, [obs_dim, *hidden, 2 * act_dim], final_scale=0.01)


def init_critic(key, obs_dim: int, act_dim: int, hidden) -> list:
    return init_mlp(key, [obs_dim + act_dim, *hidden, 1])


def gaussian_params(actor, obs):
    """(μ, log σ) of the pre-squash Gaussian; log σ is squashed smoothly into its bounds."""
    mean, raw = jnp.split(apply_mlp(actor, obs, jax.nn.relu), 2, axis=-1)
    log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (jnp.tanh(raw) + 1.0)
    return mean, log_std


def q_value(critic, obs, action):
    """Qφ(s, a), one number per row."""
    return apply_mlp(critic, jnp.concatenate([obs, action], axis=-1), jax.nn.relu)[..., 0]


def make_agent(config: Config, env) -> OffPolicyAgent:
    """Build SAC's initial state and its jitted explore / update / Q functions for ``env``."""
    obs_dim = int(np.prod(env.observation_space.shape))
    act_dim = int(np.prod(env.action_space.shape))
    low = jnp.asarray(env.action_space.low, jnp.float32).reshape(-1)
    high = jnp.asarray(env.action_space.high, jnp.float32).reshape(-1)
    scale, bias = (high - low) / 2.0, (high + low) / 2.0
    target_entropy = -float(act_dim) if config.target_entropy is None else config.target_entropy
    actor_optim = optax.adam(config.actor_lr)
    critic_optim = optax.adam(config.critic_lr)
    alpha_optim = optax.adam(config.alpha_lr)

    key, k_actor, k_q1, k_q2 = jax.random.split(jax.random.PRNGKey(config.seed), 4)
    actor = init_actor(k_actor, obs_dim, act_dim, config.hidden_sizes)
    critics = tuple(init_critic(k, obs_dim, act_dim, config.hidden_sizes) for k in (k_q1, k_q2))
    log_alpha = jnp.log(jnp.float32(config.alpha))
    state = State(
        actor, critics, critics, log_alpha, actor_optim.init(actor), critic_optim.init(critics),
        alpha_optim.init(log_alpha), key,
    )

    def sample_action(theta, obs, key):
        """ã = bias + scale · tanh(μ + σ ε) and log πθ(ã|s) with the tanh correction."""
        mean, log_std = gaussian_params(theta, obs)
        return squashed.sample(key, mean, log_std, scale, bias)

    def update_one(state: State, batch):
        key, k_next, k_pi = jax.random.split(state.key, 3)
        alpha = jnp.exp(state.log_alpha)

        # critics: regress both onto the soft target y
        next_action, logp_next = sample_action(state.actor, batch["next_obs"], k_next)
        q1_next, q2_next = (q_value(phi, batch["next_obs"], next_action) for phi in state.critics_target)
        y = jax.lax.stop_gradient(
            sac_target(batch["reward"], config.gamma, batch["done"], q1_next, q2_next, alpha, logp_next)
        )

        def critic_loss(critics):
            qs = [q_value(phi, batch["obs"], batch["action"]) for phi in critics]
            return sum(jnp.mean((q - y) ** 2) for q in qs), qs[0]  # Σⱼ mean (Qφⱼ(s, a) − y)²

        (loss_q, q1), grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critics)
        updates, critic_opt = critic_optim.update(grads, state.critic_opt, state.critics)
        critics = optax.apply_updates(state.critics, updates)

        # actor: minimise α log π(ã|s) − min Q(s, ã), the gradient flowing through ã = fθ(ε; s)
        def actor_loss(theta):
            action, logp = sample_action(theta, batch["obs"], k_pi)
            q = jnp.minimum(*(q_value(phi, batch["obs"], action) for phi in critics))
            return jnp.mean(alpha * logp - q), logp

        (loss_pi, logp), grads = jax.value_and_grad(actor_loss, has_aux=True)(state.actor)
        updates, actor_opt = actor_optim.update(grads, state.actor_opt, state.actor)
        actor = optax.apply_updates(state.actor, updates)

        # temperature: move log α so that −E[log π] approaches H̄
        loss_alpha, grad_alpha = jax.value_and_grad(alpha_loss)(state.log_alpha, logp, target_entropy)
        if config.autotune_alpha:
            updates, alpha_opt = alpha_optim.update(grad_alpha, state.alpha_opt, state.log_alpha)
            log_alpha = optax.apply_updates(state.log_alpha, updates)
        else:
            log_alpha, alpha_opt = state.log_alpha, state.alpha_opt

        state = State(
            actor, critics, polyak_update(state.critics_target, critics, config.tau), log_alpha,
            actor_opt, critic_opt, alpha_opt, key,
        )
        metrics = {
            "critic_loss": loss_q,
            "actor_loss": loss_pi,
            "alpha_loss": loss_alpha,
            "alpha": jnp.exp(log_alpha),
            "entropy": -jnp.mean(logp),  # H ≈ −mean log π(ã|s), a one-sample estimate per state
            "q_mean": jnp.mean(q1),
        }
        return state, metrics

    @jax.jit
    def update(state: State, batches):
        state, metrics = jax.lax.scan(update_one, state, batches)
        return state, jax.tree.map(jnp.mean, metrics)

    @jax.jit
    def sampled_action(actor, key, obs):
        key, k_act = jax.random.split(key)
        return sample_action(actor, obs, k_act)[0], key

    def explore(state: State, obs):
        action, key = sampled_action(state.actor, state.key, obs)  # jit sees only θ and the key
        return action, state._replace(key=key)

    @jax.jit
    def q_of_policy(state: State, obs):
        mean, _ = gaussian_params(state.actor, obs)
        return q_value(state.critics[0], obs, squashed.mode(mean, scale, bias))

    def export(state: State) -> dict[str, np.ndarray]:
        tree = {"actor": state.actor, "critics": list(state.critics), "log_alpha": state.log_alpha}
        return flatten_params(jax.device_get(tree))

    return OffPolicyAgent(state, explore, update, q_of_policy, export)


#: The trainer's space check: Box observations and a bounded Box action, else a one-line ValueError.
check_spaces = check_continuous_spaces


def train(config: Config, env_id: str) -> Iterator:
    """Train SAC on ``env_id`` for ``config.total_steps`` env steps, yielding interface events."""
    env = make_continuous_env(env_id, "sac")
    yield from run_off_policy(env, make_agent(config, env), config)


def make_policy(params: dict[str, Any], env_id: str, config: Config):
    """Deterministic evaluation policy: the squashed mean, a = bias + scale · tanh(μθ(s))."""
    env = make_continuous_env(env_id, "sac")
    low = np.asarray(env.action_space.low, np.float32).reshape(-1)
    high = np.asarray(env.action_space.high, np.float32).reshape(-1)
    shape, obs_shape = env.action_space.shape, env.observation_space.shape
    env.close()
    actor = jax.tree.map(jnp.asarray, unflatten_params(params)["actor"])
    normalize = observation_normalizer(params)  # identity unless the run normalised observations
    scale, bias = (high - low) / 2.0, (high + low) / 2.0
    act = jax.jit(lambda obs: squashed.mode(gaussian_params(actor, obs)[0], scale, bias))

    def act_fn(obs: np.ndarray) -> np.ndarray:
        """One observation -> one action; a batch (n, obs_dim) -> n actions."""
        obs = np.asarray(obs, np.float32)
        batch = normalize(obs.reshape(-1, int(np.prod(obs_shape))))
        actions = np.asarray(act(jnp.asarray(batch)))
        return actions.reshape(shape) if obs.shape == obs_shape else actions.reshape(-1, *shape)

    return act_fn
