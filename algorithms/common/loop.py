"""The contract both training loops keep (``onpolicy`` and ``offpolicy``), and the bookkeeping
they share, so the two read alike and behave alike.

Both loops:

* take ``(config, env_id, ...)`` and yield ``interface`` events: an ``EpisodeEvent`` per finished
  training episode, an ``UpdateEvent`` per update call, and a ``Finished`` last;
* act with numpy on host copies of the parameters (one copy per rollout or update call): for
  networks this small a jitted call per env step costs ten times the arithmetic;
* draw every random number of acting from one numpy Generator seeded ``config.seed`` (the
  updates use their own JAX keys or host-drawn shuffles), so the same seed gives the same run;
* evaluate the deterministic policy every ``config.eval_every`` env steps (``PeriodicEvaluation``)
  and attach the evaluated parameters to that update's event;
* end a run whose update produced a non-finite number with ``Finished(reason="nan")`` and the
  parameters from *before* that update;
* answer ``StopTraining`` thrown in at a yield with ``Finished(reason="stopped")`` and the current
  parameters;
* ask the algorithm for a probe only on the update calls that keep one (``probe_due``): the
  algorithm's ``probe(before, after, batch, config, spec)`` is a jitted function of the state
  before the update, the state after it and the batch it learned from, separate from ``update``,
  so the program that learns is the same with probes on or off.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from algorithms.common.evaluation import PeriodicEvaluation
from algorithms.interface import SNAPSHOT_SECONDS, EpisodeEvent, Finished, UpdateEvent

FlatParams = dict[str, np.ndarray]


class LoopRecorder:
    """Builds a loop's events: the clock, periodic evaluation and parameter snapshots."""

    def __init__(self, config: Any, env_id: str) -> None:
        self.start = time.perf_counter()
        self.evaluation = PeriodicEvaluation(env_id, config.eval_every, config.eval_episodes,
                                             config.seed)
        self.last_snapshot = -math.inf
        self.probe_every = getattr(config, "probe_every", 0)
        self.calls = 0  # update calls so far (an off-policy call fuses several updates)

    def seconds(self) -> float:
        """Seconds since the loop started."""
        return time.perf_counter() - self.start

    def episode(self, step: int, episode_return: float, length: int,
                info: dict[str, float] | None = None) -> EpisodeEvent:
        return EpisodeEvent(step, float(episode_return), int(length), self.seconds(),
                            dict(info or {}))

    def update(self, step: int, update: int, metrics: dict[str, float],
               export: Callable[[], FlatParams],
               policy: Callable[[], Callable[[np.ndarray], np.ndarray]],
               probe: Any = None) -> UpdateEvent:
        """The UpdateEvent after an update: runs the periodic evaluation when it is due (with
        ``policy()``, the deterministic policy of the new parameters) and attaches ``export()``
        when it did, or when the last snapshot is a second old; attaches ``probe`` (a device-side
        dict the loop computed because ``probe_due()`` said so, fetched here) if there is one."""
        snapshot = None
        if self.evaluation.due(step):
            metrics = {**metrics, **self.evaluation(policy(), step)}
            snapshot = export()
        elif self.seconds() - self.last_snapshot >= SNAPSHOT_SECONDS:
            snapshot = export()
        if snapshot is not None:
            self.last_snapshot = self.seconds()
        self.calls += 1
        kept = host_probe(probe) if probe else None
        return UpdateEvent(step, update, self.seconds(), metrics, params=snapshot, probe=kept)

    def probe_due(self) -> bool:
        """Whether the next update call gets a probe (its first, then every ``probe_every``-th):
        both loops call the algorithm's ``probe`` only then."""
        calls = self.calls + 1
        return bool(self.probe_every) and (calls == 1 or calls % self.probe_every == 0)

    def finished(self, step: int, params: FlatParams, reason: str = "budget",
                 message: str = "") -> Finished:
        return Finished(step, self.seconds(), params, reason, message)


def host_metrics(metrics: dict[str, Any]) -> dict[str, float]:
    """A jitted update's metrics as Python floats (one device-to-host copy of the whole dict)."""
    import jax

    return {k: float(v) for k, v in jax.device_get(metrics).items()}


def host_probe(probe: dict[str, Any]) -> dict[str, Any]:
    """A probe's arrays as JSON-ready Python lists and floats (one device-to-host copy)."""
    import jax

    out = {}
    for key, value in jax.device_get(probe).items():
        array = np.asarray(value)
        out[key] = array.tolist() if array.ndim else array.item()
    return out


def non_finite(metrics: dict[str, float]) -> list[str]:
    """The names of the metrics that are NaN or infinite."""
    return [k for k, v in metrics.items() if not math.isfinite(v)]


def nan_message(bad: list[str], update: int, step: int) -> str:
    return (f"non-finite {', '.join(bad)} at update {update} (step {step:,}); kept the parameters "
            "from before it")
