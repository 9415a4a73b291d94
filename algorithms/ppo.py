"""PPO: maximise the clipped surrogate with several epochs of minibatch SGD on each rollout.

Chapter 4's objective, for the probability ratio r_t(θ′) = π_θ′(a_t|s_t) / π_θ(a_t|s_t) of the
policy being fitted, θ′, to the policy θ that collected the rollout:

    L^CLIP(θ′) = E_t[ min(r_t Â_t, clip(r_t, 1−ε, 1+ε) Â_t) ]

maximised together with a value loss and an entropy bonus (the knobs are ``config.Config``'s):

    L(θ′, φ) = −L^CLIP + c_v · ½ E_t[(V_φ(s_t) − R̂_t)²] − c_H · E_t[H(π_θ′(·|s_t))],

with Â from GAE(γ, λ). One call of the jitted ``update`` does every epoch and minibatch of one
rollout (``lax.scan`` over both), so the Python loop only steps the envs.

Pseudo-code, following the chapter:
    for k = 1, 2, ...:
        collect T steps in each of N envs with π_θk
        compute Â_t, R̂_t by GAE with V_φk
        for each of K epochs, for each minibatch:  one Adam step on L, gradient norm clipped
            (stop the epochs early once the approximate KL exceeds target_kl)
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import optax

from algorithms.common import policy as pi
from algorithms.common.gae import gae
from algorithms.common.onpolicy import run_on_policy
from algorithms.common.optim import init_optimizer
from algorithms.config.ppo import Config
from algorithms.interface import Event

__all__ = ["Config", "clipped_surrogate", "ppo_loss", "make_optimizer", "update", "probe",
           "PROBE_TABLE", "train", "make_policy"]


def clipped_surrogate(ratio: jax.Array, advantage: jax.Array, eps: float) -> jax.Array:
    """Per-sample L^CLIP = min(r Â, clip(r, 1−ε, 1+ε) Â) (to be maximised)."""
    return jnp.minimum(ratio * advantage, jnp.clip(ratio, 1.0 - eps, 1.0 + eps) * advantage)


def explained_variance(values: jax.Array, returns: jax.Array) -> jax.Array:
    """1 − Var[R̂ − V] / Var[R̂]: 1 is a perfect critic, 0 no better than a constant."""
    return 1.0 - jnp.var(returns - values) / (jnp.var(returns) + 1e-8)


def ppo_loss(params, batch: dict, config: Config, spec: pi.ActionSpec):
    """L(θ′, φ) on one minibatch, and the diagnostics the chapter plots."""
    dist = pi.distribution(params["policy"], batch["obs"], spec)
    log_ratio = pi.log_prob(dist, batch["actions"], spec) - batch["log_probs"]
    # r_t = π_θ′(a|s) / π_θ(a|s)
    ratio = jnp.exp(log_ratio)
    adv = batch["advantages"]
    if config.normalize_advantages:
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    policy_loss = -clipped_surrogate(ratio, adv, config.clip_eps).mean()
    # ½ E[(V_φ(s) − R̂)²]
    value_loss = 0.5 * jnp.mean((pi.value(params["value"], batch["obs"]) - batch["returns"]) ** 2)
    entropy = pi.entropy(dist, spec).mean()
    loss = policy_loss + config.vf_coef * value_loss - config.ent_coef * entropy
    aux = {
        "loss": loss,
        "policy_loss": policy_loss,
        "value_loss": value_loss,
        "entropy": entropy,
        # KL(π_θ ‖ π_θ′) ≈ E[(r − 1) − log r], always ≥ 0
        "approx_kl": jnp.mean((ratio - 1.0) - log_ratio),
        "clip_fraction": jnp.mean((jnp.abs(ratio - 1.0) > config.clip_eps).astype(jnp.float32)),
    }
    return loss, aux


#: The chapter table `tutor inspect` fills from ``probe``: chapter 5's clip table.
PROBE_TABLE = "clip"


@partial(jax.jit, static_argnames=("config", "spec"))
def probe(before, after, batch: dict, config: Config, spec: pi.ActionSpec) -> dict:
    """Chapter 5's table on this update's own samples, where the update left them: every sample's
    ratio r = π_θ′(a|s) / π_θ(a|s) of the policy after the epochs (``after``) to the one that
    collected the rollout (``before``), and its Â (normalised over the batch when the loss
    normalises). For the first ``probe_samples`` samples r, Â, L^CLIP and ∂L/∂r (0 where the clip
    went flat); for all, the ratios' histogram over [1 − 3ε, 1 + 3ε] split by the sign of Â, the
    fraction past each edge of the band, and the approximate KL."""
    samples, _ = rollout_samples(before[0], batch, config, spec)
    dist = pi.distribution(after[0]["policy"], samples["obs"], spec)
    log_ratio = pi.log_prob(dist, samples["actions"], spec) - samples["log_probs"]
    ratio, adv = jnp.exp(log_ratio), samples["advantages"]
    if config.normalize_advantages:
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    n, eps = config.probe_samples, config.clip_eps
    slope = jax.vmap(jax.grad(lambda r, a: clipped_surrogate(r, a, eps)))
    edges = jnp.linspace(1.0 - 3 * eps, 1.0 + 3 * eps, 25)
    inside = jnp.clip(ratio, edges[0], edges[-1])  # the outermost bins also count what lies past

    def histogram(mask):
        return jnp.histogram(inside, bins=edges, weights=mask.astype(jnp.float32))[0]

    return {
        "ratio": ratio[:n],
        "advantage": adv[:n],
        "objective": clipped_surrogate(ratio[:n], adv[:n], eps),
        "gradient": slope(ratio[:n], adv[:n]),
        "hist_edges": edges,
        "hist_positive": histogram(adv > 0),
        "hist_negative": histogram(adv < 0),
        "clip_high": jnp.mean(ratio > 1.0 + eps),
        "clip_low": jnp.mean(ratio < 1.0 - eps),
        "approx_kl": jnp.mean((ratio - 1.0) - log_ratio),
    }


def num_updates(config: Config) -> int:
    return max(1, config.total_steps // (config.num_envs * config.num_steps))


def make_optimizer(config: Config) -> optax.GradientTransformation:
    """Adam with the gradient's global norm clipped to max_grad_norm, α decaying linearly to 0
    over the run's minibatch steps if anneal_lr."""
    learning_rate = config.learning_rate
    if config.anneal_lr:
        steps = num_updates(config) * config.update_epochs * config.num_minibatches
        learning_rate = optax.linear_schedule(config.learning_rate, 0.0, steps)
    return optax.flatten(optax.chain(
        optax.clip_by_global_norm(config.max_grad_norm),
        optax.adam(learning_rate, eps=1e-5),
    ))


def init_state(config: Config, rng, obs_dim: int, spec: pi.ActionSpec):
    params = {
        "policy": pi.init_policy(rng, obs_dim, spec, config.hidden_sizes, config.init_log_std),
        "value": pi.init_value(rng, obs_dim, config.hidden_sizes),
    }
    return params, init_optimizer(make_optimizer(config), params)


def rollout_samples(params, batch: dict, config: Config, spec: pi.ActionSpec):
    """The rollout ``[T, N, ...]`` as ``[T·N, ...]`` samples under the params that collected it:
    obs, actions, log π_θ(a|s), Â and R̂ by GAE(γ, λ); and V_φ(s) of every sample."""
    values, last_values, log_probs = pi.rollout_statistics(params, batch, spec)
    advantages, returns = gae(batch["rewards"], values, batch["dones"], last_values,
                              config.gamma, config.gae_lambda)
    flat = lambda x: x.reshape((-1, *x.shape[2:]))  # noqa: E731  [T, N, ...] -> [T·N, ...]
    samples = {
        "obs": flat(batch["obs"]),
        "actions": flat(batch["actions"]),
        "log_probs": flat(log_probs),  # log π_θ(a|s), fixed during the epochs
        "advantages": flat(advantages),
        "returns": flat(returns),
    }
    return samples, flat(values)


@partial(jax.jit, static_argnames=("config", "spec"))
def update(state, batch: dict, config: Config, spec: pi.ActionSpec):
    """Every epoch and minibatch of one rollout: ``(params, opt_state), metrics``."""
    params, opt_state = state
    optimizer = make_optimizer(config)
    samples, values = rollout_samples(params, batch, config, spec)
    grad_fn = jax.value_and_grad(ppo_loss, has_aux=True)

    def minibatch_step(carry, indices):
        params, opt_state, stopped = carry
        minibatch = jax.tree.map(lambda x: x[indices], samples)
        (_, aux), grads = grad_fn(params, minibatch, config, spec)
        aux["grad_norm"] = optax.tree.norm(grads)
        updates, new_opt_state = optimizer.update(grads, opt_state, params)
        new_params = optax.apply_updates(params, updates)
        if config.target_kl is not None:
            # the KL is measured before this step: past target_kl, no further step is applied
            stopped = stopped | (aux["approx_kl"] > config.target_kl)
            keep = lambda new, old: jnp.where(stopped, old, new)  # noqa: E731
            new_params = jax.tree.map(keep, new_params, params)
            new_opt_state = jax.tree.map(keep, new_opt_state, opt_state)
        aux["applied"] = 1.0 - stopped.astype(jnp.float32)
        return (new_params, new_opt_state, stopped), aux

    def epoch(carry, permutation):
        return jax.lax.scan(minibatch_step, carry,
                            permutation.reshape(config.num_minibatches, -1))

    (params, opt_state, _), aux = jax.lax.scan(
        epoch, (params, opt_state, jnp.asarray(False)), batch["shuffles"])
    metrics = {k: v.mean() for k, v in aux.items() if k != "applied"}
    metrics["minibatch_steps"] = aux["applied"].sum()
    metrics["explained_variance"] = explained_variance(values, samples["returns"])
    return (params, opt_state), metrics


def train(config: Config, env_id: str) -> Iterator[Event]:
    """Run PPO on ``env_id`` for ``config.total_steps`` env steps, yielding events (see interface)."""
    yield from run_on_policy(config, env_id, init_state, update, config.update_epochs, probe)


def make_policy(params: dict[str, np.ndarray], env_id: str, config: Config) -> Callable:
    """The deterministic (argmax / mean) policy of saved flat ``params``: obs -> env action."""
    return pi.policy_from_flat(params, *pi.spaces_of_env(env_id))
