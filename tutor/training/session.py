"""The UI side of a training run: the process, its controls, and the series its charts draw.

``RunData`` turns the trainer's event stream (live from a process, or read back from a finished
run's ``metrics.jsonl``) into chart series, so a live run, a finished run and recorded test
events all draw through the same code.
"""

from __future__ import annotations

import contextlib
import queue as queue_module
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tutor.charts import ChartSeries
from tutor.training.worker import RunSpec, worker_main

#: Chart panels: a title and the update-metric keys it overlays (shown when any is present).
PANELS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("losses", ("policy_loss", "actor_loss", "value_loss", "critic_loss")),
    ("KL and clip fraction", ("approx_kl", "kl", "quadratic_kl", "clip_fraction")),
    ("entropy and α", ("entropy", "alpha")),
    ("critic estimate vs observed return", ("q_estimate", "observed_return")),
)


@dataclass
class RunData:
    """Series for the charts, built event by event."""

    title: str
    returns: ChartSeries = field(default_factory=lambda: ChartSeries("return"))
    returns_by_time: ChartSeries = field(default_factory=lambda: ChartSeries("return"))
    metrics: dict[str, ChartSeries] = field(default_factory=dict)
    steps: int = 0
    updates: int = 0
    episodes: int = 0
    wall_time: float = 0.0
    last_metrics: dict[str, float] = field(default_factory=dict)
    status: str = "starting"
    message: str = ""
    run_dir: str = ""
    frame: str = ""
    threshold: float | None = None

    def add_event(self, event: dict[str, Any]) -> None:
        kind = event.get("kind")
        step = int(event.get("step", 0))
        self.steps = max(self.steps, step)
        self.wall_time = float(event.get("wall_time", self.wall_time))
        if kind == "episode":
            self.episodes += 1
            self.returns.add(step, event["episode_return"])
            self.returns_by_time.add(self.wall_time, event["episode_return"])
        elif kind == "update":
            self.updates = int(event.get("update", self.updates + 1))
            self.last_metrics = dict(event.get("metrics", {}))
            for key, value in self.last_metrics.items():
                self.metrics.setdefault(key, ChartSeries(key)).add(step, value)
        elif kind == "finished":
            self.status = event.get("reason", "budget")
            self.message = event.get("message", "")

    def panels(self) -> list[tuple[str, list[ChartSeries]]]:
        out = []
        for title, keys in PANELS:
            present = [self.metrics[k] for k in keys if k in self.metrics and self.metrics[k].xs]
            if present:
                out.append((title, present))
        return out

    def steps_per_second(self) -> float:
        return self.steps / self.wall_time if self.wall_time > 0 else 0.0

    def recent_return(self, n: int = 10) -> float | None:
        ys = self.returns.ys[-n:]
        return sum(ys) / len(ys) if ys else None

    @classmethod
    def from_run_dir(cls, run_dir: Path, title: str | None = None) -> RunData:
        """Rebuild a finished (or interrupted) run's series from its run directory."""
        from algorithms import rundir

        run_dir = Path(run_dir)
        data = cls(title or run_dir.name, run_dir=str(run_dir))
        for event in rundir.read_events(run_dir):
            with contextlib.suppress(KeyError, TypeError, ValueError):
                data.add_event(event)  # an event with missing or odd fields: keep the rest
        try:
            summary = rundir.read_summary(run_dir)
        except rundir.RunDirError as exc:
            summary = {"status": "broken", "message": str(exc)}
        data.status = str(summary.get("status", data.status))
        data.message = str(summary.get("message", data.message))
        return data


class TrainingSession:
    """One training process and its data. Call ``poll()`` often; it never blocks."""

    def __init__(self, spec: RunSpec) -> None:
        self.spec = spec
        self.data = RunData(spec.title())
        self.data.threshold = reward_threshold(spec.env_id)
        self.process = None
        self.started_at = 0.0
        self._queue = None
        self._pause = None
        self._stop = None
        self._save = None
        self._ended = False
        self.saved: dict[str, Any] | None = None  # the last checkpoint the worker wrote

    # --- lifecycle ----------------------------------------------------------------------------
    def start(self) -> None:
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")
        # Textual swaps sys.stdout/stderr for capture objects without a file descriptor, which
        # spawn (and the resource tracker that the queue's lock starts) must pass on: lend it
        # the real ones while the queue, the events and the process are made.
        with contextlib.redirect_stdout(sys.__stdout__), contextlib.redirect_stderr(sys.__stderr__):
            self._queue = ctx.Queue()
            self._pause = ctx.Event()
            self._stop = ctx.Event()
            self._save = ctx.Event()
            self.process = ctx.Process(target=worker_main,
                                       args=(self.spec, self._queue, self._pause, self._stop,
                                             self._save),
                                       daemon=True, name=f"rl-tutor-train-{self.spec.algo}")
            self.process.start()
        self.started_at = time.monotonic()
        self.data.status = "compiling"

    @property
    def running(self) -> bool:
        return self.process is not None and not self._ended

    @property
    def paused(self) -> bool:
        return bool(self._pause is not None and self._pause.is_set())

    def pause(self) -> None:
        if self._pause is not None and self.running:
            self._pause.set()
            self.data.status = "paused"

    def resume(self) -> None:
        if self._pause is not None and self.running:
            self._pause.clear()
            self.data.status = "running"

    def stop(self) -> None:
        """Stop after the current update; the run directory keeps everything written."""
        if self._stop is not None and self.running:
            self._stop.set()
            self._pause.clear()
            self.data.status = "stopping"

    def save(self) -> None:
        """Ask for the latest parameters in ``checkpoint.npz`` (answered with a "saved" message)."""
        if self._save is not None and self.running:
            self._save.set()

    def kill(self) -> None:
        """End the process now (quitting the app); nothing more is written."""
        if self.process is not None and self.process.is_alive():
            self.process.terminate()
            self.process.join(timeout=3)
            if self.process.is_alive():
                self.process.kill()
                self.process.join(timeout=3)
        self._ended = True

    # --- the stream ---------------------------------------------------------------------------
    def poll(self, limit: int = 2000) -> int:
        """Take what the process sent since the last call; returns how many messages."""
        if self._queue is None or self._ended:
            return 0
        handled = 0
        while handled < limit:
            try:
                kind, payload = self._queue.get_nowait()
            except queue_module.Empty:
                break
            except (EOFError, OSError):
                break
            handled += 1
            self._handle(kind, payload)
        if not self._ended and self.process is not None and not self.process.is_alive():
            # drain what it sent before it died, then report how it ended
            try:
                while True:
                    kind, payload = self._queue.get(timeout=0.05)
                    self._handle(kind, payload)
            except (queue_module.Empty, EOFError, OSError):
                pass
            if not self._ended:
                self._ended = True
                self.data.status = "error"
                code = self.process.exitcode
                self.data.message = (self.data.message or
                                     f"the training process ended unexpectedly (exit code {code})")
        return handled

    def _handle(self, kind: str, payload: dict[str, Any]) -> None:
        data = self.data
        if kind == "started":
            data.run_dir = payload["run_dir"]
        elif kind == "event":
            if data.status in ("compiling", "starting"):
                data.status = "running"
            data.add_event(payload)
        elif kind == "frame":
            data.frame = payload["text"]
        elif kind == "saved":
            self.saved = payload
        elif kind == "done":
            data.status = payload.get("status", "budget")
            data.message = payload.get("message", "")
            self._ended = True
        elif kind == "error":
            data.status = "error"
            data.message = payload.get("message", "training failed")
            self._ended = True


def reward_threshold(env_id: str) -> float | None:
    """The return the env's goal asks for (``mini_envs.catalog``), drawn as the charts' goal line."""
    from mini_envs.catalog import ENVS

    info = ENVS.get(env_id)
    return info.reward_threshold if info else None
