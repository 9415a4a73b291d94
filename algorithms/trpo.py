"""TRPO: NPG's step, then a backtracking line search that enforces the trust region for real.

The chapter's problem is

    maximise_θ L(θ) = E_t[π_θ(a_t|s_t) / π_θold(a_t|s_t) · Â_t]   subject to  KL̄(θold, θ) ≤ δ.

NPG's Δ = √(2δ / xᵀFx) x (x ≈ F⁻¹g) satisfies the constraint only to second order, so TRPO tries
θold + βʲΔ for j = 0, 1, ... and accepts the first candidate whose *measured* mean KL is ≤ δ and
whose surrogate improves on L(θold); if none does, the policy stays put. ``backtracks`` = j.

Pseudo-code:
    for k = 1, 2, ...:
        collect a rollout with π_θk; Â, R̂ by GAE with V_φk
        Δ = natural step (as NPG)
        for j = 0 .. max_backtracks−1:
            θ' = θk + βʲΔ;  if KL̄(θk, θ') ≤ δ and L(θ') > L(θk): θk+1 = θ'; stop
        fit V_φ to R̂
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.common import policy as pi
from algorithms.common.critic import fit_value
from algorithms.common.linesearch import backtracking_line_search
from algorithms.common.loop import run_on_policy
from algorithms.common.rollout import spaces_for
from algorithms.interface import Event
from algorithms.npg import (
    flat_batch,
    init_agent,
    make_value_optimizer,
    natural_step,
    surrogate_and_kl,
)


@dataclass(frozen=True)
class Config:
    """TRPO's knobs; the defaults reach 475+ on the cart-pole within 150k steps (chapter 3)."""

    total_steps: int = 150_000  # env steps over all envs together
    seed: int = 0  # seeds the networks, the action sampling and the envs (env i gets seed + i)
    num_envs: int = 8  # N parallel envs
    num_steps: int = 128  # T steps per env per update; batch = N·T
    gamma: float = 0.99  # discount γ
    gae_lambda: float = 0.97  # GAE's λ
    delta: float = 0.02  # trust region: accepted steps have measured KL̄ ≤ δ (chapter 3)
    cg_iters: int = 10  # conjugate-gradient iterations for x ≈ F⁻¹g
    cg_damping: float = 0.1  # F + damping·I in the Fisher-vector products
    max_backtracks: int = 10  # candidates θ + βʲΔ tried, j = 0 .. max_backtracks−1
    backtrack_coef: float = 0.5  # β, the shrink factor of the line search
    normalize_advantages: bool = True  # Â ← (Â − mean) / std over the batch
    value_learning_rate: float = 1e-3  # Adam step size for V_φ
    value_epochs: int = 5  # passes over the batch fitting V_φ
    value_minibatches: int = 8  # minibatches per value epoch
    normalize_obs: bool = False  # running mean/std normalisation of observations
    hidden: tuple[int, ...] = (64, 64)  # hidden layer widths of the policy and value MLPs
    init_log_std: float = 0.0  # initial log σ of a Gaussian policy (Box actions)
    eval_every: int = 0  # deterministic evaluation every this many env steps (0 = off)
    eval_episodes: int = 10  # episodes per evaluation


def make_update(config: Config, spec: pi.ActionSpec, value_optimizer):
    """The jitted ``update((params, value_opt_state), rollout, shuffles)``."""

    def update(state, rollout: dict, shuffles):
        params, value_opt_state = state
        batch = flat_batch(
            params, rollout, spec, config.gamma, config.gae_lambda, config.normalize_advantages
        )
        theta_old, unravel, surrogate, mean_kl = surrogate_and_kl(params["policy"], batch, spec)
        step, g, fvp = natural_step(
            surrogate, mean_kl, theta_old, config.delta, config.cg_iters, config.cg_damping
        )
        surrogate_old = surrogate(theta_old)

        def acceptable(theta):
            # accept iff KL̄(θold, θ) ≤ δ and L(θ) > L(θold)
            return (mean_kl(theta) <= config.delta) & (surrogate(theta) > surrogate_old)

        theta_new, backtracks, accepted = backtracking_line_search(
            acceptable, theta_old, step, config.max_backtracks, config.backtrack_coef
        )
        value_params, value_opt_state, v_loss, _ = fit_value(
            params["value"], value_opt_state, value_optimizer, batch["obs"], batch["returns"],
            shuffles, config.value_minibatches,
        )
        new_policy = unravel(theta_new)
        dist = pi.distribution(new_policy, batch["obs"], spec)
        metrics = {
            "policy_loss": -surrogate_old,
            "surrogate_improvement": surrogate(theta_new) - surrogate_old,
            # first-order prediction of the improvement for the accepted step: gᵀ(θ' − θ)
            "expected_improvement": jnp.dot(g, theta_new - theta_old),
            "kl": mean_kl(theta_new),  # measured KL̄ of the step taken (0 if rejected)
            "quadratic_kl": 0.5 * jnp.dot(step, fvp(step)),  # ½ΔᵀFΔ of the full step, = δ
            "backtracks": backtracks.astype(jnp.float32),
            "accepted": accepted.astype(jnp.float32),
            "grad_norm": jnp.linalg.norm(g),
            "value_loss": v_loss,
            "entropy": pi.entropy(dist, spec).mean(),
        }
        return ({"policy": new_policy, "value": value_params}, value_opt_state), metrics

    return jax.jit(update)


def train(config: Config, env_id: str) -> Iterator[Event]:
    """Run TRPO on ``env_id`` for ``config.total_steps`` env steps, yielding events (see interface)."""
    value_optimizer = make_value_optimizer(config)

    def init_state(rng, obs_dim, spec, num_updates):
        params = init_agent(rng, obs_dim, spec, config)
        return params, value_optimizer.init(params["value"])

    def build_update(spec, num_updates):
        return make_update(config, spec, value_optimizer)

    yield from run_on_policy(config, env_id, init_state, build_update, config.value_epochs)


def check_spaces(observation_space, action_space) -> None:
    """Raise ValueError unless the spaces are a Box observation and a Discrete or 1-D Box action."""
    pi.spaces_of(observation_space, action_space)


def make_policy(params: dict[str, np.ndarray], env_id: str, config: Config) -> Callable:
    """The deterministic (argmax / mean) policy of saved flat ``params``: obs -> env action."""
    return pi.policy_from_flat(params, *spaces_for(env_id))
