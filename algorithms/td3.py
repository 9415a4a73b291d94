"""TD3: DDPG plus three patches against overestimation and a noisy actor (chapter 6).

Each patch has its own switch so a learner can take them away one at a time; with all three off
(``twin_critics=False, target_policy_smoothing=False, policy_delay=1``) this module computes DDPG,
update for update (``tests/test_offpolicy_algorithms.py`` checks it).

    1. twin critics        y = r + γ (1 − done) min(Qφ′₁(s′, a′), Qφ′₂(s′, a′))   both critics regress on y
    2. target smoothing    a′ = clip(μθ′(s′) + clip(ε, −c, c), low, high),  ε ~ N(0, σ²)
    3. delayed actor       θ, θ′ and φ′ change only every ``policy_delay``-th critic update

The actor still follows the deterministic policy gradient ∇aQφ₁(s, a)|a=μθ(s) · ∇θ μθ(s) of DDPG
(``ddpg.deterministic_policy_gradient``), through the first critic only.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from algorithms.common.params_io import flatten_params
from algorithms.common.polyak import polyak_update
from algorithms.common.replay import (
    OffPolicyAgent,
    check_continuous_spaces,
    make_continuous_env,
    run_off_policy,
)
from algorithms.ddpg import (
    actor_policy,
    deterministic_policy_gradient,
    init_actor,
    init_critic,
    policy,
    q_value,
)


@dataclass(frozen=True)
class Config:
    """TD3's knobs: DDPG's, plus one switch per patch. The defaults solve our continuous cart-pole.

    Why τ = 0.05 and not the papers' 0.005: the target network lags the critic, so a value
    ~1/(1 − γ) = 100 (cart-pole's +1 per step) is approached with a time constant of about
    1/(τ (1 − γ)) updates: 20 000 at τ = 0.005, longer than the whole budget, but 2 000 at τ = 0.05.
    The ``q_estimate`` metric shows the lag directly.
    """

    total_steps: int = 30_000  # env steps to train for
    seed: int = 0  # seeds the env, the networks, the noise and the replay sampling
    gamma: float = 0.99  # discount γ in the target y (chapter 6, "TD3: three patches")
    tau: float = 0.05  # Polyak rate φ′ ← τφ + (1 − τ)φ′ (chapter 6); see the note on τ below
    actor_lr: float = 1e-3  # Adam step size for θ (chapter 6, "The actor follows the critic's slope")
    critic_lr: float = 1e-3  # Adam step size for the critics φ₁, φ₂ (chapter 6)
    hidden_sizes: tuple[int, ...] = (64, 64)  # ReLU layers of the actor and of each critic
    batch_size: int = 256  # transitions per minibatch
    buffer_size: int = 100_000  # replay capacity, oldest dropped first (chapter 6, "Keep every transition")
    warmup_steps: int = 1_000  # uniform random actions before the first update (fills D; chapter 6)
    update_every: int = 50  # env steps between fused update calls (speed only, not the UTD ratio)
    updates_per_step: float = 1.0  # gradient updates per env step: the update-to-data ratio (ch. 6)
    exploration_noise: float = 0.2  # σ of the action noise, in half-Box units (ch. 6, "Exploration is bolted on");
    # 0.2, not DDPG's 0.1: the delayed, smoothed TD3 stalled below 475 on 1 of 3 cart-pole seeds at 0.1
    probe_episodes: int = 10  # last episodes whose Q(s₀, μ(s₀)) vs return is logged (ch. 6, overestimation)
    normalize_observations: bool = False  # feed the networks (s − running mean) / running std
    twin_critics: bool = True  # patch 1: bootstrap from min(Q′₁, Q′₂) (chapter 6, "TD3: three patches")
    target_policy_smoothing: bool = True  # patch 2: clipped noise on a′ (chapter 6, "TD3: three patches")
    target_noise: float = 0.2  # σ of the target-action noise, as a fraction of half the Box
    target_noise_clip: float = 0.5  # c: the target noise is clipped to [−c, c] (same units)
    policy_delay: int = 2  # patch 3: one actor + target update per this many critic updates (chapter 6)


class State(NamedTuple):
    actor: Any  # θ
    critics: tuple  # (φ₁,) or (φ₁, φ₂)
    actor_target: Any  # θ′
    critics_target: tuple  # φ′
    actor_opt: Any
    critic_opt: Any
    key: jax.Array
    step: jax.Array  # critic updates done so far (drives the policy delay)


def td3_target(reward, discount, done, q1_next, q2_next=None, twin_critics: bool = True):
    """y = r + γ (1 − done) min(Q′₁(s′, a′), Q′₂(s′, a′)); with ``twin_critics=False``, Q′₁ alone."""
    q_next = jnp.minimum(q1_next, q2_next) if twin_critics else q1_next
    return reward + discount * (1.0 - done) * q_next


def smoothed_target_action(target_action, z, noise, noise_clip, scale, low, high):
    """a′ = clip(μθ′(s′) + clip(ε, −c, c), low, high), ε = σ z, z ~ N(0, 1); σ, c scale with the Box."""
    eps = jnp.clip(noise * z, -noise_clip, noise_clip) * scale
    return jnp.clip(target_action + eps, low, high)


def make_agent(config: Config, env) -> OffPolicyAgent:
    """Build TD3's initial state and its jitted explore / update / Q functions for ``env``."""
    if config.policy_delay < 1:
        raise ValueError(f"policy_delay must be at least 1, got {config.policy_delay}")
    obs_dim = int(np.prod(env.observation_space.shape))
    act_dim = int(np.prod(env.action_space.shape))
    low = jnp.asarray(env.action_space.low, jnp.float32).reshape(-1)
    high = jnp.asarray(env.action_space.high, jnp.float32).reshape(-1)
    scale, bias = (high - low) / 2.0, (high + low) / 2.0
    actor_optim = optax.adam(config.actor_lr)
    critic_optim = optax.adam(config.critic_lr)

    # the same key use as ddpg.make_agent, so that with the patches off both runs coincide
    key, k_actor, k_critic = jax.random.split(jax.random.PRNGKey(config.seed), 3)
    actor = init_actor(k_actor, obs_dim, act_dim, config.hidden_sizes)
    critics = (init_critic(k_critic, obs_dim, act_dim, config.hidden_sizes),)
    if config.twin_critics:
        critics += (init_critic(jax.random.fold_in(k_critic, 1), obs_dim, act_dim, config.hidden_sizes),)
    state = State(
        actor, critics, actor, critics, actor_optim.init(actor), critic_optim.init(critics), key,
        jnp.zeros((), jnp.int32),
    )

    def mu(theta, obs):
        return policy(theta, obs, scale, bias)

    def critic_target(state: State, batch, key):
        """The TD target y for a minibatch (patches 1 and 2 live here)."""
        next_action = mu(state.actor_target, batch["next_obs"])
        if config.target_policy_smoothing:
            z = jax.random.normal(key, next_action.shape)
            next_action = smoothed_target_action(
                next_action, z, config.target_noise, config.target_noise_clip, scale, low, high
            )
        q_next = [q_value(phi, batch["next_obs"], next_action) for phi in state.critics_target]
        return td3_target(
            batch["reward"], config.gamma, batch["done"], q_next[0], q_next[-1], config.twin_critics
        )

    def update_one(state: State, batch):
        key = state.key
        if config.target_policy_smoothing:  # only then is there target noise to draw
            key, k_target = jax.random.split(key)
        else:
            k_target = None
        y = jax.lax.stop_gradient(critic_target(state, batch, k_target))

        def critic_loss(critics):
            qs = [q_value(phi, batch["obs"], batch["action"]) for phi in critics]
            return sum(jnp.mean((q - y) ** 2) for q in qs), qs[0]  # Σⱼ mean (Qφⱼ(s, a) − y)²

        (loss_q, q1), grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critics)
        updates, critic_opt = critic_optim.update(grads, state.critic_opt, state.critics)
        critics = optax.apply_updates(state.critics, updates)

        def actor_and_targets(_):
            ascent, q_pi = deterministic_policy_gradient(
                mu, lambda s, a: q_value(critics[0], s, a), state.actor, batch["obs"]
            )
            descent = jax.tree.map(jnp.negative, ascent)  # optax minimises −J
            updates, actor_opt = actor_optim.update(descent, state.actor_opt, state.actor)
            actor = optax.apply_updates(state.actor, updates)
            return (
                actor,
                actor_opt,
                polyak_update(state.actor_target, actor, config.tau),
                polyak_update(state.critics_target, critics, config.tau),
                q_pi,
            )

        def keep(_):
            q_pi = jnp.mean(q_value(critics[0], batch["obs"], mu(state.actor, batch["obs"])))
            return state.actor, state.actor_opt, state.actor_target, state.critics_target, q_pi

        if config.policy_delay == 1:
            actor, actor_opt, actor_target, critics_target, q_pi = actor_and_targets(None)
        else:
            actor, actor_opt, actor_target, critics_target, q_pi = jax.lax.cond(
                state.step % config.policy_delay == config.policy_delay - 1,
                actor_and_targets,
                keep,
                None,
            )
        state = State(
            actor, critics, actor_target, critics_target, actor_opt, critic_opt, key, state.step + 1
        )
        metrics = {"critic_loss": loss_q, "actor_objective": q_pi, "q_mean": jnp.mean(q1)}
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
        return q_value(state.critics[0], obs, mu(state.actor, obs))

    def export(state: State) -> dict[str, np.ndarray]:
        return flatten_params(jax.device_get({"actor": state.actor, "critics": list(state.critics)}))

    return OffPolicyAgent(state, explore, update, q_of_policy, export)


#: The trainer's space check: Box observations and a bounded Box action, else a one-line ValueError.
check_spaces = check_continuous_spaces


def train(config: Config, env_id: str) -> Iterator:
    """Train TD3 on ``env_id`` for ``config.total_steps`` env steps, yielding interface events."""
    env = make_continuous_env(env_id, "td3")
    yield from run_off_policy(env, make_agent(config, env), config)


def make_policy(params: dict[str, Any], env_id: str, config: Config):
    """Deterministic evaluation policy a = μθ(s): the same actor as DDPG's."""
    return actor_policy(params, env_id, "td3")
