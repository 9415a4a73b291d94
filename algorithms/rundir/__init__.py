"""The run directory: what a training run leaves on disk, written and read by this package alone.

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

The package: ``layout`` (where runs live, file names, labels), ``atomic`` (writes through a temp
file), ``writer`` (``RunWriter``), ``reader`` (``load_run``, ``list_runs``, following a live run),
``history`` (the summary folded from the events, the one model every reader shows), ``groups``
(seed groups). Standard library only at import (numpy loads when parameters are read or
written)."""

from algorithms.rundir.atomic import save_params, write_atomic, write_json_atomic
from algorithms.rundir.groups import goal_step, parse_seeds, write_group_summary
from algorithms.rundir.history import RunHistory, RunState, Series, goal_for
from algorithms.rundir.layout import (
    BEST,
    CHECKPOINT,
    CONFIG,
    MAX_PROBES,
    METRICS,
    PARAMS,
    PROBES,
    RECENT_EPISODES,
    SUMMARY,
    RunDirError,
    check_new_run_dir,
    is_run_dir,
    make_run_dir,
    new_run_dir,
    run_label,
    runs_root,
    runs_root_name,
)
from algorithms.rundir.reader import (
    LoadedRun,
    RunFollower,
    list_runs,
    load_run,
    process_alive,
    process_start,
    read_events,
    read_history,
    read_new_events,
    read_probes,
    read_summary,
    resolve_run,
)
from algorithms.rundir.writer import RunWriter

__all__ = [
    "BEST",
    "CHECKPOINT",
    "CONFIG",
    "LoadedRun",
    "MAX_PROBES",
    "METRICS",
    "PARAMS",
    "PROBES",
    "RECENT_EPISODES",
    "RunDirError",
    "RunState",
    "RunWriter",
    "RunHistory",
    "RunFollower",
    "Series",
    "goal_for",
    "read_history",
    "SUMMARY",
    "check_new_run_dir",
    "goal_step",
    "is_run_dir",
    "list_runs",
    "load_run",
    "make_run_dir",
    "new_run_dir",
    "numpy loads when parameters are read or written",
    "parse_seeds",
    "process_alive",
    "process_start",
    "read_events",
    "read_new_events",
    "read_probes",
    "read_summary",
    "resolve_run",
    "run_label",
    "runs_root",
    "runs_root_name",
    "save_params",
    "write_atomic",
    "write_group_summary",
    "write_json_atomic",
]
