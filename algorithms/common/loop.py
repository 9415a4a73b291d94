"""The bookkeeping every on-policy ``train()`` shares: events, final parameters, periodic evaluation.

The algorithms' own loops stay in their modules; this holds only what would otherwise be copied.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator
from typing import Any

import jax
import numpy as np

from algorithms.common.aot import DiskCompiled
from algorithms.common.params_io import flatten_params
from algorithms.common.policy import (
    ActionSpec,
    host_distribution,
    host_value,
    make_deterministic_policy,
)
from algorithms.common.rollout import FinishedEpisode, RolloutCollector, evaluate_policy
from algorithms.interface import (
    SNAPSHOT_SECONDS,
    EpisodeEvent,
    Event,
    Finished,
    StopTraining,
    UpdateEvent,
)
from algorithms.trainer import EVAL_SEED_OFFSET


class Clock:
    """Seconds since train() started."""

    def __init__(self) -> None:
        self.start = time.perf_counter()

    def __call__(self) -> float:
        return time.perf_counter() - self.start


def episode_events(episodes: list[FinishedEpisode], clock: Clock) -> Iterator[EpisodeEvent]:
    now = clock()
    for ep in episodes:
        yield EpisodeEvent(
            step=ep.step,
            episode_return=ep.episode_return,
            length=ep.length,
            wall_time=now,
            info=dict(ep.info),
        )


def host_metrics(metrics: dict[str, Any]) -> dict[str, float]:
    """One device->host copy of the whole metrics dict, as Python floats."""
    return {k: float(v) for k, v in jax.device_get(metrics).items()}


def all_finite(metrics: dict[str, float]) -> bool:
    return all(math.isfinite(v) for v in metrics.values())


def flat_params(params: Any, collector: RolloutCollector) -> dict[str, np.ndarray]:
    """The agent's params (plus observation statistics, if any) as the flat dict Finished carries."""
    tree = dict(jax.device_get(params))
    if collector.obs_rms is not None:
        tree["obs_rms"] = collector.obs_rms.state()
    return flatten_params(tree)


def finished(
    params: Any, collector: RolloutCollector, clock: Clock, reason: str = "budget", message: str = ""
) -> Finished:
    return Finished(
        step=collector.steps,
        wall_time=clock(),
        params=flat_params(params, collector),
        reason=reason,
        message=message,
    )


class PeriodicEvaluation:
    """Deterministic evaluation every ``every`` env steps (0 = never); adds ``eval_return``,
    ``eval_success`` (if the env reports successes) and ``eval_seconds`` (how long it took)."""

    def __init__(self, env_id: str, every: int, episodes: int, seed: int) -> None:
        self.env_id, self.every, self.episodes = env_id, every, episodes
        self.seed = seed + EVAL_SEED_OFFSET
        self.next_step = every

    def __call__(self, params: Any, collector: RolloutCollector) -> dict[str, float]:
        if self.every <= 0 or collector.steps < self.next_step:
            return {}
        while self.next_step <= collector.steps:
            self.next_step += self.every
        start = time.perf_counter()
        policy = make_deterministic_policy(params["policy"], collector.spec, collector.obs_rms)
        result = evaluate_policy(policy, self.env_id, self.episodes, self.seed)
        out = {"eval_return": float(np.mean(result["returns"]))}
        if "successes" in result:
            out["eval_success"] = float(np.mean(result["successes"]))
        # so that a benchmark can take the evaluation out of the training time
        out["eval_seconds"] = time.perf_counter() - start
        return out


def rollout_to_device(rollout) -> dict[str, jax.Array]:
    """The whole rollout in one host->device transfer."""
    return jax.device_put(vars(rollout))


#: Updates by (config type, program key, action spec): a second run in this process with the same
#: program (the benches' three seeds, the tests) reuses the compiled function.
_UPDATES: dict[tuple, Callable] = {}


def default_program_key(config: Any, num_updates: int) -> Any:
    """What a compiled update may depend on, short of tracing it: everything but the seed."""
    return dataclasses.replace(config, seed=0), num_updates


def _cached_update(
    config: Any, spec: ActionSpec, num_updates: int, make_update: Callable,
    program_key: Callable[[Any, int], Any] = default_program_key,
):
    program = program_key(config, num_updates)
    key = (type(config), program, spec)
    try:
        hash(key)
    except TypeError:  # a field holds a list or another unhashable value: no reuse, still works
        return make_update(spec, num_updates)
    if key not in _UPDATES:
        if len(_UPDATES) > 32:
            _UPDATES.clear()
        name = f"{type(config).__module__.rsplit('.', 1)[-1]}-update"
        _UPDATES[key] = DiskCompiled(make_update(spec, num_updates), name, (
            type(config).__module__, type(config).__qualname__, program, spec))
    return _UPDATES[key]


def run_on_policy(
    config: Any,
    env_id: str,
    init_state: Callable[[jax.Array, int, ActionSpec, int], Any],
    make_update: Callable[[ActionSpec, int], Callable],
    num_shuffles: int,
    program_key: Callable[[Any, int], Any] = default_program_key,
) -> Iterator[Event]:
    """The loop every on-policy algorithm shares:

        for k = 1 .. total_steps / (num_envs · num_steps):
            rollout ← num_steps steps of num_envs envs with π_θk   (one batched forward per step)
            state, metrics ← update(state, rollout)              (one jitted call)
            yield the finished episodes, then an UpdateEvent

    ``init_state(rng, obs_dim, spec, num_updates)`` returns the algorithm's state, whose first
    element is the agent params ``{"policy", "value"}``; ``make_update(spec, num_updates)``
    returns the jitted ``update(state, rollout, shuffles) -> (state, metrics)``, where
    ``shuffles`` holds ``num_shuffles`` random permutations of the batch indices (minibatch order,
    drawn on the host). ``program_key(config, num_updates)`` holds everything the compiled update
    depends on besides its arguments' shapes (default: the config without its seed, and
    ``num_updates``): runs with equal keys share one compiled update, in this process and on disk
    (``common.aot``). One numpy Generator seeded with ``config.seed`` drives the initial weights,
    the actions and the shuffles: same seed, same curve. A NaN in the metrics stops the run with
    the parameters from before that update.
    """
    clock = Clock()
    collector = RolloutCollector(
        env_id, config.num_envs, config.seed, config.gamma, config.normalize_obs
    )
    try:
        batch_size = config.num_envs * config.num_steps
        num_updates = max(1, config.total_steps // batch_size)
        rng = np.random.default_rng(config.seed)
        state = init_state(rng, collector.obs_dim, collector.spec, num_updates)
        update_fn = _cached_update(
            config, collector.spec, num_updates, make_update, program_key
        )
        spec = collector.spec
        forward = lambda policy_params, obs: host_distribution(policy_params, obs, spec)  # noqa: E731
        evaluate = PeriodicEvaluation(env_id, config.eval_every, config.eval_episodes, config.seed)
        last_snapshot = -math.inf
        for update in range(1, num_updates + 1):
            params = state[0]
            # acting runs on a host copy of the params, one device->host copy per rollout
            rollout, episodes = collector.collect(
                forward, host_value, jax.device_get(params), rng, config.num_steps
            )
            shuffles = np.stack([rng.permutation(batch_size) for _ in range(num_shuffles)])
            new_state, metrics = update_fn(
                state, rollout_to_device(rollout), jax.device_put(shuffles.astype(np.int32))
            )
            metrics = host_metrics(metrics)
            if not all_finite(metrics):
                bad = ", ".join(k for k, v in metrics.items() if not math.isfinite(v))
                yield from episode_events(episodes, clock)
                yield finished(
                    params, collector, clock, "nan",
                    f"NaN in {bad} at update {update} (step {collector.steps}); "
                    "kept the parameters from before it",
                )
                return
            state = new_state
            metrics.update(evaluate(state[0], collector))
            snapshot = None
            if clock() - last_snapshot >= SNAPSHOT_SECONDS:  # for live views; costs one copy
                last_snapshot = clock()
                snapshot = flat_params(state[0], collector)
            try:
                yield from episode_events(episodes, clock)
                yield UpdateEvent(collector.steps, update, clock(), metrics, params=snapshot)
            except StopTraining:
                yield finished(state[0], collector, clock, "stopped")
                return
        yield finished(state[0], collector, clock)
    finally:
        collector.close()
