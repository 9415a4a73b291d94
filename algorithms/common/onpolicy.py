"""The loop REINFORCE, NPG, TRPO and PPO share: collect a rollout, update once, repeat.

    for k = 1 .. total_steps / (num_envs · num_steps):
        rollout ← num_steps steps of num_envs envs with π_θk   (numpy, on a host copy of θk)
        state, metrics ← update(state, rollout)              (one jitted call)
        yield the finished episodes, then an UpdateEvent

The algorithm gives ``init_state(config, rng, obs_dim, spec) -> state`` (the agent's params
``{"policy", "value"}`` first) and ``update(state, batch, config, spec) -> (state, metrics)``,
jitted with ``config`` and ``spec`` static (so runs with equal configs share one compiled update),
whose ``batch`` is the rollout (arrays ``[T, N, ...]``) plus ``"shuffles"``: ``num_shuffles``
permutations of the batch indices drawn on the host, for minibatch order; and ``probe(before,
after, batch, config, spec)``, the per-sample numbers its chapter's table names, which the loop
calls only on the updates that keep one. The rest of the contract (events, evaluation, NaN,
stopping, probes) is ``common.loop``'s.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import jax
import numpy as np

from algorithms.common.executables import on_disk
from algorithms.common.loop import LoopRecorder, host_metrics, nan_message, non_finite
from algorithms.common.normalize import statistics_params
from algorithms.common.params_io import flatten_params
from algorithms.common.policy import (
    ActionSpec,
    host_distribution,
    host_value,
    make_deterministic_policy,
    with_log_std_floor,
)
from algorithms.common.rollout import RolloutCollector
from algorithms.interface import Event, StopTraining


def run_on_policy(
    config: Any,
    env_id: str,
    init_state: Callable[[Any, np.random.Generator, int, ActionSpec], Any],
    update: Callable[[Any, dict, Any, ActionSpec], tuple[Any, dict]],
    num_shuffles: int,
    probe: Callable[[Any, Any, dict, Any, ActionSpec], dict] | None = None,
) -> Iterator[Event]:
    """Train with the algorithm's ``init_state`` and ``update`` (see the module docstring)."""
    update = on_disk(update)  # the compiled update from disk on a warm start (common.executables)
    probe = on_disk(probe) if probe is not None else None
    record = LoopRecorder(config, env_id)
    collector = RolloutCollector(env_id, config.num_envs, config.seed, config.gamma,
                                 config.normalize_obs, config.normalize_rewards)
    spec = with_log_std_floor(collector.spec, config.log_std_floor)

    def export(state) -> dict[str, np.ndarray]:
        params = flatten_params(jax.device_get(dict(state[0])))
        return {**params, **statistics_params(collector.obs_norm)}

    def policy(state):
        return make_deterministic_policy(state[0]["policy"], spec, collector.obs_norm)

    try:
        batch_size = config.num_envs * config.num_steps
        num_updates = max(1, config.total_steps // batch_size)
        rng = np.random.default_rng(config.seed)
        state = init_state(config, rng, collector.obs_dim, spec)
        for k in range(1, num_updates + 1):
            rollout, episodes = collector.collect(
                lambda params, obs: host_distribution(params, obs, spec), host_value,
                jax.device_get(state[0]), rng, config.num_steps,
            )
            batch = {key: value for key, value in vars(rollout).items() if value is not None}
            batch["shuffles"] = np.stack(
                [rng.permutation(batch_size) for _ in range(num_shuffles)]).astype(np.int32)
            batch = jax.device_put(batch)
            new_state, metrics = update(state, batch, config, spec)
            metrics = host_metrics(metrics)
            try:
                for ep in episodes:
                    yield record.episode(ep.step, ep.episode_return, ep.length, ep.info)
                bad = non_finite(metrics)
                if bad:
                    yield record.finished(collector.steps, export(state), "nan",
                                          nan_message(bad, k, collector.steps))
                    return
                probed = probe(state, new_state, batch, config, spec) \
                    if probe is not None and record.probe_due() else None
                state = new_state
                yield record.update(collector.steps, k, metrics, lambda s=state: export(s),
                                    lambda s=state: policy(s), probed)
            except StopTraining:
                yield record.finished(collector.steps, export(state), "stopped")
                return
        yield record.finished(collector.steps, export(state))
    finally:
        collector.close()
