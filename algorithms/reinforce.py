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
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import optax

from algorithms.common import policy as pi
from algorithms.common.critic import fit_value
from algorithms.common.gae import reward_to_go
from algorithms.common.loop import run_on_policy
from algorithms.common.rollout import spaces_for
from algorithms.interface import Event


@dataclass(frozen=True)
class Config:
    """REINFORCE's knobs; the defaults reach 400+ on the cart-pole within 300k steps (chapter 0)."""

    total_steps: int = 300_000  # env steps over all envs together
    seed: int = 0  # seeds the networks, the action sampling and the envs (env i gets seed + i)
    num_envs: int = 8  # N parallel envs
    num_steps: int = 250  # T steps per env per update; batch = N·T
    gamma: float = 0.99  # discount γ in the reward-to-go
    optimizer: str = "sgd"  # "sgd" (θ ← θ + αĝ, chapter 0's rule) or "adam"
    learning_rate: float = 0.3  # α, the hand-set step size; ×10 (3.0) reproduces the collapse
    normalize_advantages: bool = False  # Â ← (Â − mean) / std; off, so α acts on the raw ĝ
    value_learning_rate: float = 1e-3  # Adam step size for the baseline V_φ
    value_epochs: int = 5  # passes over the batch fitting V_φ
    value_minibatches: int = 8  # minibatches per value epoch
    normalize_obs: bool = False  # running mean/std normalisation of observations
    hidden: tuple[int, ...] = (64, 64)  # hidden layer widths of the policy and value MLPs
    init_log_std: float = 0.0  # initial log σ of a Gaussian policy (Box actions)
    eval_every: int = 0  # deterministic evaluation every this many env steps (0 = off)
    eval_episodes: int = 10  # episodes per evaluation

    def __post_init__(self) -> None:
        if self.optimizer not in ("sgd", "adam"):
            raise ValueError(f"optimizer must be 'sgd' or 'adam', not {self.optimizer!r}")


def make_policy_optimizer(config: Config) -> optax.GradientTransformation:
    if config.optimizer == "adam":
        return optax.adam(config.learning_rate)
    if config.optimizer == "sgd":
        return optax.sgd(config.learning_rate)
    raise ValueError(f"optimizer must be 'adam' or 'sgd', not {config.optimizer!r}")


def policy_gradient_loss(policy_params, batch: dict, spec: pi.ActionSpec) -> jax.Array:
    """−E[log π_θ(a|s) · Â]; its gradient is −ĝ."""
    dist = pi.distribution(policy_params, batch["obs"], spec)
    return -jnp.mean(pi.log_prob(dist, batch["actions"], spec) * batch["advantages"])


def make_update(config: Config, spec: pi.ActionSpec, policy_optimizer, value_optimizer):
    """The jitted ``update((params, policy_opt_state, value_opt_state), rollout, shuffles)``."""

    def update(state, rollout: dict, shuffles):
        params, policy_opt_state, value_opt_state = state
        values, last_values, _ = pi.rollout_statistics(params, rollout, spec)
        # Ĝ_t = r_t + γ Ĝ_{t+1} within each episode
        returns = reward_to_go(rollout["rewards"], rollout["dones"], last_values, config.gamma)
        # Â_t = Ĝ_t − V_φ(s_t)
        advantages = returns - values
        if config.normalize_advantages:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        flat = lambda x: x.reshape((-1, *x.shape[2:]))  # noqa: E731
        batch = {
            "obs": flat(rollout["obs"]),
            "actions": flat(rollout["actions"]),
            "advantages": flat(advantages),
            "returns": flat(returns),
        }
        loss, grads = jax.value_and_grad(policy_gradient_loss)(params["policy"], batch, spec)
        # θ ← θ + α ĝ (the optimizer minimises −ĝ's objective)
        updates, policy_opt_state = policy_optimizer.update(
            grads, policy_opt_state, params["policy"]
        )
        new_policy = optax.apply_updates(params["policy"], updates)
        value_params, value_opt_state, v_loss, _ = fit_value(
            params["value"], value_opt_state, value_optimizer, batch["obs"], batch["returns"],
            shuffles, config.value_minibatches,
        )
        old_dist = pi.distribution(params["policy"], batch["obs"], spec)
        new_dist = pi.distribution(new_policy, batch["obs"], spec)
        metrics = {
            "policy_loss": loss,
            "value_loss": v_loss,
            "kl": pi.kl(old_dist, new_dist, spec).mean(),  # how far this one step moved π
            "entropy": pi.entropy(new_dist, spec).mean(),
            "grad_norm": optax.tree.norm(grads),
        }
        new_params = {"policy": new_policy, "value": value_params}
        return (new_params, policy_opt_state, value_opt_state), metrics

    return jax.jit(update)


def train(config: Config, env_id: str) -> Iterator[Event]:
    """Run REINFORCE on ``env_id`` for ``config.total_steps`` env steps (see interface)."""
    policy_optimizer = make_policy_optimizer(config)
    value_optimizer = optax.adam(config.value_learning_rate)

    def init_state(rng, obs_dim, spec, num_updates):
        params = {
            "policy": pi.init_policy(rng, obs_dim, spec, config.hidden, config.init_log_std),
            "value": pi.init_value(rng, obs_dim, config.hidden),
        }
        return params, policy_optimizer.init(params["policy"]), value_optimizer.init(params["value"])

    def build_update(spec, num_updates):
        return make_update(config, spec, policy_optimizer, value_optimizer)

    yield from run_on_policy(config, env_id, init_state, build_update, config.value_epochs)


def check_spaces(observation_space, action_space) -> None:
    """Raise ValueError unless the spaces are a Box observation and a Discrete or 1-D Box action."""
    pi.spaces_of(observation_space, action_space)


def make_policy(params: dict[str, np.ndarray], env_id: str, config: Config) -> Callable:
    """The deterministic (argmax / mean) policy of saved flat ``params``: obs -> env action."""
    return pi.policy_from_flat(params, *spaces_for(env_id))
