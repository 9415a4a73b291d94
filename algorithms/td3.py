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
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from algorithms.common.offpolicy import (
    ActionBox,
    fused_updates,
    run_off_policy,
    saved_actor_policy,
)
from algorithms.common.optim import init_optimizer
from algorithms.common.params_io import flatten_params
from algorithms.common.polyak import polyak_update
from algorithms.config.td3 import Config
from algorithms.ddpg import (
    act,
    action_gradient_probe,
    deterministic_policy_gradient,
    init_actor,
    init_critic,
    policy,
    q_value,
)


class State(NamedTuple):
    actor: Any  # θ
    critics: tuple  # (φ₁,) or (φ₁, φ₂)
    actor_target: Any  # θ′
    critics_target: tuple  # φ′
    actor_opt: Any
    critic_opt: Any
    key: jax.Array  # draws the target-policy noise
    step: jax.Array  # critic updates done so far (drives the policy delay)


def td3_target(reward, discount, done, q1_next, q2_next=None, twin_critics: bool = True):
    """y = r + γ (1 − done) min(Q′₁(s′, a′), Q′₂(s′, a′)); with ``twin_critics=False``, Q′₁ alone."""
    q_next = jnp.minimum(q1_next, q2_next) if twin_critics else q1_next
    return reward + discount * (1.0 - done) * q_next


def smoothed_target_action(target_action, z, noise, noise_clip, scale, low, high):
    """a′ = clip(μθ′(s′) + clip(ε, −c, c), low, high), ε = σ z, z ~ N(0, 1); σ, c scale with the Box."""
    eps = jnp.clip(noise * z, -noise_clip, noise_clip) * scale
    return jnp.clip(target_action + eps, low, high)


def init_state(config: Config, rng, obs_dim: int, box: ActionBox) -> State:
    # the same draws as ddpg.init_state first, so that with the patches off both runs coincide
    actor = init_actor(rng, obs_dim, box.dim, config.hidden_sizes)
    critics = (init_critic(rng, obs_dim, box.dim, config.hidden_sizes),)
    if config.twin_critics:
        critics += (init_critic(rng, obs_dim, box.dim, config.hidden_sizes),)
    return State(actor, critics, actor, critics,
                 init_optimizer(optax.adam(config.actor_lr), actor),
                 init_optimizer(optax.adam(config.critic_lr), critics),
                 jax.random.PRNGKey(config.seed), jnp.zeros((), jnp.int32))


def critic_target(state: State, batch, key, config: Config, box: ActionBox):
    """The TD target y for a minibatch (patches 1 and 2 live here), and its parts for the probe."""
    mu_next = policy(state.actor_target, batch["next_obs"], box)
    next_action, z = mu_next, jnp.zeros_like(mu_next)
    if config.target_policy_smoothing:
        z = jax.random.normal(key, mu_next.shape)
        next_action = smoothed_target_action(
            mu_next, z, config.target_noise, config.target_noise_clip, box.scale,
            np.asarray(box.low), np.asarray(box.high))
    q_next = [q_value(phi, batch["next_obs"], next_action) for phi in state.critics_target]
    y = td3_target(batch["reward"], config.gamma, batch["done"], q_next[0], q_next[-1],
                   config.twin_critics)
    return y, {"mu_next": mu_next, "z": z, "next_action": next_action, "q1_next": q_next[0],
               "q2_next": q_next[-1]}


def update_one(state: State, batch, config: Config, box: ActionBox):
    """One critic step and, every ``policy_delay``-th time, one actor step and the Polyak steps."""
    key, k_target = jax.random.split(state.key)
    y, parts = critic_target(state, batch, k_target, config, box)
    y = jax.lax.stop_gradient(y)

    def critic_loss(critics):
        qs = [q_value(phi, batch["obs"], batch["action"]) for phi in critics]
        return sum(jnp.mean((q - y) ** 2) for q in qs), qs[0]  # Σⱼ mean (Qφⱼ(s, a) − y)²

    critic_optim, actor_optim = optax.adam(config.critic_lr), optax.adam(config.actor_lr)
    (loss_q, q1), grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critics)
    updates, critic_opt = critic_optim.update(grads, state.critic_opt, state.critics)
    critics = optax.apply_updates(state.critics, updates)
    mu = partial(policy, box=box)

    def actor_and_targets(_):
        ascent, q_pi = deterministic_policy_gradient(
            mu, lambda s, a: q_value(critics[0], s, a), state.actor, batch["obs"])
        descent = jax.tree.map(jnp.negative, ascent)  # optax minimises −J
        updates, actor_opt = actor_optim.update(descent, state.actor_opt, state.actor)
        actor = optax.apply_updates(state.actor, updates)
        return (actor, actor_opt, polyak_update(state.actor_target, actor, config.tau),
                polyak_update(state.critics_target, critics, config.tau), q_pi)

    def keep(_):
        q_pi = jnp.mean(q_value(critics[0], batch["obs"], mu(state.actor, batch["obs"])))
        return state.actor, state.actor_opt, state.actor_target, state.critics_target, q_pi

    if config.policy_delay == 1:
        actor, actor_opt, actor_target, critics_target, q_pi = actor_and_targets(None)
    else:
        actor, actor_opt, actor_target, critics_target, q_pi = jax.lax.cond(
            state.step % config.policy_delay == config.policy_delay - 1,
            actor_and_targets, keep, None)
    state = State(actor, critics, actor_target, critics_target, actor_opt, critic_opt, key,
                  state.step + 1)
    metrics = {"critic_loss": loss_q, "actor_objective": q_pi, "q_mean": jnp.mean(q1)}
    return state, metrics


@partial(jax.jit, static_argnames=("config", "box"))
def update(state: State, batches, config: Config, box: ActionBox):
    """``update_one`` on each minibatch of ``batches`` in turn; the metrics are their means."""
    return fused_updates(update_one, state, batches, config, box)


#: The chapter table `tutor inspect` fills from ``probe``: chapter 6's TD target with TD3's patches.
PROBE_TABLE = "td-target"


@partial(jax.jit, static_argnames=("config", "box"))
def probe(before: State, after: State, batch, config: Config, box: ActionBox) -> dict:
    """The first minibatch of an update call as its first update saw it (from ``before``, with
    the same noise draw): per sample the smoothed target action, both target critics, y, Q₁, Q₂
    and the TD error; and ∇aQ₁ at μ(s), the actor's slope."""
    n = config.probe_samples
    _, k_target = jax.random.split(before.key)
    y, parts = critic_target(before, batch, k_target, config, box)
    q1 = q_value(before.critics[0], batch["obs"], batch["action"])
    q2 = q_value(before.critics[-1], batch["obs"], batch["action"])
    return {"reward": batch["reward"][:n], "done": batch["done"][:n],
            **{k: v[:n] for k, v in parts.items()}, "target": y[:n], "q1": q1[:n],
            "q2": q2[:n], "td_error": (q1 - y)[:n],
            **action_gradient_probe(partial(policy, box=box),
                                    lambda s, a: q_value(before.critics[0], s, a), before.actor,
                                    batch["obs"])}


@partial(jax.jit, static_argnames=("config", "box"))
def q_of_policy(state: State, obs, config: Config, box: ActionBox):
    """Q₁(s, μ(s)) for a batch of states."""
    return q_value(state.critics[0], obs, policy(state.actor, obs, box))


def export(state: State) -> dict[str, np.ndarray]:
    return flatten_params(jax.device_get({"actor": state.actor, "critics": list(state.critics)}))


def train(config: Config, env_id: str) -> Iterator:
    """Train TD3 on ``env_id`` for ``config.total_steps`` env steps, yielding interface events.
    It acts as DDPG does (``ddpg.act``): μθ(s) plus Gaussian noise."""
    yield from run_off_policy(config, env_id, init_state=init_state, update=update, probe=probe,
                              act=act, q_value=q_of_policy, export=export)


def make_policy(params: dict[str, Any], env_id: str, config: Config):
    """Deterministic evaluation policy a = μθ(s): the same actor as DDPG's."""
    return saved_actor_policy(params, env_id, config, act)
