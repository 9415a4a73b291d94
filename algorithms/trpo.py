"""TRPO: NPG's step, then a backtracking line search that enforces the trust region for real.

The chapter's problem, θ being the policy that collected the rollout (``theta_old`` below):

    maximise_θ′ L(θ′) = E_t[π_θ′(a_t|s_t) / π_θ(a_t|s_t) · Â_t]   subject to  KL̄(θ, θ′) ≤ δ.

NPG's Δ = √(2δ / xᵀFx) x (x ≈ F⁻¹g) satisfies the constraint only to second order, so TRPO tries
θ′ = θ + cʲΔ for j = 0, 1, ... and accepts the first candidate whose *measured* mean KL is ≤ δ
and whose surrogate improves on L(θ); if none does, the policy stays put. ``backtracks`` = j.

Pseudo-code:
    for k = 1, 2, ...:
        collect a rollout with π_θk; Â, R̂ by GAE with V_φk
        Δ = natural step (as NPG)
        for j = 0 .. max_backtracks−1:
            θ' = θk + cʲΔ;  if KL̄(θk, θ') ≤ δ and L(θ') > L(θk): θk+1 = θ'; stop
        fit V_φ to R̂
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.common import policy as pi
from algorithms.common.critic import fit_value
from algorithms.common.linesearch import backtracking_line_search
from algorithms.common.onpolicy import run_on_policy
from algorithms.config.trpo import Config
from algorithms.interface import Event
from algorithms.npg import (
    flat_batch,
    init_state,
    natural_step,
    step_of,
    step_probe,
    surrogate_and_kl,
    value_optimizer,
)


def line_search_record(acceptable, surrogate, mean_kl, theta_old, step, config: Config) -> dict:
    """Every candidate θ + cʲΔ the line search may try, j = 0 .. max_backtracks − 1: its measured
    mean KL, its surrogate improvement and whether it is acceptable (the search takes the first
    acceptable one, so this record and the search agree by construction)."""
    fractions = config.backtrack_coef ** jnp.arange(config.max_backtracks)
    candidates = theta_old + fractions[:, None] * step
    surrogate_old = surrogate(theta_old)
    return {
        "fraction": fractions,
        "kl": jax.vmap(mean_kl)(candidates),
        "improvement": jax.vmap(surrogate)(candidates) - surrogate_old,
        "acceptable": jax.vmap(acceptable)(candidates).astype(jnp.float32),
        "delta": jnp.float32(config.delta),
    }


def acceptance(surrogate, mean_kl, theta_old, delta: float):
    """The line search's test of a candidate θ′: KL̄(θ, θ′) ≤ δ and L(θ′) > L(θ)."""
    surrogate_old = surrogate(theta_old)

    def acceptable(theta):
        return (mean_kl(theta) <= delta) & (surrogate(theta) > surrogate_old)

    return acceptable


@partial(jax.jit, static_argnames=("config", "spec"))
def update(state, batch: dict, config: Config, spec: pi.ActionSpec):
    """NPG's step, the line search, and a few epochs fitting V_φ: ``(params, opt state), metrics``."""
    params, value_opt_state = state
    samples = flat_batch(params, batch, spec, config.gamma, config.gae_lambda,
                         config.normalize_advantages)
    theta_old, unravel, surrogate, mean_kl = surrogate_and_kl(params["policy"], samples, spec)
    step, g, fvp = natural_step(surrogate, mean_kl, theta_old, config.delta, config.cg_iters,
                                config.cg_damping)
    surrogate_old = surrogate(theta_old)
    acceptable = acceptance(surrogate, mean_kl, theta_old, config.delta)
    theta_new, backtracks, accepted = backtracking_line_search(
        acceptable, theta_old, step, config.max_backtracks, config.backtrack_coef
    )
    value_params, value_opt_state, v_loss, _ = fit_value(
        params["value"], value_opt_state, value_optimizer(config), samples["obs"],
        samples["returns"], batch["shuffles"], config.value_minibatches,
    )
    new_policy = unravel(theta_new)
    dist = pi.distribution(new_policy, samples["obs"], spec)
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


#: The chapter table `tutor inspect` fills from ``probe``: NPG's, with the line search below it.
PROBE_TABLE = "natural-step"


@partial(jax.jit, static_argnames=("config", "spec"))
def probe(before, after, batch: dict, config: Config, spec: pi.ActionSpec) -> dict:
    """NPG's probe of the full step, and every candidate of the line search with its KL, its
    gain and whether it passed; ``backtracks`` is the first that passed (the one taken), or
    ``max_backtracks`` and ``accepted`` 0 when none did and θ stayed."""
    surrogate, mean_kl, theta_old, theta_new, step, g, fvp = step_of(before, after, batch,
                                                                      config, spec)
    out = step_probe(step, g, fvp, surrogate, mean_kl, theta_old, theta_new)
    record = line_search_record(acceptance(surrogate, mean_kl, theta_old, config.delta),
                                surrogate, mean_kl, theta_old, step, config)
    out.update({f"search_{k}": v for k, v in record.items()})
    passed = record["acceptable"] > 0
    out["accepted"] = passed.any().astype(jnp.float32)
    out["backtracks"] = jnp.where(passed.any(), jnp.argmax(passed),
                                  config.max_backtracks).astype(jnp.float32)
    return out


def train(config: Config, env_id: str) -> Iterator[Event]:
    """Run TRPO on ``env_id`` for ``config.total_steps`` env steps, yielding events (see interface)."""
    yield from run_on_policy(config, env_id, init_state, update, config.value_epochs, probe)


def make_policy(params: dict[str, np.ndarray], env_id: str, config: Config) -> Callable:
    """The deterministic (argmax / mean) policy of saved flat ``params``: obs -> env action."""
    return pi.policy_from_flat(params, *pi.spaces_of_env(env_id))
