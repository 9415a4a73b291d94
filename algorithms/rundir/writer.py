"""The one writer of a run directory: the trainer records every event through ``RunWriter``."""

from __future__ import annotations

import dataclasses
import json
import os
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from algorithms.rundir.atomic import save_params, write_atomic, write_json_atomic
from algorithms.rundir.history import RunHistory, RunState
from algorithms.rundir.layout import (
    BEST,
    CONFIG,
    MAX_PROBES,
    METRICS,
    PROBES,
    SUMMARY,
    run_label,
)


def unique_label(run_dir: Path, label: str) -> str:
    """``label``, or ``label (2)``, ``(3)``, ... if a run beside ``run_dir`` has it already, so
    `tutor eval LABEL` names one run."""
    from algorithms.rundir.layout import RunDirError
    from algorithms.rundir.reader import is_run_dir, read_summary

    taken = set()
    try:
        siblings = [p for p in run_dir.parent.iterdir() if p != run_dir and is_run_dir(p)]
    except OSError:
        return label
    for path in siblings:
        try:
            taken.add(str(read_summary(path).get("label", "")))
        except RunDirError:  # a broken run's label is no one's
            continue
    if label not in taken:
        return label
    n = 2
    while f"{label} ({n})" in taken:
        n += 1
    return f"{label} ({n})"


class RunWriter:
    """Appends events to metrics.jsonl and keeps summary.json up to date."""

    def __init__(self, run_dir: Path, algo: str, env_id: str, config: Any, label: str = "",
                 experiment: str = "", group: str = "", probe_table: str = "") -> None:
        from algorithms.config import config_to_dict

        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        write_json_atomic(self.run_dir / CONFIG,
                          {"algo": algo, "env_id": env_id, "config": config_to_dict(config)})
        self.state = RunState(algo=algo, env_id=env_id, run_dir=str(self.run_dir),
                              label=unique_label(self.run_dir,
                                                 label or run_label(algo, env_id, config)),
                              experiment=experiment, group=group,
                              started=datetime.now(UTC).isoformat(timespec="seconds"),
                              pid=os.getpid())
        # the summary folds the events as every reader does; the writer keeps no chart series
        self.history = RunHistory(self.state, series=False, final_status=False)
        self._best_score: tuple[float, ...] | None = None  # best.npz's evaluation, by the goal
        self.metrics_file = open(self.run_dir / METRICS, "a", encoding="utf-8")  # noqa: SIM115
        self.probe_table = probe_table  # the chapter table the probes fill (PROBE_TABLE)
        self.probes_kept = 0
        self.probes_seen = 0
        self.probe_stride = 1  # keep one probe in this many (doubles each time the file fills)
        self._last_summary = 0.0
        self.write_summary()

    def record(self, event: Any) -> None:
        from algorithms import interface

        line = interface.event_to_json(event)
        self.metrics_file.write(json.dumps(line) + "\n")
        self.metrics_file.flush()
        self.history.add(line)
        if event.kind == "update":
            if "eval_return" in event.metrics and event.params is not None:
                self.offer_best(event.params, event.step, event.metrics)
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
                **({"table": self.probe_table} if self.probe_table else {}), **event.probe}
        path = self.run_dir / PROBES
        with open(path, "a", encoding="utf-8") as f:
            f.write(json.dumps(line) + "\n")
        self.probes_kept += 1
        if self.probes_kept >= MAX_PROBES:
            kept = path.read_text(encoding="utf-8").splitlines()[::2]
            write_atomic(path, ("\n".join(kept) + "\n").encode("utf-8"))
            self.probes_kept = len(kept)
            self.probe_stride *= 2

    def offer_best(self, params: dict[str, Any], step: int, metrics: dict[str, float]) -> None:
        """Keep ``params`` as best.npz if their evaluation beats every earlier one by the env's
        goal (``catalog.goal_of``): the success rate for a success goal, ties broken by the mean
        return; the mean return for a return goal or an env the catalog does not list."""
        goal = self.history.goal
        by_success = goal is not None and goal.metric == "success" and "eval_success" in metrics
        mean_return = float(metrics["eval_return"])
        value = float(metrics["eval_success"]) if by_success else mean_return
        score = (value, mean_return) if by_success else (value,)
        if self._best_score is None or score > self._best_score:
            save_params(self.run_dir / BEST, params)
            self._best_score = score
            self.state.best_eval = {"step": step, "mean_return": mean_return,
                                    "metric": "success" if by_success else "return",
                                    "value": value}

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
