"""The one run queue: every run the tutor starts waits here for a CPU, then trains in its own
process, at most one per CPU at a time.

The TUI (the Train screen, a chapter's experiment, the Train form), `tutor train --seeds` and
`tutor lab train` all submit their RunSpecs here and call ``tend`` every fraction of a second:
it notices the runs that ended and starts the ones waiting as CPUs free up. Runs started by an
earlier tutor are ``attach``-ed, so a run is followed once, wherever it is shown.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from tutor.runs.session import TrainingSession

if TYPE_CHECKING:
    from tutor.runs.spec import RunSpec


def parallel_runs() -> int:
    """How many training processes run at once: ``RL_TUTOR_PARALLEL``, else one per CPU."""
    return max(1, int(os.environ.get("RL_TUTOR_PARALLEL") or 0) or os.cpu_count() or 1)


class RunQueue:
    """Sessions by run directory, in the order they came: submitted (waiting, then started) or
    attached. ``held`` keeps waiting runs waiting (the quit dialog counts them)."""

    def __init__(self, parallel: int | None = None) -> None:
        self.parallel = parallel or parallel_runs()
        self.sessions: dict[str, TrainingSession] = {}
        self.held = False
        #: a run this says to wait for stays queued: the background compile of its own programs
        #: is about to finish, and it will load them instead of compiling them again
        self.wait_for: Callable[[TrainingSession], bool] = lambda session: False

    def submit(self, specs: Iterable[RunSpec]) -> list[TrainingSession]:
        """Queue one run per spec, in order, and start as many as there are free CPUs."""
        added = []
        for spec in specs:
            session = TrainingSession(spec)
            session.data.state.status = "waiting"
            self.sessions[str(session.run_dir)] = session
            added.append(session)
        self.start_waiting()
        return added

    def attach(self, run_dir: Path | str) -> TrainingSession:
        """The session following ``run_dir``: the queue's own, or a new one attached to it."""
        key = str(run_dir)
        if key not in self.sessions:
            self.sessions[key] = TrainingSession.attach(run_dir)
        return self.sessions[key]

    def get(self, run_dir: Path | str) -> TrainingSession | None:
        return self.sessions.get(str(run_dir))

    # --- what there is ------------------------------------------------------------------------
    def training(self) -> list[TrainingSession]:
        """Runs with a live process (started here or attached)."""
        return [s for s in self.sessions.values() if s.running and not s.waiting]

    def waiting(self) -> list[TrainingSession]:
        return [s for s in self.sessions.values() if s.waiting]

    def live(self) -> list[TrainingSession]:
        """Every run that has not ended: training or waiting."""
        return [s for s in self.sessions.values() if s.running]

    def busy(self) -> int:
        """CPUs taken: runs this queue started whose process has not ended. (An attached run
        trains on too, but its CPU was counted by the tutor that started it.)"""
        return sum(1 for s in self.sessions.values()
                   if s.running and s.process is not None)

    # --- keeping it moving ----------------------------------------------------------------------
    def start_waiting(self) -> list[TrainingSession]:
        """Start waiting runs, oldest first, while CPUs are free; returns those started."""
        started = []
        if self.held:
            return started
        free = self.parallel - self.busy()
        for session in self.waiting():
            if free <= 0:
                break
            if self.wait_for(session):
                continue
            session.start()
            started.append(session)
            free -= 1
        return started

    def tend(self) -> list[TrainingSession]:
        """Read every live run's new output, then start waiting runs on the CPUs that freed up.
        Never blocks; returns the runs started."""
        for session in self.training():
            session.poll()
        return self.start_waiting()

    def drop_waiting(self) -> list[TrainingSession]:
        """The waiting runs never start: they leave no run directory. Returns them."""
        dropped = self.waiting()
        for session in dropped:
            session.drop()
        return dropped

    def stop(self, sessions: Iterable[TrainingSession] | None = None) -> None:
        """Stop these runs (default: all) after their current update; waiting ones never start."""
        for session in list(self.live() if sessions is None else sessions):
            session.stop()

    def kill(self, sessions: Iterable[TrainingSession] | None = None) -> None:
        """End these runs' processes now (default: all); waiting ones never start."""
        for session in list(self.live() if sessions is None else sessions):
            if session.waiting:
                session.drop()
            else:
                session.kill()
