"""Where runs live, what their files are called, and how a run is named.

Standard library only."""

from __future__ import annotations

import os
import re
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
RECENT_EPISODES = 10


class RunDirError(ValueError):
    """A run directory, or one of its files, cannot be used; the message names which and why."""

    def __init__(self, where: str, problem: str) -> None:
        self.where = where
        self.problem = problem
        super().__init__(f"{where}: {problem}")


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
    the family's usual one, every knob changed from the default a run on that env starts from
    (the Config's, with the settings tuned for the env, ``config.tuned``; by its symbol where it
    has one), and the seed. E.g. ``ppo ε=0.1 s0``, ``sac autotune_alpha=off s1``,
    ``td3 Reacher s2`` (its tuned γ = 0.95 is the reacher's default), ``ppo Reacher α=0.001 s0``."""

    from algorithms.config import ConfigError, describe_fields, parse_config
    from algorithms.interface import family_of
    from mini_envs.catalog import default_env

    parts = [algo]
    usual = default_env(family_of(algo))
    if env_id and env_id != usual:
        parts.append(re.sub(r"-v\d+$", "", env_id.split("/")[-1]))
    try:
        defaults = parse_config(algo, env_id=env_id or None)
    except ConfigError:  # not one of ours (a test's stand-in): the class's own defaults
        defaults = None
    for field in describe_fields(type(config)):
        value = getattr(config, field.name)
        default = getattr(defaults, field.name, field.default)
        if field.name in _UNLABELLED or value == default:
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


def make_run_dir(path: Path) -> Path:
    """Make the (new or empty) run directory ``path`` and its parents now, so a place that
    cannot hold one (/proc, /sys, a read-only disk) is a RunDirError before training starts."""
    check_new_run_dir(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".rl-tutor-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise RunDirError(str(path), f"cannot be made or written here: "
                          f"{exc.strerror or type(exc).__name__}") from None
    return path


def is_run_dir(path: Path) -> bool:
    try:
        return (path / CONFIG).is_file()
    except OSError:
        return False
