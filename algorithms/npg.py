"""Natural policy gradient: step along F⁻¹g, scaled so the quadratic KL estimate equals δ.

In the chapters' notation, θ is the policy that collected the rollout and θ′ a candidate. For the
surrogate L(θ′) = E_t[π_θ′(a_t|s_t) / π_θ(a_t|s_t) · Â_t], with g = ∇L at θ′ = θ and F the Fisher
matrix (the Hessian of the mean KL(π_θ ‖ π_θ′) at θ′ = θ), the chapter's update is

    θ′ = θ + √(2δ / (xᵀF x)) · x,     x = F⁻¹g,

so that ½ΔᵀFΔ = δ. x comes from conjugate gradient with Fisher-vector products (F is never
formed); V_φ is fitted by regression on the GAE returns.

Pseudo-code:
    for k = 1, 2, ...:
        collect a rollout with π_θk; Â, R̂ by GAE with V_φk
        g = ∇_θ L(θk);  x ≈ F⁻¹g by CG;  θk+1 = θk + √(2δ / xᵀFx) x
        fit V_φ to R̂ with a few epochs of Adam
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import optax
from jax.flatten_util import ravel_pytree

from algorithms.common import policy as pi
from algorithms.common.cg import conjugate_gradient
from algorithms.common.critic import fit_value
from algorithms.common.fisher import fisher_vector_product
from algorithms.common.gae import gae
from algorithms.common.onpolicy import run_on_policy
from algorithms.common.optim import init_optimizer
from algorithms.config.npg import Config
from algorithms.interface import Event


def flat_batch(params, rollout: dict, spec, gamma: float, lam: float, normalize: bool) -> dict:
    """GAE on the [T, N] rollout under the params that collected it, flattened to [T·N, ...]."""
    values, last_values, log_probs = pi.rollout_statistics(params, rollout, spec)
    advantages, returns = gae(rollout["rewards"], values, rollout["dones"], last_values, gamma, lam)
    if normalize:
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    flat = lambda x: x.reshape((-1, *x.shape[2:]))  # noqa: E731
    return {
        "obs": flat(rollout["obs"]),
        "actions": flat(rollout["actions"]),
        "log_probs": flat(log_probs),
        "advantages": flat(advantages),
        "returns": flat(returns),
    }


def surrogate_and_kl(policy_params, batch: dict, spec: pi.ActionSpec):
    """Functions of a flat candidate θ′: the surrogate L(θ′) and the mean KL̄(θ′) from the
    rollout's policy π_θ (``theta_old``, the vector of ``policy_params``).

    Returns ``(theta_old, unravel, surrogate, mean_kl)``.
    """
    theta_old, unravel = ravel_pytree(policy_params)
    old_dist = jax.lax.stop_gradient(pi.distribution(policy_params, batch["obs"], spec))

    def surrogate(theta):
        dist = pi.distribution(unravel(theta), batch["obs"], spec)
        # L(θ′) = E[π_θ′(a|s) / π_θ(a|s) · Â]
        ratio = jnp.exp(pi.log_prob(dist, batch["actions"], spec) - batch["log_probs"])
        return jnp.mean(ratio * batch["advantages"])

    def mean_kl(theta):
        # KL̄(θ′) = E_s[KL(π_θ(·|s) ‖ π_θ′(·|s))]
        return jnp.mean(pi.kl(old_dist, pi.distribution(unravel(theta), batch["obs"], spec), spec))

    return theta_old, unravel, surrogate, mean_kl


def natural_step(surrogate, mean_kl, theta_old, delta: float, cg_iters: int, damping: float):
    """Δ = √(2δ / xᵀFx) · x with x ≈ F⁻¹g; returns ``(Δ, g, fvp)`` (fvp: v ↦ (F + damping·I)v)."""
    g = jax.grad(surrogate)(theta_old)
    fvp = fisher_vector_product(mean_kl, theta_old, damping)
    x = conjugate_gradient(fvp, g, cg_iters)
    xfx = jnp.dot(x, fvp(x))
    # Δ = √(2δ / xᵀFx) x, so ½ΔᵀFΔ = δ
    step = jnp.sqrt(2.0 * delta / (xfx + 1e-12)) * x
    return step, g, fvp


def step_probe(step, g, fvp, surrogate, mean_kl, theta_old, theta_new) -> dict:
    """What the quadratic model predicted for the step and what it measured: ½ΔᵀFΔ against the
    measured mean KL, gᵀΔ against the surrogate's actual improvement."""
    return {
        "predicted_kl": 0.5 * jnp.dot(step, fvp(step)),
        "predicted_improvement": jnp.dot(g, step),
        "measured_kl": mean_kl(theta_new),
        "measured_improvement": surrogate(theta_new) - surrogate(theta_old),
        "step_norm": jnp.linalg.norm(theta_new - theta_old),
        "grad_norm": jnp.linalg.norm(g),
    }


def value_optimizer(config) -> optax.GradientTransformation:
    return optax.adam(config.value_learning_rate)


def init_state(config, rng, obs_dim: int, spec: pi.ActionSpec):
    params = {
        "policy": pi.init_policy(rng, obs_dim, spec, config.hidden_sizes, config.init_log_std),
        "value": pi.init_value(rng, obs_dim, config.hidden_sizes),
    }
    return params, init_optimizer(value_optimizer(config), params["value"])


@partial(jax.jit, static_argnames=("config", "spec"))
def update(state, batch: dict, config: Config, spec: pi.ActionSpec):
    """One natural-gradient step and a few epochs fitting V_φ: ``(params, opt state), metrics``."""
    params, value_opt_state = state
    samples = flat_batch(params, batch, spec, config.gamma, config.gae_lambda,
                         config.normalize_advantages)
    theta_old, unravel, surrogate, mean_kl = surrogate_and_kl(params["policy"], samples, spec)
    step, g, fvp = natural_step(surrogate, mean_kl, theta_old, config.delta, config.cg_iters,
                                config.cg_damping)
    theta_new = theta_old + step
    value_params, value_opt_state, v_loss, _ = fit_value(
        params["value"], value_opt_state, value_optimizer(config), samples["obs"],
        samples["returns"], batch["shuffles"], config.value_minibatches,
    )
    new_policy = unravel(theta_new)
    dist = pi.distribution(new_policy, samples["obs"], spec)
    metrics = {
        "policy_loss": -surrogate(theta_old),
        "surrogate_improvement": surrogate(theta_new) - surrogate(theta_old),
        "kl": mean_kl(theta_new),  # measured KL̄ of the step taken
        "quadratic_kl": 0.5 * jnp.dot(step, fvp(step)),  # ½ΔᵀFΔ, = δ by construction
        "grad_norm": jnp.linalg.norm(g),
        "step_norm": jnp.linalg.norm(step),
        "value_loss": v_loss,
        "entropy": pi.entropy(dist, spec).mean(),
    }
    return ({"policy": new_policy, "value": value_params}, value_opt_state), metrics


#: The chapter table `tutor inspect` fills from ``probe``: the quadratic model against the step.
PROBE_TABLE = "natural-step"


def step_of(before, after, batch: dict, config, spec: pi.ActionSpec):
    """The natural step an update took, worked again from the state before it: the surrogate,
    the mean KL, θ, θ′ (after the update), Δ, g and the Fisher-vector product."""
    samples = flat_batch(before[0], batch, spec, config.gamma, config.gae_lambda,
                         config.normalize_advantages)
    theta_old, _, surrogate, mean_kl = surrogate_and_kl(before[0]["policy"], samples, spec)
    step, g, fvp = natural_step(surrogate, mean_kl, theta_old, config.delta, config.cg_iters,
                                config.cg_damping)
    theta_new, _ = ravel_pytree(after[0]["policy"])
    return surrogate, mean_kl, theta_old, theta_new, step, g, fvp


@partial(jax.jit, static_argnames=("config", "spec"))
def probe(before, after, batch: dict, config: Config, spec: pi.ActionSpec) -> dict:
    """What the quadratic model predicted for this update's step and what it measured."""
    surrogate, mean_kl, theta_old, theta_new, step, g, fvp = step_of(before, after, batch,
                                                                      config, spec)
    return step_probe(step, g, fvp, surrogate, mean_kl, theta_old, theta_new)


def train(config: Config, env_id: str) -> Iterator[Event]:
    """Run NPG on ``env_id`` for ``config.total_steps`` env steps, yielding events (see interface)."""
    yield from run_on_policy(config, env_id, init_state, update, config.value_epochs, probe)


def make_policy(params: dict[str, np.ndarray], env_id: str, config: Config) -> Callable:
    """The deterministic (argmax / mean) policy of saved flat ``params``: obs -> env action."""
    return pi.policy_from_flat(params, *pi.spaces_of_env(env_id))
