"""DDPG: a deterministic actor μθ(s) climbing a learned critic Qφ(s, a) (chapter 6).

Pseudo-code (chapter 6, "Deep deterministic policy gradient"), which this module follows:

    for each env step:
        a = clip(μθ(s) + ε),  ε ~ N(0, σ²)            exploration noise (uniform during warm-up)
        store (s, a, r, s′, done) in the replay buffer D
        every ``update_every`` steps, ``update_every · updates_per_step`` times:
            sample a minibatch B from D
            y = r + γ (1 − done) Qφ′(s′, μθ′(s′))      target from the *target* networks
            φ ← φ − ∇φ mean (Qφ(s, a) − y)²            critic: regress onto y
            θ ← θ + ∇θ mean Qφ(s, μθ(s))               actor: deterministic policy gradient,
                 = mean ∇aQφ(s, a)|a=μθ(s) · ∇θ μθ(s)  the chain rule, written out below
            φ′ ← τ φ + (1 − τ) φ′;  θ′ ← τ θ + (1 − τ) θ′

Every update of the minibatch loop is one call of the jitted ``update_one``; ``lax.scan`` fuses
the ``update_every · updates_per_step`` of them into one compiled call.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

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


@dataclass(frozen=True)
class Config:
    """DDPG's knobs. The defaults solve mini_envs/CartPoleContinuous-v0.

    Why τ = 0.05 and not the papers' 0.005: the target network lags the critic, so a value
    ~1/(1 − γ) = 100 (cart-pole's +1 per step) is approached with a time constant of about
    1/(τ (1 − γ)) updates: 20 000 at τ = 0.005, longer than the whole budget, but 2 000 at τ = 0.05.
    The ``q_estimate`` metric shows the lag directly.
    """

    total_steps: int = 50_000  # env steps to train for
    seed: int = 0  # seeds the env, the networks, the noise and the replay sampling
    gamma: float = 0.99  # discount γ in the target y = r + γ(1 − d)Q′ (chapter 6, "Keep every transition")
    tau: float = 0.05  # Polyak rate φ′ ← τφ + (1 − τ)φ′ (chapter 6); see the note on τ below
    actor_lr: float = 1e-3  # Adam step size for θ (chapter 6, "The actor follows the critic's slope")
    critic_lr: float = 1e-3  # Adam step size for φ, the critic fitted to the targets (chapter 6)
    hidden_sizes: tuple[int, ...] = (64, 64)  # ReLU layers of the actor and of the critic
    batch_size: int = 256  # transitions per minibatch
    buffer_size: int = 100_000  # replay capacity, oldest dropped first (chapter 6, "Keep every transition")
    warmup_steps: int = 1_000  # uniform random actions before the first update (fills D; chapter 6)
    update_every: int = 50  # env steps between fused update calls (speed only, not the UTD ratio)
    updates_per_step: float = 1.0  # gradient updates per env step: the update-to-data ratio (ch. 6)
    exploration_noise: float = 0.1  # σ of the action noise, in half-Box units (ch. 6, "Exploration is bolted on")
    probe_episodes: int = 10  # last episodes whose Q(s₀, μ(s₀)) vs return is logged (ch. 6, overestimation)
    normalize_observations: bool = False  # feed the networks (s − running mean) / running std


class State(NamedTuple):
    actor: Any  # θ
    critic: Any  # φ
    actor_target: Any  # θ′
    critic_target: Any  # φ′
    actor_opt: Any
    critic_opt: Any
    key: jax.Array


def init_actor(key, obs_dim: int, act_dim: int, hidden) -> list:
    return init_mlp(key, [obs_dim, *hidden, act_dim], final_scale=0.01)


def init_critic(key, obs_dim: int, act_dim: int, hidden) -> list:
    return init_mlp(key, [obs_dim + act_dim, *hidden, 1])


def policy(actor, obs, scale, bias):
    """μθ(s) = bias + scale · tanh(MLP(s)): always inside the action Box."""
    return bias + scale * apply_mlp(actor, obs, jax.nn.relu, jnp.tanh)


def q_value(critic, obs, action):
    """Qφ(s, a), one number per row."""
    return apply_mlp(critic, jnp.concatenate([obs, action], axis=-1), jax.nn.relu)[..., 0]


def ddpg_target(reward, discount, done, q_next):
    """y = r + γ (1 − done) Q′(s′, μ′(s′))."""
    return reward + discount * (1.0 - done) * q_next


def action_gradient(q_fn, obs, action):
    """∇a Q(s, a) at the given actions, one row per state (each row's Q depends on its own a)."""
    return jax.grad(lambda a: jnp.sum(q_fn(obs, a)))(action)


def deterministic_policy_gradient(policy_fn, q_fn, actor, obs):
    """∇θ J = mean over the batch of ∇aQ(s, a)|a=μθ(s) · ∇θ μθ(s), with both factors explicit.

    Returns the *ascent* direction for θ and the mean Q(s, μθ(s)).
    """
    action, pull_back = jax.vjp(lambda theta: policy_fn(theta, obs), actor)  # a = μθ(s), and v ↦ v·∇θμ
    dq_da = action_gradient(q_fn, obs, action)  # ∇aQ(s, a) at a = μθ(s), shape (batch, act_dim)
    (grad_theta,) = pull_back(dq_da / obs.shape[0])  # chain rule: ∇aQ · ∇θμ, averaged
    return grad_theta, jnp.mean(q_fn(obs, action))


def make_agent(config: Config, env) -> OffPolicyAgent:
    """Build DDPG's initial state and its jitted explore / update / Q functions for ``env``."""
    obs_dim = int(np.prod(env.observation_space.shape))
    act_dim = int(np.prod(env.action_space.shape))
    low = jnp.asarray(env.action_space.low, jnp.float32).reshape(-1)
    high = jnp.asarray(env.action_space.high, jnp.float32).reshape(-1)
    scale, bias = (high - low) / 2.0, (high + low) / 2.0
    actor_optim = optax.adam(config.actor_lr)
    critic_optim = optax.adam(config.critic_lr)

    key, k_actor, k_critic = jax.random.split(jax.random.PRNGKey(config.seed), 3)
    actor = init_actor(k_actor, obs_dim, act_dim, config.hidden_sizes)
    critic = init_critic(k_critic, obs_dim, act_dim, config.hidden_sizes)
    state = State(actor, critic, actor, critic, actor_optim.init(actor), critic_optim.init(critic), key)

    def mu(theta, obs):
        return policy(theta, obs, scale, bias)

    def update_one(state: State, batch):
        obs, action, reward = batch["obs"], batch["action"], batch["reward"]
        # critic: regress Qφ(s, a) onto y, with y held fixed
        q_next = q_value(state.critic_target, batch["next_obs"], mu(state.actor_target, batch["next_obs"]))
        y = jax.lax.stop_gradient(ddpg_target(reward, config.gamma, batch["done"], q_next))

        def critic_loss(phi):
            q = q_value(phi, obs, action)
            return jnp.mean((q - y) ** 2), q  # L(φ) = mean (Qφ(s, a) − y)²

        (loss_q, q), grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critic)
        updates, critic_opt = critic_optim.update(grads, state.critic_opt, state.critic)
        critic = optax.apply_updates(state.critic, updates)

        # actor: ascend mean Qφ(s, μθ(s)) through the freshly updated critic
        ascent, q_pi = deterministic_policy_gradient(mu, lambda s, a: q_value(critic, s, a), state.actor, obs)
        descent = jax.tree.map(jnp.negative, ascent)  # optax minimises, so hand it −∇θJ
        updates, actor_opt = actor_optim.update(descent, state.actor_opt, state.actor)
        actor = optax.apply_updates(state.actor, updates)

        state = State(
            actor,
            critic,
            polyak_update(state.actor_target, actor, config.tau),
            polyak_update(state.critic_target, critic, config.tau),
            actor_opt,
            critic_opt,
            state.key,
        )
        metrics = {"critic_loss": loss_q, "actor_objective": q_pi, "q_mean": jnp.mean(q)}
        return state, metrics

    @jax.jit
    def update(state: State, batches):
        state, metrics = jax.lax.scan(update_one, state, batches)
        return state, jax.tree.map(jnp.mean, metrics)

    @jax.jit
    def noisy_action(actor, key, obs):
        key, k_noise = jax.random.split(key)
        noise = config.exploration_noise * scale * jax.random.normal(k_noise, (act_dim,))
        return jnp.clip(mu(actor, obs) + noise, low, high), key  # a = clip(μθ(s) + ε)

    def explore(state: State, obs):
        action, key = noisy_action(state.actor, state.key, obs)  # jit sees only θ, not the whole state
        return action, state._replace(key=key)

    @jax.jit
    def q_of_policy(state: State, obs):
        return q_value(state.critic, obs, mu(state.actor, obs))

    def export(state: State) -> dict[str, np.ndarray]:
        return flatten_params(jax.device_get({"actor": state.actor, "critic": state.critic}))

    return OffPolicyAgent(state, explore, update, q_of_policy, export)


#: The trainer's space check: Box observations and a bounded Box action, else a one-line ValueError.
check_spaces = check_continuous_spaces


def train(config: Config, env_id: str) -> Iterator:
    """Train DDPG on ``env_id`` for ``config.total_steps`` env steps, yielding interface events."""
    env = make_continuous_env(env_id, "ddpg")
    yield from run_off_policy(env, make_agent(config, env), config)


def make_policy(params: dict[str, Any], env_id: str, config: Config):
    """Deterministic evaluation policy a = μθ(s) from a ``Finished.params`` dict."""
    return actor_policy(params, env_id, "ddpg")


def actor_policy(params: dict[str, Any], env_id: str, algorithm: str):
    """``obs -> μθ(obs)`` as NumPy, from the ``actor/...`` arrays of a flat params dict."""
    env = make_continuous_env(env_id, algorithm)
    low = np.asarray(env.action_space.low, np.float32).reshape(-1)
    high = np.asarray(env.action_space.high, np.float32).reshape(-1)
    shape, obs_shape = env.action_space.shape, env.observation_space.shape
    env.close()
    actor = jax.tree.map(jnp.asarray, unflatten_params(params)["actor"])
    normalize = observation_normalizer(params)  # identity unless the run normalised observations
    act = jax.jit(lambda obs: policy(actor, obs, (high - low) / 2.0, (high + low) / 2.0))

    def act_fn(obs: np.ndarray) -> np.ndarray:
        """One observation -> one action; a batch (n, obs_dim) -> n actions."""
        obs = np.asarray(obs, np.float32)
        batch = normalize(obs.reshape(-1, int(np.prod(obs_shape))))
        actions = np.asarray(act(jnp.asarray(batch)))
        return actions.reshape(shape) if obs.shape == obs_shape else actions.reshape(-1, *shape)

    return act_fn
