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

The first half (acting, the buffer) is ``common.offpolicy``'s loop; this module is the second:
``update_one`` is one pass of the inner loop, and ``update`` fuses the
``update_every · updates_per_step`` of them into one compiled call with ``lax.scan``.
"""

from __future__ import annotations

from collections.abc import Iterator
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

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
from algorithms.config.ddpg import Config


class State(NamedTuple):
    actor: Any  # θ
    critic: Any  # φ
    actor_target: Any  # θ′
    critic_target: Any  # φ′
    actor_opt: Any
    critic_opt: Any


def init_actor(rng, obs_dim: int, act_dim: int, hidden) -> list:
    return init_mlp(rng, [obs_dim, *hidden, act_dim], final_scale=0.01)


def init_critic(rng, obs_dim: int, act_dim: int, hidden) -> list:
    return init_mlp(rng, [obs_dim + act_dim, *hidden, 1])


def policy(actor, obs, box: ActionBox):
    """μθ(s) = bias + scale · tanh(MLP(s)): always inside the action box."""
    return box.bias + box.scale * apply_mlp(actor, obs, jax.nn.relu, jnp.tanh)


def host_policy(actor, obs: np.ndarray, box: ActionBox) -> np.ndarray:
    """The same μθ(s), with numpy on a host copy of θ (acting, one state at a time)."""
    return box.bias + box.scale * apply_mlp(actor, obs, host_relu, np.tanh)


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


def init_state(config: Config, rng, obs_dim: int, box: ActionBox) -> State:
    actor = init_actor(rng, obs_dim, box.dim, config.hidden_sizes)
    critic = init_critic(rng, obs_dim, box.dim, config.hidden_sizes)
    return State(actor, critic, actor, critic,
                 init_optimizer(optax.adam(config.actor_lr), actor),
                 init_optimizer(optax.adam(config.critic_lr), critic))


def critic_target(state: State, batch, config: Config, box: ActionBox):
    """The TD target y for a minibatch, and Q′(s′, μ′(s′)) it was built from."""
    mu_next = policy(state.actor_target, batch["next_obs"], box)
    q_next = q_value(state.critic_target, batch["next_obs"], mu_next)
    return ddpg_target(batch["reward"], config.gamma, batch["done"], q_next), q_next


def update_one(state: State, batch, config: Config, box: ActionBox):
    """One critic step, one actor step and the target networks' Polyak step, on one minibatch."""
    obs, action = batch["obs"], batch["action"]
    mu = partial(policy, box=box)
    # critic: regress Qφ(s, a) onto y, with y held fixed
    y, _ = critic_target(state, batch, config, box)
    y = jax.lax.stop_gradient(y)

    def critic_loss(phi):
        q = q_value(phi, obs, action)
        return jnp.mean((q - y) ** 2), q  # L(φ) = mean (Qφ(s, a) − y)²

    critic_optim = optax.adam(config.critic_lr)
    (loss_q, q), grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critic)
    updates, critic_opt = critic_optim.update(grads, state.critic_opt, state.critic)
    critic = optax.apply_updates(state.critic, updates)

    # actor: ascend mean Qφ(s, μθ(s)) through the freshly updated critic
    actor_optim = optax.adam(config.actor_lr)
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
    )
    metrics = {"critic_loss": loss_q, "actor_objective": q_pi, "q_mean": jnp.mean(q)}
    return state, metrics


@partial(jax.jit, static_argnames=("config", "box"))
def update(state: State, batches, config: Config, box: ActionBox):
    """``update_one`` on each minibatch of ``batches`` in turn; the metrics are their means."""
    return fused_updates(update_one, state, batches, config, box)


#: The chapter table `tutor inspect` fills from ``probe``: chapter 6's TD target, sample by sample.
PROBE_TABLE = "td-target"


def action_gradient_probe(mu, q_fn, actor, obs, count: int = 8) -> dict:
    """∇aQ(s, a) at a = μθ(s) for the first ``count`` states: the slope the actor climbs."""
    action = mu(actor, obs[:count])
    return {"policy_action": action, "action_gradient": action_gradient(q_fn, obs[:count], action)}


@partial(jax.jit, static_argnames=("config", "box"))
def probe(before: State, after: State, batch, config: Config, box: ActionBox) -> dict:
    """The first minibatch of an update call as its first update saw it (from ``before``): per
    sample the target y and its parts, Q and the TD error; and ∇aQ at μ(s), the actor's slope."""
    n = config.probe_samples
    y, q_next = critic_target(before, batch, config, box)
    q = q_value(before.critic, batch["obs"], batch["action"])
    return {"reward": batch["reward"][:n], "done": batch["done"][:n], "q_next": q_next[:n],
            "target": y[:n], "q": q[:n], "td_error": (q - y)[:n],
            **action_gradient_probe(partial(policy, box=box),
                                    lambda s, a: q_value(before.critic, s, a), before.actor,
                                    batch["obs"])}


def act(actor, obs: np.ndarray, config: Config, box: ActionBox, rng=None) -> np.ndarray:
    """a = clip(μθ(s) + ε), ε ~ N(0, (σ · scale)²) with numpy; μθ(s) itself when ``rng`` is None."""
    action = host_policy(actor, obs, box)
    if rng is None:
        return action.astype(np.float32)
    noise = config.exploration_noise * box.scale * rng.standard_normal(action.shape)
    return np.clip(action + noise, box.low, box.high).astype(np.float32)


@partial(jax.jit, static_argnames=("config", "box"))
def q_of_policy(state: State, obs, config: Config, box: ActionBox):
    """Q(s, μ(s)) for a batch of states: the critic's estimate of what the policy will earn."""
    return q_value(state.critic, obs, policy(state.actor, obs, box))


def export(state: State) -> dict[str, np.ndarray]:
    return flatten_params(jax.device_get({"actor": state.actor, "critic": state.critic}))


def train(config: Config, env_id: str) -> Iterator:
    """Train DDPG on ``env_id`` for ``config.total_steps`` env steps, yielding interface events."""
    yield from run_off_policy(config, env_id, init_state=init_state, update=update, probe=probe,
                              act=act, q_value=q_of_policy, export=export)


def make_policy(params: dict[str, Any], env_id: str, config: Config):
    """Deterministic evaluation policy a = μθ(s) from a ``Finished.params`` dict."""
    return saved_actor_policy(params, env_id, config, act)
