"""The run directory: what a training run leaves on disk, written and read by this module alone.

A run directory holds:

* ``config.json``: ``{"algo", "env_id", "config": {knob: value}}``, written once at the start;
* ``metrics.jsonl``: one event per line (``interface.event_to_json``), appended and flushed as it
  comes, so an interrupted run keeps everything up to its last event;
* ``summary.json``: status, counts, recent, best and final-evaluation returns, rewritten as the
  run goes (``RunState``);
* ``params.npz``: the final parameters (flat names, ``common.params_io``);
* ``best.npz``: the parameters of the best periodic evaluation so far (when the run evaluates);
* ``checkpoint.npz``: parameters saved on request from the Train screen;
* ``probes.jsonl``: one probe per line, ``{"update", "step", "wall_time", ...the algorithm's
  per-sample numbers}`` (``tutor inspect`` shows them as the chapter's table), written as the run
  goes; at most ``MAX_PROBES`` lines, spread evenly over the run (when the file is full, every
  other line is dropped and later probes are kept half as often).

Files that are rewritten go through a temp file and ``os.replace``, so a reader never sees half
of one. The trainer writes through ``RunWriter``; ``tutor runs``, ``tutor eval``, the benches and
the TUI read through ``load_run`` and ``list_runs``, which answer a broken file with a
``RunDirError`` naming the run and the file instead of a traceback.

Standard library only at import (numpy loads when parameters are read or written).
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

CONFIG = "config.json"
METRICS = "metrics.jsonl"
SUMMARY = "summary.json"
PARAMS = "params.npz"
BEST = "best.npz"
CHECKPOINT = "checkpoint.npz"
PROBES = "probes.jsonl"
MAX_PROBES = 100

#: Statuses a run can end with; "running" while it trains, "interrupted" when a reader finds a
#: "running" run whose process is gone (killed, or the machine went down).
FINAL_STATUSES = ("budget", "stopped", "nan", "error")
RECENT_EPISODES = 10


class RunDirError(ValueError):
    """A run directory, or one of its files, cannot be used; the message names which and why."""

    def __init__(self, where: str, problem: str) -> None:
        self.where = where
        self.problem = problem
        super().__init__(f"{where}: {problem}")


# --- where runs live ------------------------------------------------------------------------------
def runs_root() -> Path:
    """Where runs go by default (``RL_TUTOR_RUNS`` overrides)."""
    import platformdirs

    env = os.environ.get("RL_TUTOR_RUNS")
    return Path(env) if env else Path(platformdirs.user_data_dir("rl-tutor")) / "runs"


def runs_root_name() -> str:
    """What an error about the default runs folder names: the variable that set it, if one did."""
    return "RL_TUTOR_RUNS" if os.environ.get("RL_TUTOR_RUNS") else "the runs folder"


def new_run_dir(algo: str, env_id: str = "", root: Path | None = None) -> Path:
    """A new, empty directory under ``root``, named ``<algo>-<YYMMDD>-<HHMMSS>`` in UTC (-2, -3
    if taken): short enough to type and to show whole at 80 columns; the env and the knobs are in
    the run's label."""
    root = runs_root() if root is None else root
    root.mkdir(parents=True, exist_ok=True)
    base = f"{algo}-{datetime.now(UTC).strftime('%y%m%d-%H%M%S')}"
    n = 1
    while True:
        path = root / (base if n == 1 else f"{base}-{n}")
        try:
            path.mkdir()  # made here, so two runs started in the same second get two names
            return path
        except FileExistsError:
            n += 1


#: Knobs a label leaves out: the budget and the evaluation cadence say nothing about the method.
_UNLABELLED = ("total_steps", "seed", "eval_every", "eval_episodes")


def run_label(algo: str, env_id: str, config: Any) -> str:
    """A short name a person can read, from what differs: the algorithm, the env when it is not
    the family's usual one, every knob changed from its default (by its symbol where it has one),
    and the seed. E.g. ``ppo ε=0.1 s0``, ``sac autotune_alpha=off s1``, ``td3 Reacher γ=0.95 s2``."""

    from algorithms.config import describe_fields
    from algorithms.interface import family_of

    parts = [algo]
    usual = "mini_envs/CartPole-v0" if family_of(algo) == "on-policy" else \
        "mini_envs/CartPoleContinuous-v0"
    if env_id and env_id != usual:
        parts.append(re.sub(r"-v\d+$", "", env_id.split("/")[-1]))
    for field in describe_fields(type(config)):
        value = getattr(config, field.name)
        if field.name in _UNLABELLED or value == field.default:
            continue
        name = field.knob.symbol or field.name
        if isinstance(value, bool):
            parts.append(f"{name}={'on' if value else 'off'}")
        elif isinstance(value, float):
            parts.append(f"{name}={value:g}")
        elif isinstance(value, tuple):
            parts.append(f"{name}={','.join(str(v) for v in value)}")
        else:
            parts.append(f"{name}={value}")
    parts.append(f"s{config.seed}")
    return " ".join(parts)


def check_new_run_dir(path: Path) -> None:
    """Raise RunDirError unless a run can be written to ``path`` (a new or empty directory whose
    parents can be made)."""
    if path.exists() and not path.is_dir():
        raise RunDirError(str(path), "exists and is not a directory")
    if (path / CONFIG).exists():
        raise RunDirError(str(path), "already holds a run; choose another directory")
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise RunDirError(str(path), f"{parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise RunDirError(str(path), f"{parent} is not writable")


# --- writing --------------------------------------------------------------------------------------
def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temp file in the same directory and ``os.replace``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json_atomic(path: Path, data: Any) -> None:
    write_atomic(path, (json.dumps(data, indent=2, default=_json_default) + "\n").encode())


def _json_default(value: Any) -> Any:
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def save_params(path: Path, params: dict[str, Any]) -> None:
    """Flat parameters as an ``.npz``, written atomically."""
    import io

    import numpy as np

    buffer = io.BytesIO()
    np.savez(buffer, **{k: np.asarray(v) for k, v in params.items()})
    write_atomic(path, buffer.getvalue())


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
    best_eval: dict[str, Any] | None = None  # {"step", "mean_return"} of the params in best.npz
    eval: dict[str, Any] | None = None  # final deterministic evaluation
    started: str = ""
    finished: str = ""
    pid: int = 0  # the training process, so a reader can tell a dead "running" run
    checkpoint: dict[str, Any] | None = None  # {"step", "request"} of the last checkpoint.npz


class RunWriter:
    """Appends events to metrics.jsonl and keeps summary.json up to date."""

    def __init__(self, run_dir: Path, algo: str, env_id: str, config: Any, label: str = "",
                 experiment: str = "", group: str = "") -> None:
        from algorithms.config import config_to_dict

        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        write_json_atomic(self.run_dir / CONFIG,
                          {"algo": algo, "env_id": env_id, "config": config_to_dict(config)})
        self.state = RunState(algo=algo, env_id=env_id, run_dir=str(self.run_dir),
                              label=label or run_label(algo, env_id, config),
                              experiment=experiment, group=group,
                              started=datetime.now(UTC).isoformat(timespec="seconds"),
                              pid=os.getpid())
        self.returns: list[float] = []
        self.lengths: list[int] = []
        self.metrics_file = open(self.run_dir / METRICS, "a", encoding="utf-8")  # noqa: SIM115
        self.probes_kept = 0
        self.probes_seen = 0
        self.probe_stride = 1  # keep one probe in this many (doubles each time the file fills)
        self._last_summary = 0.0
        self.write_summary()

    def record(self, event: Any) -> None:
        from algorithms import interface

        self.metrics_file.write(json.dumps(interface.event_to_json(event)) + "\n")
        self.metrics_file.flush()
        state = self.state
        state.steps = max(state.steps, event.step)
        state.wall_time = event.wall_time
        if event.kind == "episode":
            state.episodes += 1
            self.returns.append(event.episode_return)
            self.lengths.append(event.length)
            recent = self.returns[-RECENT_EPISODES:]
            state.recent_return = sum(recent) / len(recent)
            lengths = self.lengths[-RECENT_EPISODES:]
            state.recent_length = sum(lengths) / len(lengths)
            if len(self.returns) >= RECENT_EPISODES and (
                state.best_recent_return is None or state.recent_return > state.best_recent_return
            ):
                state.best_recent_return = state.recent_return
        elif event.kind == "update":
            state.updates = event.update
            state.last_metrics = dict(event.metrics)
            if "eval_return" in event.metrics and event.params is not None:
                self.offer_best(event.params, event.step, event.metrics["eval_return"])
            if getattr(event, "probe", None) is not None:
                self.record_probe(event)
            if time.monotonic() - self._last_summary > 1.0:
                self.write_summary()

    def record_probe(self, event: Any) -> None:
        """Append the event's probe to probes.jsonl, keeping the file within MAX_PROBES lines."""
        self.probes_seen += 1
        if (self.probes_seen - 1) % self.probe_stride:
            return
        line = {"update": event.update, "step": event.step, "wall_time": event.wall_time,
                **event.probe}
        path = self.run_dir / PROBES
        with open(path, "a", encoding="utf-8") as f:
            f.write(json.dumps(line) + "\n")
        self.probes_kept += 1
        if self.probes_kept >= MAX_PROBES:
            kept = path.read_text(encoding="utf-8").splitlines()[::2]
            write_atomic(path, ("\n".join(kept) + "\n").encode("utf-8"))
            self.probes_kept = len(kept)
            self.probe_stride *= 2

    def offer_best(self, params: dict[str, Any], step: int, mean_return: float) -> None:
        """Keep ``params`` as best.npz if their evaluation beats every earlier one."""
        best = self.state.best_eval
        if best is None or mean_return > best["mean_return"]:
            save_params(self.run_dir / BEST, params)
            self.state.best_eval = {"step": step, "mean_return": mean_return}

    def write_summary(self) -> None:
        self._last_summary = time.monotonic()
        write_json_atomic(self.run_dir / SUMMARY, dataclasses.asdict(self.state))

    def close(self, status: str, message: str = "") -> None:
        """The final status and its one-line reason; metrics.jsonl is closed whatever happens."""
        self.state.status = status
        self.state.message = " ".join(message.split())
        self.state.finished = datetime.now(UTC).isoformat(timespec="seconds")
        try:
            self.write_summary()
        finally:
            self.metrics_file.close()


# --- reading --------------------------------------------------------------------------------------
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


def is_run_dir(path: Path) -> bool:
    try:
        return (path / CONFIG).is_file()
    except OSError:
        return False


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
    if summary.get("status") == "running" and not process_alive(summary.get("pid")):
        summary["status"] = "interrupted"
        summary["message"] = summary.get("message") or "the training process ended without a final status"
    return summary


def process_alive(pid: Any) -> bool:
    """Whether the process ``pid`` lives (True when the pid is unknown: a run written before runs
    recorded their process may be running)."""
    if not isinstance(pid, int) or pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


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


def parse_seeds(text: str, most: int = 16) -> list[int]:
    """``--seeds`` text as a list of seeds: ``0-4``, ``0,2,5`` or a mix (RunDirError naming
    ``--seeds`` otherwise: whole numbers ≥ 0, each once, at most ``most``)."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        low, dash, high = part.partition("-")
        try:
            if not part.isascii() or not low.strip().isdigit() or (dash and not high.strip().isdigit()):
                raise ValueError
            first, last = int(low), int(high) if dash else int(low)
        except ValueError:
            raise RunDirError("--seeds", f"write seeds as 0-4 or 0,2,5 (got {text!r})") from None
        if last < first:
            raise RunDirError("--seeds", f"a range goes up: {part!r}")
        if last - first >= most:
            raise RunDirError("--seeds", f"at most {most} seeds at once (got {text!r})")
        seeds += range(first, last + 1)
    if len(set(seeds)) != len(seeds):
        raise RunDirError("--seeds", f"each seed once (got {text!r})")
    if not 1 <= len(seeds) <= most:
        raise RunDirError("--seeds", f"1 to {most} seeds (got {len(seeds)})")
    return seeds


def goal_step(events: list[dict[str, Any]], threshold: float, metric: str = "eval_return"
              ) -> int | None:
    """The step of the first update whose evaluation reached ``threshold`` (None if none did)."""
    for event in events:
        if event.get("kind") == "update":
            value = event.get("metrics", {}).get(metric)
            if isinstance(value, int | float) and value >= threshold:
                return int(event["step"])
    return None


def write_group_summary(root: Path, group: str, run_dirs: list[Path], threshold: float | None,
                        metric: str = "eval_return") -> dict[str, Any]:
    """``<group>.group.json`` beside the runs: each seed's run, final status and the step its
    evaluation first reached the goal, and how many seeds reached it."""
    runs = []
    for path in run_dirs:
        try:
            summary = read_summary(path)
        except RunDirError as exc:
            summary = {"status": "broken", "message": str(exc)}
        reached = goal_step(read_events(path), threshold, metric) if threshold is not None else None
        runs.append({"run": path.name, "label": summary.get("label", ""),
                     "status": summary.get("status", ""), "steps": summary.get("steps", 0),
                     "eval": (summary.get("eval") or {}).get("mean_return")
                     if isinstance(summary.get("eval"), dict) else None,
                     "goal_step": reached})
    reached = sorted(r["goal_step"] for r in runs if r["goal_step"] is not None)
    data = {"group": group, "runs": runs, "goal": threshold, "metric": metric,
            "reached": len(reached), "of": len(runs),
            "median_goal_step": reached[len(reached) // 2] if reached else None}
    write_json_atomic(Path(root) / f"{group}.group.json", data)
    return data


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
