"""One training run from the UI's side: its process, its controls, and what it has written.

A ``TrainingSession`` owns nothing but a run directory and, when it started the run, the
process. What the run has done is its ``RunFollower``'s ``history`` (``algorithms.rundir``): the
same summary, folded from the same events, that the trainer writes and ``tutor runs`` reads, with
the series the charts draw. ``attach`` follows a run some other window (or an earlier tutor)
started, so a run is never trained twice and is found again after the tutor quits.

Sessions are started and tended by the run queue (``tutor.runs.queue``).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from algorithms.rundir import RunFollower, RunHistory
from algorithms.rundir.control import LIVE_FRAME, read_control, write_control

if TYPE_CHECKING:
    from tutor.runs.spec import RunSpec

#: Statuses of a run that has not ended (as the UI says them).
LIVE_STATUSES = ("waiting", "starting", "running", "paused", "stopping", "compiling")


class TrainingSession:
    """One run being trained, followed through its run directory. Call ``poll()`` often; it never
    blocks. Either ``start()`` a new run from a ``RunSpec`` or ``attach(run_dir)`` to one."""

    def __init__(self, spec: RunSpec | None = None, run_dir: Path | str | None = None) -> None:
        if spec is None and run_dir is None:
            raise ValueError("a TrainingSession needs a RunSpec or a run directory")
        self.spec = spec
        self.run_dir = Path(spec.out if spec is not None else run_dir)
        if spec is not None:
            self.follower = RunFollower(self.run_dir, spec.algo, spec.env_id, spec.title())
            state = self.follower.history.state
            state.experiment, state.group = spec.experiment, spec.group
        else:
            self.follower = RunFollower(self.run_dir)
        self.frame = ""  # the latest live.txt: the env acting with the policy being trained
        self.process: subprocess.Popen | None = None
        self.pid = 0
        self.started_at = time.monotonic()
        self._frame_mtime = 0.0
        self._ended = False
        self._final_seen = False
        self.saved: dict[str, Any] | None = None  # the last checkpoint the worker wrote
        self._save_requests = 0

    @property
    def data(self) -> RunHistory:
        """What the run has done so far (the follower's history)."""
        return self.follower.history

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
        self.data.state.status = "starting"

    @classmethod
    def attach(cls, run_dir: Path | str) -> TrainingSession:
        """Follow a run that is (or was) training in another process: its series so far at once,
        then what it writes."""
        session = cls(run_dir=run_dir)
        session.poll()
        return session

    @property
    def running(self) -> bool:
        """Not ended: training, starting, paused, or waiting for a CPU."""
        return not self._ended

    @property
    def waiting(self) -> bool:
        """Queued for a free CPU: its process has not started yet."""
        return self.spec is not None and self.process is None and not self._ended

    @property
    def paused(self) -> bool:
        return bool(read_control(self.run_dir).get("pause")) and self.running

    def pause(self) -> None:
        if self.running and not self.waiting:
            write_control(self.run_dir, pause=True)
            self.data.state.status = "paused"

    def resume(self) -> None:
        if self.running and not self.waiting:
            write_control(self.run_dir, pause=False)
            self.data.state.status = "running"

    def stop(self) -> None:
        """Stop after the current update, as Ctrl-C does headless: the parameters and a final
        status are written. A run still waiting for a CPU is simply never started."""
        if self.waiting:
            self.drop()
            return
        if self.running:
            write_control(self.run_dir, stop=True, pause=False)
            self.data.state.status = "stopping"

    def drop(self) -> None:
        """A run waiting for a CPU that will never start: it leaves no run directory behind."""
        self._ended = True
        self.data.state.status = "not started"
        with contextlib.suppress(OSError):
            self.run_dir.rmdir()

    def save(self) -> None:
        """Ask for the latest parameters in ``checkpoint.npz`` (``saved`` is set once written)."""
        if self.running and not self.waiting:
            self._save_requests = int(read_control(self.run_dir).get("save", 0)) + 1
            write_control(self.run_dir, save=self._save_requests)

    def kill(self) -> None:
        """End the process now; nothing more is written (a reader sees "interrupted")."""
        import signal

        from algorithms.rundir import process_alive

        pid = self.pid or self._summary_pid()
        if pid and process_alive(pid, self.follower.summary.get("started")):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        if self.process is not None:
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(timeout=5)
        self.poll()

    # --- following the run directory ----------------------------------------------------------
    def poll(self) -> int:
        """Read what the worker wrote since the last call; returns how many events."""
        if self._ended or self.waiting:
            return 0
        keep = self.data.state.status
        events = self.follower.poll()
        self._after_summary(keep, events)
        self._read_frame()
        if not self._final_seen and not self._process_alive():
            # the process is gone: take its last words, then say how it ended
            more = self.follower.poll(force_summary=True)
            self._after_summary(keep, events + more)
            events += more
            if self.data.state.status in LIVE_STATUSES:
                code = self.process.returncode if self.process is not None else None
                self.data.state.status = "interrupted"
                self.data.state.message = self.data.state.message or (
                    "the training process ended without a final status"
                    + (f" (exit code {code})" if code is not None else ""))
            self._ended = True
        elif self._final_seen:
            self._ended = True
        return events

    def _after_summary(self, keep: str, events: int) -> None:
        """The status to show: a final one from summary.json stands; while the worker's summary
        says "running" it lags the controls this session wrote and the first update."""
        summary = self.follower.summary
        self.pid = self.pid or int(summary.get("pid") or 0)
        status = summary.get("status")
        state = self.data.state
        if status is None or status == "running":
            if keep in ("paused", "stopping"):
                state.status = keep
            elif keep == "starting" and not (events or state.updates):
                state.status = "starting"  # loading JAX and compiling: nothing written yet
            else:
                state.status = "running"
        else:
            self._final_seen = True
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
                self.frame = path.read_text(encoding="utf-8")
        except OSError:
            pass

    def _summary_pid(self) -> int:
        self.follower.read_summary(force=True)
        return self.pid or int(self.follower.summary.get("pid") or 0)

    def _process_alive(self) -> bool:
        if self.process is not None:
            return self.process.poll() is None
        from algorithms.rundir import process_alive

        pid = self.pid or self._summary_pid()
        return bool(pid) and process_alive(pid, self.follower.summary.get("started"))

    def elapsed(self) -> float:
        return time.monotonic() - self.started_at
