"""Seed groups: several seeds of one setting (``tutor train --seeds``) and their summary."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from algorithms.rundir.atomic import write_json_atomic
from algorithms.rundir.layout import RunDirError
from algorithms.rundir.reader import read_events, read_summary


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


def goal_step(events: list[dict[str, Any]], goal: Any) -> int | None:
    """The step of the first update whose evaluation reached ``goal`` (a ``catalog.Goal``;
    None if none did)."""
    for event in events:
        if event.get("kind") == "update":
            metrics = event.get("metrics")
            if isinstance(metrics, dict) and goal.reached(metrics):
                return int(event["step"])
    return None


def write_group_summary(root: Path, group: str, run_dirs: list[Path], goal: Any) -> dict[str, Any]:
    """``<group>.group.json`` beside the runs: each seed's run, final status and the step its
    evaluation first reached the env's ``goal`` (a ``catalog.Goal`` or None), and how many
    seeds reached it."""
    runs = []
    for path in run_dirs:
        try:
            summary = read_summary(path)
        except RunDirError as exc:
            summary = {"status": "broken", "message": str(exc)}
        reached = goal_step(read_events(path), goal) if goal is not None else None
        final = summary.get("eval") if isinstance(summary.get("eval"), dict) else {}
        success = final.get("success_rate")
        runs.append({"run": path.name, "label": summary.get("label", ""),
                     "status": summary.get("status", ""), "steps": summary.get("steps", 0),
                     "eval": final.get("mean_return"),
                     # the final evaluation's success rate, on an env that reports one
                     "success": success if isinstance(success, int | float) else None,
                     "goal_step": reached})
    reached = sorted(r["goal_step"] for r in runs if r["goal_step"] is not None)
    data = {"group": group, "runs": runs,
            "goal": goal.value if goal is not None else None,
            "metric": goal.eval_metric if goal is not None else None,
            "reached": len(reached), "of": len(runs),
            "median_goal_step": reached[len(reached) // 2] if reached else None}
    write_json_atomic(Path(root) / f"{group}.group.json", data)
    return data
