"""An experiment's batch: every run one start of a chapter's experiment planned, recorded beside
the runs (``<runs root>/<experiment>.experiment.json``), so an experiment left half done (the
tutor quit with `l` while some runs still waited for a CPU) is found again on the next launch:
its finished and running runs re-attached, and the ones that never started offered, instead of a
fresh batch.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tutor.runs.spec import RunSpec

SUFFIX = ".experiment.json"


def path_of(name: str, root: Path | None = None) -> Path:
    from algorithms.rundir import runs_root

    return (runs_root() if root is None else Path(root)) / f"{name}{SUFFIX}"


@dataclass(frozen=True)
class Batch:
    """The runs of one start of experiment ``name``, in order: each its run directory and the
    spec it was started (or queued) with."""

    name: str
    runs: tuple[tuple[str, dict[str, Any]], ...]

    def _status(self, run_dir: str) -> str:
        from algorithms import rundir

        if not rundir.is_run_dir(Path(run_dir)):
            return "pending"  # never started: its directory is gone or empty
        try:
            return str(rundir.read_summary(Path(run_dir)).get("status", "running"))
        except rundir.RunDirError:
            return "broken"

    def started(self) -> list[Path]:
        """The runs that started (whatever their status now), in order."""
        return [Path(d) for d, _ in self.runs if self._status(d) != "pending"]

    def pending(self) -> list[str]:
        """The run directories of the runs that never started."""
        return [d for d, _ in self.runs if self._status(d) == "pending"]

    def pending_specs(self) -> list[RunSpec]:
        """Specs to start the runs that never started, into the directories planned for them."""
        todo = set(self.pending())
        return [RunSpec.from_json(json.dumps(spec)) for d, spec in self.runs if d in todo]

    def complete(self) -> bool:
        """Every run started and none is still training: the experiment has its last word."""
        return all(self._status(d) not in ("pending", "running") for d, _ in self.runs)

    def order(self, sessions: Iterable[Any]) -> list[Any]:
        """``sessions`` (anything with a ``run_dir``) in the batch's order."""
        place = {str(Path(d)): i for i, (d, _) in enumerate(self.runs)}
        return sorted(sessions, key=lambda s: place.get(str(Path(s.run_dir)), len(place)))


def save(name: str, sessions: Iterable[Any], root: Path | None = None) -> Path:
    """Record the batch of ``sessions`` (each with a ``spec`` and a ``run_dir``), atomically."""
    from algorithms.rundir import write_json_atomic

    runs = [{"run_dir": str(s.run_dir), "spec": json.loads(s.spec.to_json())}
            for s in sessions if s.spec is not None]
    path = path_of(name, root)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, {"experiment": name, "runs": runs})
    return path


def load(name: str, root: Path | None = None) -> Batch | None:
    """The last recorded batch of experiment ``name`` (None if there is none, or it is not one
    this tutor can read)."""
    try:
        data = json.loads(path_of(name, root).read_text(encoding="utf-8"))
        runs = tuple((str(r["run_dir"]), dict(r["spec"])) for r in data["runs"])
        for _, spec in runs:
            RunSpec.from_json(json.dumps(spec))  # a spec that no longer parses: not ours
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    return Batch(name, runs)
