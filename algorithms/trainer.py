"""Run any algorithm of ``interface.ALGORITHMS`` into a run directory, and read runs back.

A run directory holds:

* ``config.json``: ``{"algo", "env_id", "config": {field: value}}``, written once at the start;
* ``metrics.jsonl``: one event per line (``interface.event_to_json``), appended and flushed as it
  comes, so an interrupted run keeps everything up to its last event;
* ``params.npz``: the final parameters (flat names, see ``common.params_io``);
* ``summary.json``: status, counts, recent and final-evaluation returns; rewritten as the run goes.

Files that are rewritten go through a temp file and ``os.replace``, so a reader never sees half
of one. The CLI (``tutor train``), the benches and later the TUI all go through ``train_run``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import re
import signal
import tempfile
import threading
import time
import types
import typing
from collections.abc import Callable, Iterable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from algorithms import interface
from algorithms.interface import EpisodeEvent, Event, Finished, StopTraining, UpdateEvent

#: Evaluation episodes of a run are seeded config.seed + EVAL_SEED_OFFSET + i (as during training).
EVAL_SEED_OFFSET = 10_000
RECENT_EPISODES = 10


class TrainerError(ValueError):
    """Bad input (algorithm, env, config key or value); ``option`` names what was wrong."""

    def __init__(self, option: str, rule: str) -> None:
        self.option = option
        self.rule = rule
        super().__init__(f"{option}: {rule}")


# --- set-up -----------------------------------------------------------------------------------------
def enable_compilation_cache(path: str | os.PathLike | None = None) -> Path:
    """Turn on JAX's persistent compilation cache (default ``user_cache_dir("rl-tutor")/jax``;
    ``RL_TUTOR_JAX_CACHE`` overrides) and, in its ``executables/`` folder, the on-policy updates'
    executable cache (``common.aot``). Call before the first jit; later calls are harmless."""
    import jax
    import platformdirs

    if path is None:
        path = os.environ.get("RL_TUTOR_JAX_CACHE") or Path(
            platformdirs.user_cache_dir("rl-tutor")
        ) / "jax"
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(path))
    # our jits are small and compile in well under a second: cache them all
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    # the on-policy updates' executables themselves, so a warm start skips tracing (common.aot)
    from algorithms.common import aot

    aot.set_directory(path / "executables")
    return path


def load_module(algo: str) -> types.ModuleType:
    if algo not in interface.ALGORITHMS:
        raise TrainerError("ALGO", f"unknown algorithm {algo!r}; choose from {', '.join(interface.ALGORITHMS)}")
    try:
        return interface.load_algorithm(algo)
    except ModuleNotFoundError as exc:
        if exc.name == interface.ALGORITHMS[algo]:
            raise TrainerError("ALGO", f"algorithm {algo!r} is not available yet") from exc
        raise


def parse_value(text: str, annotation: Any, name: str) -> Any:
    """Text from ``--set name=text`` (or a JSON value) as the field's type."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (types.UnionType, typing.Union):
        if type(None) in args and (text is None or str(text).strip().lower() in ("none", "null")):
            return None
        inner = [a for a in args if a is not type(None)]
        return parse_value(text, inner[0], name)
    if origin is tuple:
        if isinstance(text, list | tuple):
            items = list(text)
        else:
            items = [p for p in re.split(r"[,\s]+", str(text).strip("()[] ")) if p]
        return tuple(parse_value(item, args[0], name) for item in items)
    if annotation is bool:
        if isinstance(text, bool):
            return text
        lowered = str(text).strip().lower()
        if lowered in ("true", "1", "yes", "on"):
            return True
        if lowered in ("false", "0", "no", "off"):
            return False
        raise TrainerError("--set", f"{name} must be true or false, not {text!r}")
    if annotation is int:
        if isinstance(text, bool):
            raise TrainerError("--set", f"{name} must be an integer, not {text!r}")
        try:
            return int(str(text).strip())
        except ValueError:
            try:
                number = float(str(text))
            except ValueError:
                number = math.nan
            if math.isfinite(number) and number == int(number):
                return int(number)
            raise TrainerError("--set", f"{name} must be an integer, not {text!r}") from None
    if annotation is float:
        try:
            return float(str(text).strip())
        except ValueError:
            raise TrainerError("--set", f"{name} must be a number, not {text!r}") from None
    if annotation is str:
        return str(text)
    raise TrainerError("--set", f"{name} has a type ({annotation}) that cannot be set from text")


def make_config(
    algo: str,
    overrides: Iterable[str] = (),
    steps: int | None = None,
    seed: int | None = None,
) -> Any:
    """The algorithm's Config with ``--set key=value`` overrides, ``--steps`` and ``--seed``."""
    module = load_module(algo)
    config_cls = module.Config
    hints = typing.get_type_hints(config_cls)
    fields = {f.name for f in dataclasses.fields(config_cls)}
    values: dict[str, Any] = {}
    for pair in overrides:
        if "=" not in pair:
            raise TrainerError("--set", f"expected key=value, got {pair!r}")
        key, text = (s.strip() for s in pair.split("=", 1))
        if key not in fields:
            raise TrainerError(
                "--set", f"{algo} has no config key {key!r}; keys: {', '.join(sorted(fields))}"
            )
        values[key] = parse_value(text, hints[key], key)
    if steps is not None:
        values["total_steps"] = steps
    if seed is not None:
        values["seed"] = seed
    if values.get("total_steps", 1) <= 0:
        raise TrainerError("--steps", "must be a positive number of env steps")
    try:
        return config_cls(**values)
    except (TypeError, ValueError) as exc:  # the Config's own checks (__post_init__)
        raise TrainerError("--set", str(exc)) from None


def config_from_json(algo: str, data: dict[str, Any]) -> Any:
    module = load_module(algo)
    hints = typing.get_type_hints(module.Config)
    known = {f.name for f in dataclasses.fields(module.Config)}
    return module.Config(**{k: parse_value(v, hints[k], k) for k, v in data.items() if k in known})


def check_env(algo: str, env_id: str) -> None:
    """Raise TrainerError if ``env_id`` is unknown or has spaces ``algo`` cannot handle."""
    import gymnasium as gym

    import mini_envs  # noqa: F401  (registers mini_envs/*)

    try:
        gym.spec(env_id)
    except gym.error.Error as exc:
        raise TrainerError("--env", f"unknown environment {env_id!r} ({exc})") from None
    env = gym.make(env_id)
    try:
        if not isinstance(env.observation_space, gym.spaces.Box):
            raise TrainerError(
                "--env", f"{env_id} has a {type(env.observation_space).__name__} observation space; "
                "only Box observations are supported"
            )
        module = load_module(algo)
        check = getattr(module, "check_spaces", None)
        if check is not None:
            try:
                check(env.observation_space, env.action_space)
            except ValueError as exc:
                raise TrainerError("--env", f"{algo} cannot train on {env_id}: {exc}") from None
    finally:
        env.close()


def runs_root() -> Path:
    """Where runs go by default (``RL_TUTOR_RUNS`` overrides)."""
    import platformdirs

    env = os.environ.get("RL_TUTOR_RUNS")
    return Path(env) if env else Path(platformdirs.user_data_dir("rl-tutor")) / "runs"


def default_run_dir(algo: str, env_id: str, root: Path | None = None) -> Path:
    root = runs_root() if root is None else root
    stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    base = f"{algo}-{re.sub(r'[^A-Za-z0-9_.-]+', '_', env_id)}-{stamp}"
    path, n = root / base, 1
    while path.exists():
        n += 1
        path = root / f"{base}-{n}"
    return path


# --- writing ----------------------------------------------------------------------------------------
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
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def save_params(path: Path, params: dict[str, Any]) -> None:
    import io

    buffer = io.BytesIO()
    np.savez(buffer, **{k: np.asarray(v) for k, v in params.items()})
    write_atomic(path, buffer.getvalue())


@dataclasses.dataclass
class RunState:
    """What the trainer knows about the run so far (what summary.json shows)."""

    algo: str
    env_id: str
    run_dir: str
    status: str = "running"  # running | budget | stopped | nan | error
    message: str = ""
    steps: int = 0
    updates: int = 0
    episodes: int = 0
    wall_time: float = 0.0
    recent_return: float | None = None  # mean of the last 10 training episodes
    recent_length: float | None = None  # their mean length
    best_recent_return: float | None = None
    last_metrics: dict[str, float] = dataclasses.field(default_factory=dict)
    eval: dict[str, Any] | None = None  # final deterministic evaluation
    started: str = ""
    finished: str = ""


class RunWriter:
    """Appends events to metrics.jsonl and keeps summary.json up to date."""

    def __init__(self, run_dir: Path, algo: str, env_id: str, config: Any) -> None:
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        write_json_atomic(
            self.run_dir / "config.json",
            {"algo": algo, "env_id": env_id, "config": dataclasses.asdict(config)},
        )
        self.state = RunState(
            algo=algo, env_id=env_id, run_dir=str(self.run_dir),
            started=datetime.now(UTC).isoformat(timespec="seconds"),
        )
        self.returns: list[float] = []
        self.lengths: list[int] = []
        self.metrics_file = open(self.run_dir / "metrics.jsonl", "a", encoding="utf-8")  # noqa: SIM115
        self._last_summary = 0.0
        self.write_summary()

    def record(self, event: Event) -> None:
        self.metrics_file.write(json.dumps(interface.event_to_json(event)) + "\n")
        self.metrics_file.flush()
        state = self.state
        state.steps = max(state.steps, event.step)
        state.wall_time = event.wall_time
        if isinstance(event, EpisodeEvent):
            state.episodes += 1
            self.returns.append(event.episode_return)
            self.lengths.append(event.length)
            state.recent_return = float(np.mean(self.returns[-RECENT_EPISODES:]))
            state.recent_length = float(np.mean(self.lengths[-RECENT_EPISODES:]))
            if len(self.returns) >= RECENT_EPISODES and (
                state.best_recent_return is None or state.recent_return > state.best_recent_return
            ):
                state.best_recent_return = state.recent_return
        elif isinstance(event, UpdateEvent):
            state.updates = event.update
            state.last_metrics = dict(event.metrics)
            if time.monotonic() - self._last_summary > 1.0:
                self.write_summary()

    def write_summary(self) -> None:
        self._last_summary = time.monotonic()
        write_json_atomic(self.run_dir / "summary.json", dataclasses.asdict(self.state))

    def close(self, status: str, message: str = "") -> None:
        self.state.status = status
        self.state.message = message
        self.state.finished = datetime.now(UTC).isoformat(timespec="seconds")
        self.write_summary()
        self.metrics_file.close()


class _StopOnSigint:
    """First Ctrl-C asks the run to stop after the current update; a second one interrupts."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None

    def __enter__(self) -> _StopOnSigint:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc: Any) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


def train_run(
    algo: str,
    env_id: str,
    config: Any,
    run_dir: Path,
    on_event: Callable[[Event, RunState], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    eval_episodes: int = 10,
    handle_sigint: bool = True,
) -> RunState:
    """Train ``algo`` on ``env_id`` into ``run_dir``; returns the final RunState (summary.json).

    Stops early (status ``stopped``) after the current update when ``should_stop()`` turns true
    or on Ctrl-C; keeps the parameters before a NaN (status ``nan``). After a run that produced
    parameters, evaluates the deterministic policy over ``eval_episodes`` seeded episodes.
    """
    enable_compilation_cache()
    module = load_module(algo)
    writer = RunWriter(run_dir, algo, env_id, config)
    final: Finished | None = None
    sigint = _StopOnSigint() if handle_sigint else None
    stop_sent = False
    try:
        with sigint or contextlib.nullcontext():
            events = module.train(config, env_id)
            try:
                event = next(events)
            except ValueError as exc:
                # raised before any event: the config or the env does not suit the algorithm
                raise TrainerError("--set", str(exc)) from exc
            while True:
                writer.record(event)
                if on_event is not None:
                    on_event(event, writer.state)
                if isinstance(event, Finished):
                    final = event
                    break
                stop = (sigint is not None and sigint.requested) or (
                    should_stop is not None and should_stop()
                )
                try:
                    if stop and not stop_sent:
                        stop_sent = True
                        event = events.throw(StopTraining())
                    else:
                        event = next(events)
                except (StopTraining, StopIteration):
                    break
            events.close()
    except BaseException as exc:
        status = "stopped" if isinstance(exc, KeyboardInterrupt) else "error"
        writer.close(status, f"{type(exc).__name__}: {exc}")
        raise
    if final is None:
        writer.close("stopped", "stopped before the algorithm returned its parameters")
        return writer.state
    save_params(writer.run_dir / "params.npz", final.params)
    policy = module.make_policy(final.params, env_id, config)
    writer.state.eval = evaluate_policy_dict(policy, env_id, eval_episodes, config.seed)
    writer.close(final.reason, final.message)
    return writer.state


# --- reading ----------------------------------------------------------------------------------------
@dataclasses.dataclass
class LoadedRun:
    run_dir: Path
    algo: str
    env_id: str
    config: Any
    summary: dict[str, Any]

    def params(self) -> dict[str, np.ndarray]:
        path = self.run_dir / "params.npz"
        if not path.exists():
            raise TrainerError("RUN", f"{self.run_dir} has no params.npz (the run saved no parameters)")
        with np.load(path) as data:
            return {k: data[k] for k in data.files}

    def policy(self) -> Callable[[np.ndarray], np.ndarray]:
        module = load_module(self.algo)
        return module.make_policy(self.params(), self.env_id, self.config)


def resolve_run(name: str, root: Path | None = None) -> Path:
    """A run directory from a path or a name under the runs root (a unique prefix is enough)."""
    path = Path(name).expanduser()
    if (path / "config.json").exists():
        return path
    root = runs_root() if root is None else root
    if (root / name / "config.json").exists():
        return root / name
    matches = sorted(p for p in root.glob(f"{name}*") if (p / "config.json").exists()) if root.exists() else []
    if len(matches) == 1:
        return matches[0]
    if len(matches) > 1:
        raise TrainerError("RUN", f"{name!r} matches {len(matches)} runs; give more of the name")
    raise TrainerError("RUN", f"no run {name!r} (neither a run directory nor a run under {root})")


def load_run(name: str | Path, root: Path | None = None) -> LoadedRun:
    run_dir = resolve_run(str(name), root)
    try:
        config_data = json.loads((run_dir / "config.json").read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise TrainerError("RUN", f"{run_dir}/config.json is unreadable ({exc})") from None
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    algo = config_data["algo"]
    return LoadedRun(
        run_dir=run_dir,
        algo=algo,
        env_id=config_data["env_id"],
        config=config_from_json(algo, config_data["config"]),
        summary=summary,
    )


def read_metrics(run_dir: Path) -> list[dict[str, Any]]:
    """The events of metrics.jsonl (a torn last line, from a killed process, is skipped)."""
    events = []
    path = Path(run_dir) / "metrics.jsonl"
    if not path.exists():
        return events
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            events.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return events


def list_runs(root: Path | None = None) -> list[dict[str, Any]]:
    """The summaries of every run under ``root``, newest first."""
    root = runs_root() if root is None else root
    if not root.exists():
        return []
    runs = []
    for path in root.iterdir():
        if not (path / "config.json").exists():
            continue
        summary_path = path / "summary.json"
        try:
            summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
        except json.JSONDecodeError:
            summary = {}
        summary.setdefault("run_dir", str(path))
        summary["name"] = path.name
        runs.append(summary)
    return sorted(runs, key=lambda s: s.get("started", ""), reverse=True)


def evaluate_policy_dict(
    policy: Callable[[np.ndarray], np.ndarray], env_id: str, episodes: int, seed: int
) -> dict[str, Any]:
    """Deterministic evaluation over ``episodes`` episodes seeded ``seed + EVAL_SEED_OFFSET + i``."""
    from algorithms.common.rollout import evaluate_policy

    result = evaluate_policy(policy, env_id, episodes, seed + EVAL_SEED_OFFSET)
    out: dict[str, Any] = {
        "episodes": episodes,
        "seed": seed + EVAL_SEED_OFFSET,
        "mean_return": float(np.mean(result["returns"])),
        "returns": result["returns"],
        "mean_length": float(np.mean(result["lengths"])),
    }
    if "successes" in result:
        out["success_rate"] = float(np.mean(result["successes"]))
    return out


def evaluate_run(run: LoadedRun, episodes: int = 10) -> dict[str, Any]:
    """Evaluate a saved run exactly as the trainer did at its end (same seeds)."""
    enable_compilation_cache()
    return evaluate_policy_dict(run.policy(), run.env_id, episodes, run.config.seed)
