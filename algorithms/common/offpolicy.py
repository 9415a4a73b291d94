"""The loop DDPG, TD3 and SAC share: act, store the transition, learn from the replay buffer.

    for each env step:
        a ← uniform in the Box during warm-up, else the algorithm's exploring action  (numpy)
        store (s, a, r, s′, terminated) in the buffer D
        every update_every steps: update_every · updates_per_step updates on minibatches from D,
            fused into one jitted call; yield an UpdateEvent

The algorithm gives (its module's functions, passed by name):

* ``init_state(config, rng, obs_dim, box) -> state``: a NamedTuple whose ``actor`` field holds
  the actor's parameters;
* ``update(state, batches, config, box) -> (state, metrics)``: jitted with ``config`` and
  ``box`` static; ``batches`` have leading axes ``(n_updates, batch_size)``, metrics are means
  over them;
* ``probe(before, after, batch, config, box) -> dict``: jitted, the per-sample numbers the
  chapter's table names for the call's first minibatch ``batch``, worked from the state
  ``before`` the call exactly as its first update works them (the same random draws);
* ``act(actor, obs, config, box, rng) -> action``: numpy, on a host copy of ``state.actor``; an
  exploring action, or the deterministic one when ``rng`` is None;
* ``q_value(state, obs, config, box) -> Q(s, μ(s))``: jitted, for the overestimation probe;
* ``export(state) -> flat params`` (what ``Finished.params`` carries).

The loop calls ``probe`` only on the update calls that keep one (``LoopRecorder.probe_due``), as
the on-policy loop does, so the program that learns is the same with probes on or off.

The rest of the contract (events, evaluation, NaN, stopping) is ``common.loop``'s. The loop also
measures overestimation: the critic's Q(s₀, μ(s₀)) on the start states of the last few episodes,
next to the discounted return observed from them, G₀ = Σₜ γᵗ rₜ. An episode cut by the time limit
did not end there (its critic rightly bootstraps through the cut), so its G₀ gets the tail the
cut removed, γᵀ·Q(s_T, μ(s_T)), from the same critic: a bias in that tail is scaled by γᵀ (0.007
on the 500-step cart-poles, 0.13 on Pendulum's 200 steps, 0.6 on the reacher's 50 at γ = 0.99),
so the comparison is sharpest where γᵀ is small.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import jax
import numpy as np

from algorithms.common.envs import make_env
from algorithms.common.executables import on_disk
from algorithms.common.loop import LoopRecorder, host_metrics, nan_message, non_finite
from algorithms.common.normalize import RunningMeanStd, from_params, statistics_params
from algorithms.common.replay import ReplayBuffer
from algorithms.interface import Event, StopTraining


@dataclass(frozen=True)
class ActionBox:
    """The bounds of a continuous action space, hashable so a jitted update can take it as static.

    The networks squash their output into the box: a = bias + scale · tanh(·).
    """

    low: tuple[float, ...]
    high: tuple[float, ...]

    @classmethod
    def of(cls, action_space) -> ActionBox:
        return cls(tuple(float(x) for x in np.ravel(action_space.low)),
                   tuple(float(x) for x in np.ravel(action_space.high)))

    @property
    def dim(self) -> int:
        return len(self.low)

    @property
    def scale(self) -> np.ndarray:
        return (np.asarray(self.high, np.float32) - np.asarray(self.low, np.float32)) / 2.0

    @property
    def bias(self) -> np.ndarray:
        return (np.asarray(self.high, np.float32) + np.asarray(self.low, np.float32)) / 2.0


def fused_updates(update_one: Callable, state: Any, batches: Any, config: Any, box: ActionBox):
    """``update_one(state, batch, config, box) -> (state, metrics)`` on each minibatch of
    ``batches`` in turn, as one ``lax.scan``: the last state and the metrics' means over the
    minibatches."""
    import jax.numpy as jnp

    def step(state, batch):
        return update_one(state, batch, config, box)

    state, metrics = jax.lax.scan(step, state, batches)
    return state, jax.tree.map(jnp.mean, metrics)


def run_off_policy(
    config: Any,
    env_id: str,
    *,
    init_state: Callable,
    update: Callable,
    probe: Callable,
    act: Callable,
    q_value: Callable,
    export: Callable[[Any], dict[str, np.ndarray]],
) -> Iterator[Event]:
    """Train with the algorithm's functions (see the module docstring); yields interface events."""
    # the compiled programs from disk on a warm start (common.executables)
    update, probe, q_value = on_disk(update), on_disk(probe), on_disk(q_value)
    record = LoopRecorder(config, env_id)
    env = make_env(env_id)
    try:
        obs_dim = int(np.prod(env.observation_space.shape))
        box = ActionBox.of(env.action_space)
        action_shape = env.action_space.shape
        rng = np.random.default_rng(config.seed)
        state = init_state(config, rng, obs_dim, box)
        buffer = ReplayBuffer(obs_dim, box.dim, config.buffer_size, seed=config.seed)
        updates_per_call = max(1, round(config.update_every * config.updates_per_step))
        low, high = np.asarray(box.low, np.float32), np.asarray(box.high, np.float32)
        # s ↦ (s − mean) / std when config.normalize_obs; the buffer keeps the raw observations
        obs_norm = RunningMeanStd((obs_dim,)) if config.normalize_obs else None

        def norm(x):
            return x if obs_norm is None else obs_norm.normalize(x)

        def exported(state) -> dict[str, np.ndarray]:
            return {**export(state), **statistics_params(obs_norm)}

        def policy(actor):
            return lambda o: act(actor, norm(o), config, box, None)

        # of the last few finished episodes: (s₀, Σₜ γᵗ rₜ, γᵀ if cut by the time limit else 0, s_T)
        starts: deque[tuple[np.ndarray, float, float, np.ndarray]] = deque(
            maxlen=config.probe_episodes)
        probe_obs = np.zeros((2 * config.probe_episodes, obs_dim), np.float32)

        def start_episode(seed=None):
            s = np.asarray(env.reset(seed=seed)[0], np.float32).reshape(-1)
            if obs_norm is not None:
                obs_norm.update(s[None])
            return s

        obs = start_episode(config.seed)
        start_obs, ep_return, ep_discounted, discount, ep_length = obs, 0.0, 0.0, 1.0, 0
        actor = jax.device_get(state.actor)  # acting reads this host copy, renewed every update
        n_updates = step = 0
        for step in range(1, config.total_steps + 1):
            if step <= config.warmup_steps:
                action = rng.uniform(low, high).astype(np.float32)
            else:
                action = np.clip(act(actor, norm(obs[None]), config, box, rng)[0], low, high)
            next_obs, reward, terminated, truncated, info = env.step(action.reshape(action_shape))
            next_obs = np.asarray(next_obs, np.float32).reshape(-1)
            buffer.add(obs, action, float(reward), next_obs, bool(terminated))
            if obs_norm is not None:
                obs_norm.update(next_obs[None])
            ep_return += float(reward)
            ep_discounted += discount * float(reward)  # G₀ = Σₜ γᵗ rₜ
            discount *= config.gamma
            ep_length += 1
            obs = next_obs
            try:
                if terminated or truncated:
                    extra = {"is_success": float(info["is_success"])} if "is_success" in info else {}
                    yield record.episode(step, ep_return, ep_length, extra)
                    tail = discount if truncated and not terminated else 0.0
                    starts.append((start_obs, ep_discounted, tail, obs))
                    obs = start_episode()
                    start_obs, ep_return, ep_discounted, discount, ep_length = obs, 0.0, 0.0, 1.0, 0

                if step < config.warmup_steps or step % config.update_every:
                    continue
                batches = buffer.sample(config.batch_size, updates_per_call)
                batches["obs"], batches["next_obs"] = norm(batches["obs"]), norm(batches["next_obs"])
                batches = jax.device_put(batches)
                new_state, metrics = update(state, batches, config, box)
                metrics = host_metrics(metrics)
                bad = non_finite(metrics)
                if bad:
                    yield record.finished(step, exported(state), "nan",
                                          nan_message(bad, n_updates + updates_per_call, step))
                    return
                probed = probe(state, new_state, jax.tree.map(lambda x: x[0], batches), config,
                               box) if record.probe_due() else None
                state, n_updates = new_state, n_updates + updates_per_call
                actor = jax.device_get(state.actor)
                if starts:
                    k, n = len(starts), config.probe_episodes
                    probe_obs[:k] = np.stack([p[0] for p in starts])
                    probe_obs[n:n + k] = np.stack([p[3] for p in starts])
                    q = np.asarray(q_value(state, norm(probe_obs), config, box))
                    metrics["q_estimate"] = float(q[:k].mean())  # Q(s₀, μ(s₀)), start states
                    # G₀ = Σₜ γᵗ rₜ (+ γᵀ Q(s_T, μ(s_T)) for an episode the time limit cut)
                    observed = [p[1] + p[2] * q[n + i] for i, p in enumerate(starts)]
                    metrics["observed_return"] = float(np.mean(observed))
                    metrics["overestimation"] = metrics["q_estimate"] - metrics["observed_return"]
                yield record.update(step, n_updates, metrics, lambda s=state: exported(s),
                                    lambda a=actor: policy(a), probed)
            except StopTraining:
                yield record.finished(step, exported(state), "stopped",
                                      f"stopped at step {step:,} after {n_updates:,} updates")
                return
        yield record.finished(step, exported(state))
    finally:
        env.close()


def saved_actor_policy(params: dict[str, Any], env_id: str, config: Any, act: Callable):
    """A saved run's deterministic policy ``obs -> action`` (one observation or a batch), from
    the ``actor/...`` arrays of its flat params and the algorithm's ``act``."""
    from algorithms.common.params_io import unflatten_params

    env = make_env(env_id)
    box, action_shape = ActionBox.of(env.action_space), env.action_space.shape
    obs_shape = env.observation_space.shape
    env.close()
    actor = unflatten_params(params)["actor"]
    rms = from_params(params)

    def policy(obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, np.float32)
        batch = obs.reshape(-1, int(np.prod(obs_shape)))
        if rms is not None:
            batch = rms.normalize(batch)
        actions = act(actor, batch, config, box, None)
        return actions.reshape(action_shape) if obs.shape == obs_shape else actions.reshape(
            -1, *action_shape)

    return policy
