"""REINFORCE: the vanilla policy gradient with reward-to-go and a learned value baseline.

The chapter's estimator, over a batch of trajectories,

    ĝ = E_t[ ∇_θ log π_θ(a_t|s_t) · (Ĝ_t − V_φ(s_t)) ],     Ĝ_t = Σ_{k≥t} γ^{k−t} r_k,

followed by one plain gradient step θ ← θ + α ĝ (SGD, or Adam) with a hand-set step size α.
Nothing limits how far one step moves the policy: multiply α by ten and the return rises, then
the policy collapses and stays down (chapter 0's failure, the reason for NPG, TRPO and PPO).
An episode cut off by the rollout's end is bootstrapped with V_φ of its last state.

Pseudo-code:
    for k = 1, 2, ...:
        collect a rollout with π_θk; Ĝ_t by reward-to-go; Â_t = Ĝ_t − V_φ(s_t)
        θk+1 = θk + α ĝ                   (one step)
        fit V_φ to Ĝ with a few epochs of Adam
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import optax

from algorithms.common import policy as pi
from algorithms.common.critic import fit_value
from algorithms.common.gae import reward_to_go
from algorithms.common.onpolicy import run_on_policy
from algorithms.common.optim import init_optimizer
from algorithms.config.reinforce import Config
from algorithms.interface import Event


def policy_optimizer(config: Config) -> optax.GradientTransformation:
    """SGD (θ ← θ + αĝ, chapter 0's rule) or Adam, at the hand-set step size α."""
    if config.optimizer == "adam":
        return optax.adam(config.learning_rate)
    return optax.sgd(config.learning_rate)


def value_optimizer(config: Config) -> optax.GradientTransformation:
    return optax.adam(config.value_learning_rate)


def policy_gradient_loss(policy_params, batch: dict, spec: pi.ActionSpec) -> jax.Array:
    """−E[log π_θ(a|s) · Â]; its gradient is −ĝ."""
    dist = pi.distribution(policy_params, batch["obs"], spec)
    return -jnp.mean(pi.log_prob(dist, batch["actions"], spec) * batch["advantages"])


def init_state(config: Config, rng, obs_dim: int, spec: pi.ActionSpec):
    params = {
        "policy": pi.init_policy(rng, obs_dim, spec, config.hidden_sizes, config.init_log_std),
        "value": pi.init_value(rng, obs_dim, config.hidden_sizes),
    }
    return (params, init_optimizer(policy_optimizer(config), params["policy"]),
            init_optimizer(value_optimizer(config), params["value"]))


def rollout_samples(params, batch: dict, config: Config, spec: pi.ActionSpec) -> dict:
    """The rollout ``[T, N, ...]`` as ``[T·N, ...]`` samples: obs, actions, the reward-to-go Ĝ
    and the advantage Â = Ĝ − V_φ(s) (normalised if ``normalize_advantages``)."""
    values, last_values, _ = pi.rollout_statistics(params, batch, spec)
    # Ĝ_t = r_t + γ Ĝ_{t+1} within each episode
    returns = reward_to_go(batch["rewards"], batch["dones"], last_values, config.gamma)
    # Â_t = Ĝ_t − V_φ(s_t)
    advantages = returns - values
    if config.normalize_advantages:
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    flat = lambda x: x.reshape((-1, *x.shape[2:]))  # noqa: E731  [T, N, ...] -> [T·N, ...]
    return {
        "obs": flat(batch["obs"]),
        "actions": flat(batch["actions"]),
        "advantages": flat(advantages),
        "returns": flat(returns),
    }


@partial(jax.jit, static_argnames=("config", "spec"))
def update(state, batch: dict, config: Config, spec: pi.ActionSpec):
    """One policy-gradient step and a few epochs fitting V_φ: ``(params, opt states), metrics``."""
    params, policy_opt_state, value_opt_state = state
    samples = rollout_samples(params, batch, config, spec)
    loss, grads = jax.value_and_grad(policy_gradient_loss)(params["policy"], samples, spec)
    # θ ← θ + α ĝ (the optimizer minimises −ĝ's objective)
    updates, policy_opt_state = policy_optimizer(config).update(
        grads, policy_opt_state, params["policy"])
    new_policy = optax.apply_updates(params["policy"], updates)
    value_params, value_opt_state, v_loss, _ = fit_value(
        params["value"], value_opt_state, value_optimizer(config), samples["obs"],
        samples["returns"], batch["shuffles"], config.value_minibatches,
    )
    old_dist = pi.distribution(params["policy"], samples["obs"], spec)
    new_dist = pi.distribution(new_policy, samples["obs"], spec)
    metrics = {
        "policy_loss": loss,
        "value_loss": v_loss,
        "kl": pi.kl(old_dist, new_dist, spec).mean(),  # how far this one step moved π
        "entropy": pi.entropy(new_dist, spec).mean(),
        "grad_norm": optax.tree.norm(grads),
    }
    new_params = {"policy": new_policy, "value": value_params}
    return (new_params, policy_opt_state, value_opt_state), metrics


#: The chapter table `tutor inspect` fills from ``probe``: chapter 0's estimator, sample by sample.
PROBE_TABLE = "policy-gradient"


@partial(jax.jit, static_argnames=("config", "spec"))
def probe(before, after, batch: dict, config: Config, spec: pi.ActionSpec) -> dict:
    """Chapter 0's estimator on this update's batch: for the first ``probe_samples`` samples
    log π_θ(a|s), Â and the term log π · Â whose mean's gradient is ĝ; for the step, ‖ĝ‖, the
    step size α and how far θ moved, ‖Δθ‖ (α‖ĝ‖ for SGD)."""
    n = config.probe_samples
    policy_params, new_policy = before[0]["policy"], after[0]["policy"]
    samples = rollout_samples(before[0], batch, config, spec)
    grads = jax.grad(policy_gradient_loss)(policy_params, samples, spec)
    dist = pi.distribution(policy_params, samples["obs"][:n], spec)
    log_prob = pi.log_prob(dist, samples["actions"][:n], spec)
    moved = jax.tree.map(lambda new, old: new - old, new_policy, policy_params)
    return {
        "log_prob": log_prob,
        "advantage": samples["advantages"][:n],
        "weighted": log_prob * samples["advantages"][:n],
        "grad_norm": optax.tree.norm(grads),
        "step_size": jnp.float32(config.learning_rate),
        "step_norm": optax.tree.norm(moved),
    }


def train(config: Config, env_id: str) -> Iterator[Event]:
    """Run REINFORCE on ``env_id`` for ``config.total_steps`` env steps (see interface)."""
    yield from run_on_policy(config, env_id, init_state, update, config.value_epochs, probe)


def make_policy(params: dict[str, np.ndarray], env_id: str, config: Config) -> Callable:
    """The deterministic (argmax / mean) policy of saved flat ``params``: obs -> env action."""
    return pi.policy_from_flat(params, *pi.spaces_of_env(env_id))
