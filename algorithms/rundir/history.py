"""One run's summary, folded from its events the same way by the writer and by every reader.

``RunState`` is what summary.json holds; ``RunHistory`` keeps it up to date event by event (the
counts, the mean return of the last ``RECENT_EPISODES`` episodes, the step the goal was first
reached) and, for readers, the series the charts draw. The trainer's ``RunWriter`` and the
tutor's live view (``reader.RunFollower``) both feed it, so a live run, a finished one and a
re-attached one say the same numbers.

Standard library only (the env's goal comes from ``mini_envs.catalog``, plain data).
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from algorithms.rundir.layout import RECENT_EPISODES


@dataclasses.dataclass
class RunState:
    """What summary.json says about a run."""

    algo: str
    env_id: str
    run_dir: str
    label: str = ""  # a short human name, e.g. "ppo ε=0.1 s0" (``run_label``)
    experiment: str = ""  # the chapter experiment the run belongs to, if any
    group: str = ""  # the seed group (``tutor train --seeds``) the run belongs to, if any
    status: str = "running"  # running | budget | stopped | nan | error (| interrupted, when read)
    message: str = ""  # one line: why it stopped, or what failed
    steps: int = 0
    updates: int = 0
    episodes: int = 0
    wall_time: float = 0.0
    recent_return: float | None = None  # mean of the last 10 training episodes
    recent_length: float | None = None  # their mean length
    best_recent_return: float | None = None
    last_metrics: dict[str, float] = dataclasses.field(default_factory=dict)
    #: the first step whose deterministic evaluation reached the env's goal (None: not yet)
    goal_step: int | None = None
    #: the evaluation whose params best.npz holds: {"step", "mean_return", "metric", "value"},
    #: chosen by the env's goal ("success": the success rate; "return": the mean return); a run
    #: written before best.npz followed the goal has only "step" and "mean_return"
    best_eval: dict[str, Any] | None = None
    eval: dict[str, Any] | None = None  # final deterministic evaluation
    started: str = ""
    finished: str = ""
    pid: int = 0  # the training process, so a reader can tell a dead "running" run
    checkpoint: dict[str, Any] | None = None  # {"step", "request"} of the last checkpoint.npz
    #: the training process's compilations: {"hits", "misses"} of JAX's persistent cache, and
    #: {"loaded", "saved"}: whole programs read from and written to common.executables' files
    compile_cache: dict[str, int] | None = None



@dataclass
class Series:
    """A run's quantity over env steps (or seconds): what a chart draws."""

    name: str
    xs: list[float] = field(default_factory=list)
    ys: list[float] = field(default_factory=list)

    def add(self, x: float, y: float) -> None:
        if math.isfinite(x) and math.isfinite(y):
            self.xs.append(float(x))
            self.ys.append(float(y))


def goal_for(env_id: str):
    """The env's goal from ``mini_envs.catalog`` (None for an env it does not list)."""
    if not env_id:
        return None
    from mini_envs.catalog import goal_of

    return goal_of(env_id)


#: Fields of summary.json a reader takes as they are (the counts it folds from the events).
_FROM_SUMMARY = ("label", "experiment", "group", "status", "message", "best_eval", "eval",
                 "started", "finished", "pid", "checkpoint", "goal_step", "compile_cache")


class RunHistory:
    """A run's events folded into its ``state`` (summary.json's fields) and, with ``series``,
    into chart series: episode returns by env step and by second, and every update metric."""

    def __init__(self, state: RunState, *, series: bool = True, final_status: bool = True) -> None:
        self.state = state
        self.goal = goal_for(state.env_id)
        self.keep_series = series
        self.final_status = final_status  # a reader takes the status a Finished event gives
        self.title = state.label or Path(state.run_dir).name
        self.returns = Series("return")
        self.returns_by_time = Series("return")
        self.metrics: dict[str, Series] = {}
        self.seconds_at_step: dict[float, float] = {}  # each update's wall time
        self._returns: deque[float] = deque(maxlen=RECENT_EPISODES)
        self._lengths: deque[int] = deque(maxlen=RECENT_EPISODES)
        #: the latest periodic evaluation's value of the goal's metric (None: none yet, or no goal)
        self.last_eval: float | None = None

    # --- the events -----------------------------------------------------------------------
    def add(self, event: dict[str, Any]) -> None:
        """Fold one event (its JSON form, as metrics.jsonl holds it) into the state."""
        state = self.state
        kind = event.get("kind")
        step = int(event.get("step", 0))
        state.steps = max(state.steps, step)
        state.wall_time = float(event.get("wall_time", state.wall_time))
        if kind == "episode":
            episode_return = float(event["episode_return"])
            state.episodes += 1
            self._returns.append(episode_return)
            self._lengths.append(int(event.get("length", 0)))
            state.recent_return = sum(self._returns) / len(self._returns)
            state.recent_length = sum(self._lengths) / len(self._lengths)
            if len(self._returns) == RECENT_EPISODES and (
                    state.best_recent_return is None
                    or state.recent_return > state.best_recent_return):
                state.best_recent_return = state.recent_return
            if self.keep_series:
                self.returns.add(step, episode_return)
                self.returns_by_time.add(state.wall_time, episode_return)
        elif kind == "update":
            state.updates = int(event.get("update", state.updates + 1))
            metrics = event.get("metrics")
            state.last_metrics = dict(metrics) if isinstance(metrics, dict) else {}
            if self.goal is not None and isinstance(
                    state.last_metrics.get(self.goal.eval_metric), int | float):
                self.last_eval = float(state.last_metrics[self.goal.eval_metric])
            if state.goal_step is None and self.goal is not None and self.goal.reached(
                    state.last_metrics):
                state.goal_step = step
            if self.keep_series:
                self.seconds_at_step[float(step)] = state.wall_time
                for key, value in state.last_metrics.items():
                    if isinstance(value, int | float):
                        self.metrics.setdefault(key, Series(key)).add(step, value)
        elif kind == "finished" and self.final_status:
            state.status = str(event.get("reason", "budget"))
            state.message = str(event.get("message", ""))

    def apply_summary(self, summary: dict[str, Any]) -> None:
        """What summary.json says beyond the events: the status, its message, the label, the
        evaluations and the goal step (a summary written before runs recorded it lacks it)."""
        for key in _FROM_SUMMARY:
            if key not in summary:
                continue
            value = summary[key]
            if key in ("best_eval", "eval", "checkpoint", "compile_cache"):
                value = value if isinstance(value, dict) else None
            elif key == "goal_step":
                if not isinstance(value, int) or isinstance(value, bool):
                    continue
            elif key == "pid":
                value = value if isinstance(value, int) and not isinstance(value, bool) else 0
            else:
                value = "" if value is None else str(value)
            setattr(self.state, key, value)
        if self.state.label:
            self.title = self.state.label

    # --- what the views ask -----------------------------------------------------------------
    @property
    def threshold(self) -> float | None:
        """The return the charts' goal line shows (None when the goal is a success rate)."""
        return self.goal.value if self.goal is not None and self.goal.metric == "return" else None

    def steps_per_second(self) -> float:
        wall = self.state.wall_time
        return self.state.steps / wall if wall > 0 else 0.0

    def in_seconds(self, series: Series) -> Series:
        """An update metric's series against wall-clock seconds instead of env steps."""
        out = Series(series.name)
        for x, y in zip(series.xs, series.ys, strict=True):
            if x in self.seconds_at_step:
                out.add(self.seconds_at_step[x], y)
        return out

    # the views read (and a session sets) the summary's fields straight off the history:
    # run.status, run.steps; they live in ``state``, never in a copy beside it
    def __getattr__(self, name: str) -> Any:
        if name in _STATE_FIELDS and "state" in self.__dict__:
            return getattr(self.__dict__["state"], name)
        raise AttributeError(name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _STATE_FIELDS and "state" in self.__dict__:
            setattr(self.__dict__["state"], name, value)
        else:
            super().__setattr__(name, value)


_STATE_FIELDS = frozenset(f.name for f in dataclasses.fields(RunState))
