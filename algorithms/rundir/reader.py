"""The one reader of run directories: a run loaded back, listed, or followed as it is written.

A broken file is answered with a ``RunDirError`` naming the run and the file, never a traceback."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import Any

from algorithms.rundir.layout import (
    BEST,
    CHECKPOINT,
    CONFIG,
    METRICS,
    PARAMS,
    PROBES,
    SUMMARY,
    RunDirError,
    is_run_dir,
    runs_root,
)


@dataclasses.dataclass
class LoadedRun:
    """A run read back: its algorithm, env, Config and summary (parameters on demand)."""

    run_dir: Path
    algo: str
    env_id: str
    config: Any
    summary: dict[str, Any]

    @property
    def name(self) -> str:
        return self.run_dir.name

    def has_params(self, which: str = "final") -> bool:
        return (self.run_dir / _params_file(which)).is_file()

    def params(self, which: str = "final") -> dict[str, Any]:
        """The flat parameters of ``params.npz`` ("final"), ``best.npz`` ("best") or
        ``checkpoint.npz`` ("checkpoint")."""
        import zipfile

        import numpy as np

        path = self.run_dir / _params_file(which)
        where = f"{self.run_dir}/{path.name}"
        if not path.is_file():
            hint = {"final": "the run saved no final parameters",
                    "best": "the run kept no best parameters (no periodic evaluation ran)",
                    "checkpoint": "no checkpoint was saved"}[which]
            raise RunDirError(where, f"missing ({hint})")
        if not zipfile.is_zipfile(path):
            raise RunDirError(where, "unreadable: not an .npz archive (cut short, empty, or "
                              "another kind of file)")
        try:
            with np.load(path, allow_pickle=False) as data:
                params = {k: data[k] for k in data.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
            raise RunDirError(where, f"unreadable ({type(exc).__name__}: {exc})") from None
        if not params:
            raise RunDirError(where, "holds no arrays")
        return params

    def policy(self, which: str = "final"):
        """The deterministic policy of the saved parameters (RunDirError if they do not fit)."""
        from algorithms.interface import load_algorithm

        params = self.params(which)
        try:
            return load_algorithm(self.algo).make_policy(params, self.env_id, self.config)
        except (KeyError, ValueError, TypeError, IndexError) as exc:
            raise RunDirError(f"{self.run_dir}/{_params_file(which)}",
                              f"does not fit {self.algo} on {self.env_id} "
                              f"({type(exc).__name__}: {exc})") from None

    def events(self) -> list[dict[str, Any]]:
        return read_events(self.run_dir)


def _params_file(which: str) -> str:
    try:
        return {"final": PARAMS, "best": BEST, "checkpoint": CHECKPOINT}[which]
    except KeyError:
        raise RunDirError("--params", f"must be final, best or checkpoint, not {which!r}") from None


def resolve_run(name: str, root: Path | None = None) -> Path:
    """A run directory from a path, a name under the runs root, or a unique prefix of one."""
    if not name:
        raise RunDirError("RUN", "is empty; give a run name or directory")
    path = Path(name).expanduser()
    if is_run_dir(path):
        return path
    root = runs_root() if root is None else root
    if not path.is_absolute() and "/" not in name and root.is_dir():
        if is_run_dir(root / name):
            return root / name
        matches = sorted(p for p in root.iterdir() if p.name.startswith(name) and is_run_dir(p))
        if not matches:
            matches = [p for p in sorted(root.iterdir()) if is_run_dir(p) and _label_of(p) == name]
        if len(matches) == 1:
            return matches[0]
        if len(matches) > 1:
            shown = ", ".join(p.name for p in matches[:3]) + (", ..." if len(matches) > 3 else "")
            raise RunDirError("RUN", f"{name!r} matches {len(matches)} runs ({shown}); give more "
                              "of the name")
    if path.exists():
        raise RunDirError("RUN", f"{name} is not a run directory (it has no {CONFIG})")
    raise RunDirError("RUN", f"no run {name!r} (neither a run directory nor a run name, prefix "
                      f"or label under {root})")


def _label_of(run_dir: Path) -> str:
    try:
        return str(read_summary(run_dir).get("label", ""))
    except RunDirError:
        return ""


def _read_json(path: Path, where: str) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RunDirError(where, "missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RunDirError(where, f"unreadable ({type(exc).__name__}: {exc})") from None


def read_summary(run_dir: Path) -> dict[str, Any]:
    """summary.json as a dict ({} if there is none yet), with a dead "running" run shown as
    "interrupted" (RunDirError if the file is not a JSON object)."""
    path = run_dir / SUMMARY
    if not path.exists():
        return {}
    summary = _read_json(path, f"{run_dir}/{SUMMARY}")
    if not isinstance(summary, dict):
        raise RunDirError(f"{run_dir}/{SUMMARY}", f"is {type(summary).__name__}, not an object")
    for key, kind in (("steps", int), ("updates", int), ("episodes", int), ("wall_time", float)):
        value = summary.get(key, 0)
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise RunDirError(f"{run_dir}/{SUMMARY}", f"{key!r} is {value!r}, not a number")
        summary[key] = kind(value)
    if summary.get("status") == "running" and not process_alive(summary.get("pid"),
                                                                summary.get("started")):
        summary["status"] = "interrupted"
        summary["message"] = summary.get("message") or "the training process ended without a final status"
    return summary


#: Seconds a process may seem to have begun after its run's ``started`` and still be the run's:
#: ``started`` is written to the second after the process began, the boot time to the second.
STARTED_SLACK = 2.0


def process_alive(pid: Any, started: Any = None) -> bool:
    """Whether the run's process ``pid`` lives (True when the pid is unknown: a run written before
    runs recorded their process may be running). With ``started`` (summary.json's ISO time), a
    process of that pid that began after the run did is another one, the pid reused (after a
    reboot, say), so the run's is gone; where the start cannot be read (no ``/proc``) the pid alone
    decides."""
    if not isinstance(pid, int) or pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # someone else's process: it may still be a reused pid
    began, run_began = process_start(pid), _timestamp(started)
    return began is None or run_began is None or began <= run_began + STARTED_SLACK


def process_start(pid: int) -> float | None:
    """When process ``pid`` began, in seconds since the epoch (Linux ``/proc``; None elsewhere)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        ticks = int(fields[19])  # field 22, starttime: clock ticks after boot
        with open("/proc/stat", encoding="ascii") as stat:
            boot = next(int(line.split()[1]) for line in stat if line.startswith("btime"))
        return boot + ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, StopIteration):
        return None


def _timestamp(text: Any) -> float | None:
    from datetime import datetime

    try:
        return datetime.fromisoformat(str(text)).timestamp() if text else None
    except ValueError:
        return None


def load_run(name: str | Path, root: Path | None = None) -> LoadedRun:
    """Read a run's config.json and summary.json (RunDirError naming the file if either is bad)."""
    from algorithms.config import ConfigError, config_from_dict
    from algorithms.interface import ALGORITHMS

    run_dir = resolve_run(str(name), root)
    where = f"{run_dir}/{CONFIG}"
    data = _read_json(run_dir / CONFIG, where)
    if not isinstance(data, dict):
        raise RunDirError(where, f"is {type(data).__name__}, not an object")
    algo, env_id = data.get("algo"), data.get("env_id")
    if not isinstance(algo, str) or algo not in ALGORITHMS:
        raise RunDirError(where, f"names no known algorithm ({algo!r})")
    if not isinstance(env_id, str) or not env_id:
        raise RunDirError(where, f"names no env ({env_id!r})")
    try:
        config = config_from_dict(algo, data.get("config"))
    except ConfigError as exc:
        raise RunDirError(where, f"its config is not valid: {exc}") from None
    return LoadedRun(run_dir, algo, env_id, config, read_summary(run_dir))


def _parse_jsonl(text: str, keep) -> list[dict[str, Any]]:
    """The JSON objects among ``text``'s lines that ``keep`` accepts; a line that is not one (torn
    by a kill, bytes that were not UTF-8) is skipped."""
    out = []
    for line in text.splitlines():
        try:
            item = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(item, dict) and keep(item):
            out.append(item)
    return out


def _read_jsonl(path: Path, keep) -> list[dict[str, Any]]:
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return []
    return _parse_jsonl(text, keep)


def _is_event(event: dict[str, Any]) -> bool:
    return isinstance(event.get("kind"), str)


def read_events(run_dir: Path) -> list[dict[str, Any]]:
    """The events of metrics.jsonl, oldest first."""
    return _read_jsonl(Path(run_dir) / METRICS, _is_event)


def read_new_events(run_dir: Path, offset: int) -> tuple[list[dict[str, Any]], int]:
    """The events of metrics.jsonl written after byte ``offset``, and the offset to read from
    next time: a live view's way to follow a run. A line still being written (no newline yet)
    waits for the next read; the lines are judged as ``read_events`` judges them."""
    try:
        with open(Path(run_dir) / METRICS, "rb") as f:
            f.seek(offset)
            chunk = f.read()
    except OSError:
        return [], offset
    end = chunk.rfind(b"\n")
    if end < 0:
        return [], offset
    text = chunk[:end].decode("utf-8", errors="replace")
    return _parse_jsonl(text, _is_event), offset + end + 1


def read_probes(run_dir: Path) -> list[dict[str, Any]]:
    """The probes of probes.jsonl, oldest first."""
    return _read_jsonl(Path(run_dir) / PROBES, lambda p: isinstance(p.get("update"), int))


def list_runs(root: Path | None = None) -> list[dict[str, Any]]:
    """Every run under ``root``, newest first: its summary with ``name`` and ``run_dir`` added, or,
    for a run whose files are broken, ``{"name", "run_dir", "status": "broken", "message"}``."""
    root = runs_root() if root is None else root
    if not root.exists():
        return []
    if not root.is_dir():
        raise RunDirError(str(root), "is not a directory")
    runs = []
    for path in root.iterdir():
        if not is_run_dir(path):
            continue
        try:
            loaded = load_run(path)
            summary = dict(loaded.summary)
            summary.setdefault("algo", loaded.algo)
            summary.setdefault("env_id", loaded.env_id)
        except RunDirError as exc:
            summary = {"status": "broken", "message": str(exc), "started": ""}
        summary["run_dir"] = str(path)
        summary["name"] = path.name
        runs.append(summary)
    return sorted(runs, key=lambda s: str(s.get("started", "")), reverse=True)


class RunFollower:
    """Follows a run directory as it is written, never blocking: each ``poll`` folds the events
    metrics.jsonl gained since the last one into ``history`` (``RunHistory``), then takes what a
    changed summary.json says. Used on a finished run it reads it once (``read_history``).

    ``algo``, ``env_id`` and ``label`` stand in for config.json and summary.json while the run's
    process has not written them yet (a run that is starting)."""

    def __init__(self, run_dir: Path | str, algo: str = "", env_id: str = "",
                 label: str = "") -> None:
        from algorithms.rundir.history import RunHistory, RunState

        self.run_dir = Path(run_dir)
        if not env_id:
            algo, env_id = self._config_names(algo)
        self.history = RunHistory(RunState(algo=algo, env_id=env_id, run_dir=str(self.run_dir),
                                           label=label, status="starting"))
        self.summary: dict[str, Any] = {}  # the last summary.json read ({} if none or broken)
        self.summary_error = ""  # why summary.json could not be read, if it could not
        self._offset = 0  # bytes of metrics.jsonl already read
        self._summary_mtime: float | None = None

    def _config_names(self, algo: str) -> tuple[str, str]:
        try:
            data = json.loads((self.run_dir / CONFIG).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return algo, ""
        if not isinstance(data, dict):
            return algo, ""
        names = [data.get("algo"), data.get("env_id")]
        return tuple(n if isinstance(n, str) else "" for n in names)  # type: ignore[return-value]

    def poll(self, force_summary: bool = False) -> int:
        """Read what was written since the last call; returns how many events."""
        events, self._offset = read_new_events(self.run_dir, self._offset)
        count = 0
        for event in events:
            try:
                self.history.add(event)
            except (KeyError, TypeError, ValueError):
                continue  # an event with missing or odd fields: keep the rest
            count += 1
        self.read_summary(force_summary)
        return count

    def read_summary(self, force: bool = False) -> bool:
        """Take summary.json if it changed (or ``force``); True if it was read."""
        path = self.run_dir / SUMMARY
        try:
            mtime = path.stat().st_mtime
        except OSError:
            return False
        if mtime == self._summary_mtime and not force:
            return False
        self._summary_mtime = mtime
        try:
            summary = read_summary(self.run_dir)
        except RunDirError as exc:
            self.summary_error = str(exc)
            return False  # torn or foreign: the next look, or the final status, tells
        self.summary_error = ""
        if summary:
            self.summary = summary
            self.history.apply_summary(summary)
        return bool(summary)


def read_history(run_dir: Path | str, title: str | None = None):
    """A finished (or interrupted, or broken) run's ``RunHistory`` from its files: the events,
    then summary.json; a broken summary reads as status "broken" with the reason."""
    follower = RunFollower(run_dir)
    follower.poll(force_summary=True)
    history = follower.history
    if follower.summary_error:
        history.state.status, history.state.message = "broken", follower.summary_error
    if title is not None:
        history.title = title
    return history
