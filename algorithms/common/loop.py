"""The bookkeeping every on-policy ``train()`` shares: events, final parameters, periodic evaluation.

The algorithms' own loops stay in their modules; this holds only what would otherwise be copied.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from typing import Any

import jax
import numpy as np

from algorithms.common.params_io import flatten_params
from algorithms.common.policy import make_deterministic_policy
from algorithms.common.rollout import FinishedEpisode, RolloutCollector, evaluate_policy
from algorithms.interface import EpisodeEvent, Finished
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
    """Deterministic evaluation every ``every`` env steps (0 = never); adds ``eval_return``."""

    def __init__(self, env_id: str, every: int, episodes: int, seed: int) -> None:
        self.env_id, self.every, self.episodes = env_id, every, episodes
        self.seed = seed + EVAL_SEED_OFFSET
        self.next_step = every

    def __call__(self, params: Any, collector: RolloutCollector) -> dict[str, float]:
        if self.every <= 0 or collector.steps < self.next_step:
            return {}
        while self.next_step <= collector.steps:
            self.next_step += self.every
        policy = make_deterministic_policy(params["policy"], collector.spec, collector.obs_rms)
        result = evaluate_policy(policy, self.env_id, self.episodes, self.seed)
        out = {"eval_return": float(np.mean(result["returns"]))}
        if "successes" in result:
            out["eval_success"] = float(np.mean(result["successes"]))
        return out
