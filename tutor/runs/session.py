"""The UI side of a training run: the process, its controls, and the series its charts draw.

``RunData`` turns the trainer's event stream into chart series, whether it comes from a live run
(``TrainingSession`` follows the run directory as the worker writes it) or from a finished run's
files, so a live run, a finished run and recorded test events all draw through the same code.

A ``TrainingSession`` owns nothing but a run directory and, when it started the run, the process:
``attach`` follows a run some other window (or an earlier session of the tutor) started, so a
run is never trained twice and is found again after the tutor quits.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tutor.render.charts import ChartSeries
from tutor.runs.worker import LIVE_FRAME, RunSpec, read_control, write_control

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
    seconds_at_step: dict[float, float] = field(default_factory=dict)  # each update's wall time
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
    label: str = ""
    experiment: str = ""
    group: str = ""  # the seed group (tutor train --seeds) this run belongs to
    best_eval: dict[str, Any] | None = None
    goal_step: int | None = None  # first update whose deterministic evaluation reached the goal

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
            self.seconds_at_step[float(step)] = self.wall_time
            evaluated = self.last_metrics.get("eval_return")
            if (self.goal_step is None and self.threshold is not None and evaluated is not None
                    and evaluated >= self.threshold):
                self.goal_step = step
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

    def in_seconds(self, series: ChartSeries) -> ChartSeries:
        """An update metric's series against wall-clock seconds instead of env steps."""
        out = ChartSeries(series.name)
        for x, y in zip(series.xs, series.ys, strict=True):
            if x in self.seconds_at_step:
                out.add(self.seconds_at_step[x], y)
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
        try:
            summary = rundir.read_summary(run_dir)
        except rundir.RunDirError as exc:
            summary = {"status": "broken", "message": str(exc)}
        if isinstance(summary.get("env_id"), str):
            data.threshold = reward_threshold(summary["env_id"])
        for event in rundir.read_events(run_dir):
            with contextlib.suppress(KeyError, TypeError, ValueError):
                data.add_event(event)  # an event with missing or odd fields: keep the rest
        data.apply_summary(summary)
        if title is None and data.label:
            data.title = data.label
        return data

    def apply_summary(self, summary: dict[str, Any]) -> None:
        """What summary.json says: status, its message, the label and the best evaluation."""
        if "status" in summary:
            self.status = str(summary["status"])
        self.message = str(summary.get("message", self.message))
        self.label = str(summary.get("label", self.label) or self.label)
        self.experiment = str(summary.get("experiment", self.experiment) or "")
        self.group = str(summary.get("group", self.group) or "")
        best = summary.get("best_eval")
        self.best_eval = best if isinstance(best, dict) else None
        if self.threshold is None and isinstance(summary.get("env_id"), str):
            self.threshold = reward_threshold(summary["env_id"])


class TrainingSession:
    """One run being trained, followed through its run directory. Call ``poll()`` often; it never
    blocks. Either ``start()`` a new run from a ``RunSpec`` or ``attach(run_dir)`` to one."""

    def __init__(self, spec: RunSpec | None = None, run_dir: Path | str | None = None) -> None:
        if spec is None and run_dir is None:
            raise ValueError("a TrainingSession needs a RunSpec or a run directory")
        self.spec = spec
        self.run_dir = Path(spec.out if spec is not None else run_dir)
        self.data = RunData(spec.title() if spec is not None else self.run_dir.name,
                            run_dir=str(self.run_dir))
        if spec is not None:
            self.data.threshold = reward_threshold(spec.env_id)
            self.data.label = spec.label
            self.data.experiment = spec.experiment
            self.data.group = spec.group
        self.process: subprocess.Popen | None = None
        self.pid = 0
        self.started_at = time.monotonic()
        self._offset = 0  # bytes of metrics.jsonl already read
        self._summary_mtime = 0.0
        self._frame_mtime = 0.0
        self._ended = False
        self._final_seen = False
        self.saved: dict[str, Any] | None = None  # the last checkpoint the worker wrote
        self._save_requests = 0

    # --- lifecycle ----------------------------------------------------------------------------
    def start(self) -> None:
        """Start the worker process: its own session (it outlives the UI if asked to) and its own
        log; it lowers its CPU priority itself."""
        assert self.spec is not None
        self.run_dir.mkdir(parents=True, exist_ok=True)
        env = dict(os.environ)
        repo = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = repo + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        self.process = subprocess.Popen(
            [sys.executable, "-m", "tutor.runs.worker", self.spec.to_json()],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True, env=env, cwd=str(self.run_dir),
        )
        self.pid = self.process.pid
        self.started_at = time.monotonic()
        self.data.status = "starting"

    @classmethod
    def attach(cls, run_dir: Path | str) -> TrainingSession:
        """Follow a run that is (or was) training in another process: its series so far at once,
        then what it writes."""
        session = cls(run_dir=run_dir)
        session.poll()
        return session

    @property
    def running(self) -> bool:
        return not self._ended

    @property
    def waiting(self) -> bool:
        """Queued for a free CPU: its process has not started yet."""
        return self.spec is not None and self.process is None and not self._ended

    @property
    def paused(self) -> bool:
        return bool(read_control(self.run_dir).get("pause")) and self.running

    def pause(self) -> None:
        if self.running:
            write_control(self.run_dir, pause=True)
            self.data.status = "paused"

    def resume(self) -> None:
        if self.running:
            write_control(self.run_dir, pause=False)
            self.data.status = "running"

    def stop(self) -> None:
        """Stop after the current update, as Ctrl-C does headless: the parameters and a final
        status are written. A run still waiting for a CPU is simply never started."""
        if self.spec is not None and self.process is None and not self._ended:
            self._ended = True
            self.data.status = "not started"
            with contextlib.suppress(OSError):
                self.run_dir.rmdir()
            return
        if self.running:
            write_control(self.run_dir, stop=True, pause=False)
            self.data.status = "stopping"

    def save(self) -> None:
        """Ask for the latest parameters in ``checkpoint.npz`` (``saved`` is set once written)."""
        if self.running:
            self._save_requests = int(read_control(self.run_dir).get("save", 0)) + 1
            write_control(self.run_dir, save=self._save_requests)

    def kill(self) -> None:
        """End the process now; nothing more is written (a reader sees "interrupted")."""
        import signal

        from algorithms.rundir import process_alive

        pid = self.pid or self._summary_pid()
        if pid and process_alive(pid):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        if self.process is not None:
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(timeout=5)
        self.poll()

    # --- following the run directory ----------------------------------------------------------
    def poll(self) -> int:
        """Read what the worker wrote since the last call; returns how many events."""
        if self._ended or (self.spec is not None and self.process is None):
            return 0  # ended, or waiting for a free CPU
        events = self._read_events()
        self._read_summary()
        self._read_frame()
        if not self._final_seen and not self._process_alive():
            # the process is gone: take its last words, then say how it ended
            events += self._read_events()
            self._read_summary(force=True)
            if self.data.status in ("starting", "running", "paused", "stopping", "compiling"):
                self.data.status = "interrupted"
                code = self.process.returncode if self.process is not None else None
                self.data.message = self.data.message or (
                    "the training process ended without a final status"
                    + (f" (exit code {code})" if code is not None else ""))
            self._ended = True
        elif self._final_seen:
            self._ended = True
        return events

    def _read_events(self) -> int:
        from algorithms import rundir

        events, self._offset = rundir.read_new_events(self.run_dir, self._offset)
        count = 0
        for event in events:
            with contextlib.suppress(KeyError, TypeError, ValueError):
                if self.data.status in ("starting", "compiling"):
                    self.data.status = "running"
                self.data.add_event(event)
                count += 1
        return count

    def _read_summary(self, force: bool = False) -> None:
        from algorithms import rundir

        path = self.run_dir / rundir.SUMMARY
        try:
            mtime = path.stat().st_mtime
        except OSError:
            return
        if mtime == self._summary_mtime and not force:
            return
        self._summary_mtime = mtime
        try:
            summary = rundir.read_summary(self.run_dir)
        except rundir.RunDirError:
            return  # torn or foreign: the next look, or the final status, tells
        if not summary:
            return
        self.pid = self.pid or int(summary.get("pid") or 0)
        status = summary.get("status")
        keep = self.data.status
        self.data.apply_summary(summary)
        if status == "running":
            # the worker's summary lags the controls this session wrote and the first update
            self.data.status = keep if keep in ("paused", "stopping", "starting") else "running"
            if keep == "starting" and self.data.updates:
                self.data.status = "running"
        else:
            self._final_seen = True
        if self.data.label and self.spec is None:
            self.data.title = self.data.label
        checkpoint = summary.get("checkpoint")
        if isinstance(checkpoint, dict) and checkpoint.get("request", 0) >= 1:
            step = int(checkpoint.get("step", 0))
            path = str(self.run_dir / "checkpoint.npz") if step else ""
            if self.saved is None or self.saved.get("request") != checkpoint.get("request"):
                self.saved = {"path": path, "step": step, "request": checkpoint.get("request")}

    def _read_frame(self) -> None:
        path = self.run_dir / LIVE_FRAME
        try:
            mtime = path.stat().st_mtime
            if mtime != self._frame_mtime:
                self._frame_mtime = mtime
                self.data.frame = path.read_text(encoding="utf-8")
        except OSError:
            pass

    def _summary_pid(self) -> int:
        self._read_summary(force=True)
        return self.pid

    def _process_alive(self) -> bool:
        if self.process is not None:
            return self.process.poll() is None
        from algorithms.rundir import process_alive

        pid = self.pid or self._summary_pid()
        return bool(pid) and process_alive(pid)

    def elapsed(self) -> float:
        return time.monotonic() - self.started_at


def parallel_runs() -> int:
    """How many training processes run at once: ``RL_TUTOR_PARALLEL``, else one per CPU."""
    return max(1, int(os.environ.get("RL_TUTOR_PARALLEL") or 0) or os.cpu_count() or 1)


def active_runs(root: Path | None = None) -> list[Path]:
    """The run directories under ``root`` whose status is "running" and whose process lives."""
    from algorithms import rundir

    out = []
    for summary in rundir.list_runs(root):
        if summary.get("status") == "running":
            out.append(Path(summary["run_dir"]))
    return out


def reward_threshold(env_id: str) -> float | None:
    """The return the env's goal asks for (``mini_envs.catalog``), drawn as the charts' goal line."""
    from mini_envs.catalog import ENVS

    info = ENVS.get(env_id)
    return info.reward_threshold if info else None
