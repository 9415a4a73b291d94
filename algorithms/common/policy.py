"""The on-policy agent's networks: a stochastic policy π_θ(a|s) and a value function V_φ(s).

The policy is an MLP giving categorical logits (Discrete actions) or the mean of a diagonal Gaussian
with a learned, state-independent log σ (Box actions). A distribution is passed around as a tuple
(``(logits,)`` or ``(mean, log_std)``) so it is a pytree and jit-friendly.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from algorithms.common import distributions as D
from algorithms.common.mlp import apply_mlp, init_mlp


class UnsupportedSpaceError(ValueError):
    """The env's observation or action space is one these algorithms cannot handle."""


@dataclass(frozen=True)
class ActionSpec:
    """What the policy head must produce: ``n`` logits, or an ``n``-dimensional Gaussian whose
    log σ is held at or above ``log_std_floor`` if one is set (``with_log_std_floor``)."""

    discrete: bool
    n: int
    low: tuple[float, ...] = ()
    high: tuple[float, ...] = ()
    log_std_floor: float | None = None


def with_log_std_floor(spec: ActionSpec, floor: float | None) -> ActionSpec:
    """``spec`` whose Gaussian keeps log σ ≥ ``floor`` (a discrete spec, or None, unchanged)."""
    if spec.discrete or floor is None:
        return spec
    return dataclasses.replace(spec, log_std_floor=float(floor))


def spaces_of(observation_space, action_space) -> tuple[int, ActionSpec]:
    """(obs_dim, ActionSpec) for a Box observation and a Discrete or 1-D Box action."""
    import gymnasium as gym

    if not isinstance(observation_space, gym.spaces.Box):
        raise UnsupportedSpaceError(
            f"observation space {observation_space} is not a Box; only Box observations are supported"
        )
    obs_dim = int(np.prod(observation_space.shape))
    if isinstance(action_space, gym.spaces.Discrete):
        return obs_dim, ActionSpec(discrete=True, n=int(action_space.n))
    if isinstance(action_space, gym.spaces.Box) and len(action_space.shape) == 1:
        return obs_dim, ActionSpec(
            discrete=False,
            n=int(action_space.shape[0]),
            low=tuple(float(x) for x in action_space.low),
            high=tuple(float(x) for x in action_space.high),
        )
    raise UnsupportedSpaceError(
        f"action space {action_space} is not supported; use Discrete or a 1-D Box"
    )


def init_policy(key, obs_dim: int, spec: ActionSpec, hidden, init_log_std: float = 0.0) -> dict:
    params = {"net": init_mlp(key, [obs_dim, *hidden, spec.n], final_scale=0.01)}
    if not spec.discrete:
        params["log_std"] = jax.device_put(np.full((spec.n,), init_log_std, np.float32))
    return params


def init_value(key, obs_dim: int, hidden) -> list:
    return init_mlp(key, [obs_dim, *hidden, 1], final_scale=1.0)


def value(params, obs: jax.Array) -> jax.Array:
    """V_φ(s), shape ``obs.shape[:-1]``."""
    return apply_mlp(params, obs)[..., 0]


def distribution(params, obs: jax.Array, spec: ActionSpec) -> tuple:
    out = apply_mlp(params["net"], obs)
    if spec.discrete:
        return (out,)
    log_std = params["log_std"]
    if spec.log_std_floor is not None:
        # log σ = max(θ_σ, floor): below the floor the policy explores at the floor's σ
        log_std = jnp.maximum(log_std, spec.log_std_floor)
    return (out, jnp.broadcast_to(log_std, out.shape))


def sample_on_host(rng: np.random.Generator, dist: tuple, spec: ActionSpec) -> np.ndarray:
    """a ~ π(·|s) for a batch, drawn with numpy from the distribution's parameters.

    Categorical: the Gumbel-max trick, argmax(logits + G) with G ~ Gumbel(0, 1); Gaussian:
    μ + σ ε. Sampling on the host keeps random-number code out of the compiled functions (a
    threefry kernel costs seconds of compilation) and needs no key to be split on the device.
    """
    if spec.discrete:
        logits = dist[0]
        return np.argmax(logits + rng.gumbel(size=logits.shape), axis=-1).astype(np.int32)
    mean, log_std = dist
    return (mean + np.exp(log_std) * rng.standard_normal(mean.shape)).astype(np.float32)


def mode(dist: tuple, spec: ActionSpec):
    """The deterministic action used for evaluation: argmax of the logits, or the mean."""
    return np.argmax(dist[0], axis=-1) if spec.discrete else dist[0]


def log_prob(dist: tuple, actions: jax.Array, spec: ActionSpec) -> jax.Array:
    if spec.discrete:
        return D.categorical_log_prob(dist[0], actions)
    return D.gaussian_log_prob(dist[0], dist[1], actions)


def entropy(dist: tuple, spec: ActionSpec) -> jax.Array:
    return D.categorical_entropy(dist[0]) if spec.discrete else D.gaussian_entropy(*dist)


def kl(dist_p: tuple, dist_q: tuple, spec: ActionSpec) -> jax.Array:
    """KL(p‖q) per state."""
    if spec.discrete:
        return D.categorical_kl(dist_p[0], dist_q[0])
    return D.gaussian_kl(dist_p[0], dist_p[1], dist_q[0], dist_q[1])


def to_env_action(actions: np.ndarray, spec: ActionSpec) -> np.ndarray:
    """What the env receives: the integer action, or the Gaussian sample clipped to the Box.

    The unclipped sample is what the log-prob is computed on, so the gradient stays exact.
    """
    if spec.discrete:
        return np.asarray(actions, dtype=np.int64)
    return np.clip(actions, np.asarray(spec.low), np.asarray(spec.high)).astype(np.float32)


def make_deterministic_policy(params, spec: ActionSpec, obs_norm=None):
    """numpy obs ``[N, obs_dim]`` (or one ``[obs_dim]``) -> env actions, argmax or mean.

    ``params`` is the policy pytree; ``obs_norm`` (a RunningMeanStd or None) is applied first with
    frozen statistics, as during training. Runs on the host (``host_distribution``).
    """
    host_params = jax.device_get(params)

    def policy_fn(obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, np.float32)
        single = obs.ndim == 1
        batch = obs.reshape(1 if single else obs.shape[0], -1)
        if obs_norm is not None:
            batch = obs_norm.normalize(batch)
        actions = to_env_action(mode(host_distribution(host_params, batch, spec), spec), spec)
        return actions[0] if single else actions

    return policy_fn


def host_distribution(policy_params, obs: np.ndarray, spec: ActionSpec) -> tuple:
    """``distribution`` computed with numpy on host copies of the policy params (the acting path).

    Acting needs one forward pass of a few observations per env step. For networks this small a
    jitted call costs ~10x the arithmetic (dispatch, then waiting for the result), so the rollout
    runs the same ``apply_mlp`` with ``np.tanh`` on parameters copied to the host once per rollout.
    The update recomputes log π_θ(a|s) of the rollout's policy in JAX (``rollout_statistics``); the two agree to float32
    rounding (tested).
    """
    out = apply_mlp(policy_params["net"], obs, activation=np.tanh)
    if spec.discrete:
        return (out,)
    log_std = policy_params["log_std"]
    if spec.log_std_floor is not None:
        log_std = np.maximum(log_std, np.float32(spec.log_std_floor))
    return (out, np.broadcast_to(log_std, out.shape))


def host_value(params, obs: np.ndarray) -> np.ndarray:
    """V(s) with numpy on host copies of the agent's ``params`` (see ``host_distribution``)."""
    return apply_mlp(params["value"], obs, activation=np.tanh)[..., 0]


def policy_from_flat(flat_params: dict, obs_dim: int, spec: ActionSpec):
    """The deterministic policy of a saved run's flat params (see ``params_io``)."""
    from algorithms.common.normalize import from_params
    from algorithms.common.params_io import unflatten_params

    obs_norm = from_params(flat_params)
    if obs_norm is not None and np.shape(obs_norm.mean) != (obs_dim,):
        raise UnsupportedSpaceError("saved observation statistics do not match the env")
    return make_deterministic_policy(unflatten_params(flat_params)["policy"], spec, obs_norm)


def spaces_of_env(env_id: str) -> tuple[int, ActionSpec]:
    """(obs_dim, ActionSpec) of an env id, raising UnsupportedSpaceError for other spaces."""
    from algorithms.common.envs import make_env

    env = make_env(env_id)
    try:
        return spaces_of(env.observation_space, env.action_space)
    finally:
        env.close()


def rollout_statistics(params, rollout: dict, spec: ActionSpec):
    """V(s_t), V(s_T) and log π_θ(a_t|s_t) of a rollout ``[T, N, ...]`` under the params that
    collected it, computed in one batch inside the jitted update (not step by step)."""
    values = value(params["value"], rollout["obs"])
    last_values = value(params["value"], rollout["last_obs"])
    dist = distribution(params["policy"], rollout["obs"], spec)
    return values, last_values, log_prob(dist, rollout["actions"], spec)
