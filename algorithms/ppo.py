"""PPO: maximise the clipped surrogate with several epochs of minibatch SGD on each rollout.

The chapter's objective, for r_t(θ) = π_θ(a_t|s_t) / π_θold(a_t|s_t):

    L^CLIP(θ) = E_t[ min(r_t Â_t, clip(r_t, 1−ε, 1+ε) Â_t) ]

maximised together with a value loss and an entropy bonus,

    L(θ, φ) = −L^CLIP + c_v · ½ E_t[(V_φ(s_t) − R̂_t)²] − c_H · E_t[H(π_θ(·|s_t))],

with Â from GAE(γ, λ). One call of the jitted ``update`` does every epoch and minibatch of one
rollout (``lax.scan`` over both), so the Python loop only steps the envs.

Pseudo-code, following the chapter:
    for k = 1, 2, ...:
        collect T steps in each of N envs with π_θk (one batched action call per step)
        compute Â_t, R̂_t by GAE with V_φk
        for each epoch, for each minibatch:  one Adam step on L, gradient norm clipped
            (stop the whole update early once the approximate KL exceeds target_kl)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree

from algorithms.common import policy as pi
from algorithms.common.adam import AdamState, adam_direction, flat_size, init_adam
from algorithms.common.gae import gae
from algorithms.common.loop import run_on_policy
from algorithms.common.rollout import spaces_for
from algorithms.interface import Event


@dataclass(frozen=True)
class Config:
    """PPO's knobs; with the defaults the cart-pole reaches 475 well inside the 100k-step budget
    (4-12k steps on the bench seeds, bench/RESULTS.md; chapter 4)."""

    total_steps: int = 100_000  # env steps over all envs together
    seed: int = 0  # seeds the networks, the action sampling and the envs (env i gets seed + i)
    num_envs: int = 8  # N parallel envs in the vector env
    num_steps: int = 32  # T steps per env per rollout; batch = N·T
    gamma: float = 0.98  # discount γ
    gae_lambda: float = 0.8  # GAE's λ: 0 = one-step TD, 1 = Monte Carlo
    learning_rate: float = 1e-3  # Adam step size α
    anneal_lr: bool = True  # α decays linearly to 0 over the run
    update_epochs: int = 10  # K passes over each rollout
    num_minibatches: int = 4  # minibatches per epoch
    clip_eps: float = 0.2  # ε of the clipped surrogate (chapters 4 and 5)
    vf_coef: float = 0.5  # c_v, weight of the value loss
    ent_coef: float = 0.0  # c_H, weight of the entropy bonus
    max_grad_norm: float = 0.5  # the gradient's global norm is clipped to this
    target_kl: float | None = None  # stop the epochs once approx KL exceeds this (None = never)
    normalize_advantages: bool = True  # Â ← (Â − mean) / std within each minibatch
    normalize_obs: bool = False  # running mean/std normalisation of observations
    hidden: tuple[int, ...] = (64, 64)  # hidden layer widths of the policy and value MLPs
    init_log_std: float = 0.0  # initial log σ of a Gaussian policy (Box actions)
    eval_every: int = 0  # deterministic evaluation every this many env steps (0 = off)
    eval_episodes: int = 10  # episodes per evaluation

    def __post_init__(self) -> None:
        batch = self.num_envs * self.num_steps
        if min(self.num_envs, self.num_steps, self.num_minibatches, self.update_epochs) < 1:
            raise ValueError("num_envs, num_steps, num_minibatches and update_epochs must be ≥ 1")
        if batch % self.num_minibatches:
            raise ValueError(
                f"num_envs·num_steps = {batch} is not divisible by num_minibatches = "
                f"{self.num_minibatches}"
            )


def clipped_surrogate(ratio: jax.Array, advantage: jax.Array, eps: float) -> jax.Array:
    """Per-sample L^CLIP = min(r Â, clip(r, 1−ε, 1+ε) Â) (to be maximised)."""
    return jnp.minimum(ratio * advantage, jnp.clip(ratio, 1.0 - eps, 1.0 + eps) * advantage)


def explained_variance(values: jax.Array, returns: jax.Array) -> jax.Array:
    """1 − Var[R̂ − V] / Var[R̂]: 1 is a perfect critic, 0 no better than a constant."""
    return 1.0 - jnp.var(returns - values) / (jnp.var(returns) + 1e-8)


class Knobs(NamedTuple):
    """The Config numbers the update reads. They reach the jitted update as float32 arrays (part
    of its state) rather than as constants compiled into it, so one compiled update serves every
    value: a run that changes only these, the seed or the budget loads its update from the
    compilation cache instead of compiling it again (about a second)."""

    gamma: jax.Array
    gae_lambda: jax.Array
    learning_rate: jax.Array
    clip_eps: jax.Array
    vf_coef: jax.Array
    ent_coef: jax.Array
    max_grad_norm: jax.Array
    target_kl: jax.Array  # +inf when Config.target_kl is None
    anneal_steps: jax.Array  # minibatch steps over which α decays to 0 (+inf: no annealing)


#: Config fields copied into Knobs as they are
_KNOB_FIELDS = (
    "gamma", "gae_lambda", "learning_rate", "clip_eps", "vf_coef", "ent_coef", "max_grad_norm",
)

#: Config fields the compiled update does not depend on: the Knobs (target_kl, anneal_lr and the
#: budget become two of them), the seed, and what only the host side reads (observation
#: normalisation, initial σ, evaluation)
DATA_FIELDS = (
    *_KNOB_FIELDS, "target_kl", "anneal_lr", "total_steps", "seed", "normalize_obs",
    "init_log_std", "eval_every", "eval_episodes",
)


def program_key(config: Config, num_updates: int = 0) -> Config:
    """``config`` with its ``DATA_FIELDS`` at their defaults: runs with equal keys share one
    compiled update (in this process and on disk, ``common.aot``). A test checks that changing
    any of these fields leaves the lowered program unchanged."""
    defaults = Config()
    return dataclasses.replace(config, **{name: getattr(defaults, name) for name in DATA_FIELDS})


def knobs_of(config: Config, num_updates: int) -> Knobs:
    """``config``'s numbers as the update's ``Knobs``; ``num_updates`` sets the annealing length."""
    steps = num_updates * config.update_epochs * config.num_minibatches
    values = {name: getattr(config, name) for name in _KNOB_FIELDS}
    values["target_kl"] = np.inf if config.target_kl is None else config.target_kl
    values["anneal_steps"] = steps if config.anneal_lr else np.inf
    return Knobs(**{name: np.float32(v) for name, v in values.items()})


def ppo_loss(params, batch, spec: pi.ActionSpec, knobs: Knobs, normalize_advantages: bool = True):
    """L(θ, φ) on one minibatch, and the diagnostics the chapter plots (ε, c_v, c_H from
    ``knobs``)."""
    dist = pi.distribution(params["policy"], batch["obs"], spec)
    log_ratio = pi.log_prob(dist, batch["actions"], spec) - batch["log_probs"]
    # r_t(θ) = π_θ(a|s) / π_θold(a|s)
    ratio = jnp.exp(log_ratio)
    adv = batch["advantages"]
    if normalize_advantages:
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    policy_loss = -clipped_surrogate(ratio, adv, knobs.clip_eps).mean()
    # ½ E[(V_φ(s) − R̂)²]
    value_loss = 0.5 * jnp.mean((pi.value(params["value"], batch["obs"]) - batch["returns"]) ** 2)
    entropy = pi.entropy(dist, spec).mean()
    loss = policy_loss + knobs.vf_coef * value_loss - knobs.ent_coef * entropy
    aux = {
        "loss": loss,
        "policy_loss": policy_loss,
        "value_loss": value_loss,
        "entropy": entropy,
        # KL(old‖new) ≈ E[(r − 1) − log r], always ≥ 0
        "approx_kl": jnp.mean((ratio - 1.0) - log_ratio),
        "clip_fraction": jnp.mean((jnp.abs(ratio - 1.0) > knobs.clip_eps).astype(jnp.float32)),
    }
    return loss, aux


#: Adam's ε; β₁ = 0.9 and β₂ = 0.999 are common.adam's defaults
ADAM_EPS = 1e-5


def adam_step(theta, grads, opt_state: AdamState, knobs: Knobs):
    """One step θ ← θ − α_t · Adam(clip(g)), with the gradient's norm clipped to max_grad_norm
    and α_t = α · (1 − t / anneal_steps) after t applied steps."""
    norm = jnp.linalg.norm(grads)
    # g ← g · max_norm / ‖g‖ when ‖g‖ > max_norm
    grads = jnp.where(norm < knobs.max_grad_norm, grads, grads / norm * knobs.max_grad_norm)
    t = opt_state.count.astype(jnp.float32)
    alpha = knobs.learning_rate * (1.0 - jnp.minimum(t, knobs.anneal_steps) / knobs.anneal_steps)
    direction, opt_state = adam_direction(grads, opt_state, eps=ADAM_EPS)
    return theta - alpha * direction, opt_state, norm


def make_update(config: Config, spec: pi.ActionSpec):
    """The jitted ``update((params, opt_state, knobs), rollout, shuffles)`` returning the new
    state and the metrics (``shuffles``: one permutation of the batch indices per epoch).

    Only ``config``'s structure is compiled in (batch shape, minibatches, network, advantage
    normalisation); its numbers come in ``knobs`` (``knobs_of``). Inside, the parameters travel
    as one flat vector (``ravel_pytree``), so Adam and the gradient clipping are a handful of
    operations rather than a handful per layer: same arithmetic, about a quarter less compile
    time. ``opt_state`` is Adam's state for that vector (``common.adam.init_adam``).
    """

    def update(state, rollout: dict, shuffles):
        params, opt_state, knobs = state
        values, last_values, log_probs = pi.rollout_statistics(params, rollout, spec)
        advantages, returns = gae(
            rollout["rewards"], values, rollout["dones"], last_values,
            knobs.gamma, knobs.gae_lambda,
        )
        flat = lambda x: x.reshape((-1, *x.shape[2:]))  # noqa: E731  [T, N, ...] -> [T·N, ...]
        batch = {
            "obs": flat(rollout["obs"]),
            "actions": flat(rollout["actions"]),
            "log_probs": flat(log_probs),  # log π_θold(a|s), fixed during the epochs
            "advantages": flat(advantages),
            "returns": flat(returns),
        }
        theta, unravel = ravel_pytree(params)  # θ and φ together, as one vector
        grad_fn = jax.value_and_grad(
            lambda theta, minibatch: ppo_loss(
                unravel(theta), minibatch, spec, knobs, config.normalize_advantages
            ),
            has_aux=True,
        )

        def minibatch_step(carry, indices):
            theta, opt_state, stopped = carry
            minibatch = jax.tree_util.tree_map(lambda x: x[indices], batch)
            (_, aux), grads = grad_fn(theta, minibatch)
            # the KL is measured before this step: past target_kl, no further step is applied
            stopped = stopped | (aux["approx_kl"] > knobs.target_kl)
            new_theta, new_opt_state, aux["grad_norm"] = adam_step(theta, grads, opt_state, knobs)
            theta = jnp.where(stopped, theta, new_theta)
            opt_state = jax.tree_util.tree_map(
                lambda new, old: jnp.where(stopped, old, new), new_opt_state, opt_state
            )
            aux["applied"] = 1.0 - stopped.astype(jnp.float32)
            return (theta, opt_state, stopped), aux

        def epoch(carry, perm):
            return jax.lax.scan(minibatch_step, carry, perm.reshape(config.num_minibatches, -1))

        (theta, opt_state, _), aux = jax.lax.scan(
            epoch, (theta, opt_state, jnp.asarray(False)), shuffles
        )
        metrics = {k: v.mean() for k, v in aux.items() if k != "applied"}
        metrics["minibatch_steps"] = aux["applied"].sum()
        metrics["explained_variance"] = explained_variance(flat(values), batch["returns"])
        return (unravel(theta), opt_state, knobs), metrics

    return jax.jit(update)


def train(config: Config, env_id: str) -> Iterator[Event]:
    """Run PPO on ``env_id`` for ``config.total_steps`` env steps, yielding events (see interface)."""
    def init_state(rng, obs_dim, spec, num_updates):
        params = {
            "policy": pi.init_policy(rng, obs_dim, spec, config.hidden, config.init_log_std),
            "value": pi.init_value(rng, obs_dim, config.hidden),
        }
        return params, init_adam(flat_size(params)), knobs_of(config, num_updates)

    def build_update(spec, num_updates):
        return make_update(config, spec)

    yield from run_on_policy(
        config, env_id, init_state, build_update, config.update_epochs, program_key
    )


def check_spaces(observation_space, action_space) -> None:
    """Raise ValueError unless the spaces are a Box observation and a Discrete or 1-D Box action."""
    pi.spaces_of(observation_space, action_space)


def make_policy(params: dict[str, np.ndarray], env_id: str, config: Config) -> Callable:
    """The deterministic (argmax / mean) policy of saved flat ``params``: obs -> env action."""
    return pi.policy_from_flat(params, *spaces_for(env_id))
