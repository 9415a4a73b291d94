"""A run's summary as `tutor runs show` and a finished headless run print it: one table, the
return curve under it, and the words for the evaluation best.npz holds. Rich and plain text."""

from __future__ import annotations

import os
from typing import Any

from tutor.render.charts import ChartSeries, line_chart
from tutor.render.plot import Frame
from tutor.render.words import best_eval_words, fmt_value

__all__ = ["best_eval_words", "fmt_value", "half_blocks", "print_frame", "return_curve",
           "summary_table"]


def summary_table(summary: dict[str, Any]):
    """summary.json (with ``run_dir``, ``algo`` and ``env_id``) as a two-column Rich table."""
    from rich.table import Table

    from algorithms.metrics import summary_names

    title = f"{summary.get('label') or summary.get('algo')} on {summary.get('env_id')}"
    table = Table(title=title, show_header=False)
    table.add_column("", style="bold", no_wrap=True)
    table.add_column("", overflow="fold")
    ev = summary.get("eval") if isinstance(summary.get("eval"), dict) else {}
    message = f" ({summary['message']})" if summary.get("message") else ""
    rows = [
        ("run", summary.get("run_dir", "")),
        ("status", f"{summary.get('status', '')}{message}"),
        ("env steps", f"{summary.get('steps', 0):,}"),
        ("updates", summary.get("updates", 0)),
        ("episodes", summary.get("episodes", 0)),
        ("wall time", f"{summary.get('wall_time', 0.0):.1f} s"),
        ("return (last 10 training episodes)", fmt_value(summary.get("recent_return"), 4)),
        ("best return (10-episode mean)", fmt_value(summary.get("best_recent_return"), 4)),
    ]
    if isinstance(summary.get("goal_step"), int):
        rows.append(("goal first reached", f"at step {summary['goal_step']:,}"))
    best = best_eval_words(summary.get("best_eval"))
    if best:
        rows.append(("best.npz holds", best))
    try:
        returns = [float(r) for r in ev.get("returns", [])]
        if returns:
            rows.append((f"eval return ({len(returns)} deterministic episodes)",
                         f"{sum(returns) / len(returns):.1f}  (min {min(returns):.1f}, "
                         f"max {max(returns):.1f})"))
        if "success_rate" in ev:
            rows.append(("eval success rate", f"{float(ev['success_rate']):.0%}"))
    except (TypeError, ValueError):
        rows.append(("eval", "unreadable in summary.json"))
    last = summary.get("last_metrics") if isinstance(summary.get("last_metrics"), dict) else {}
    for key in summary_names(last):
        rows.append((f"last {key}", fmt_value(last[key])))
    for name, value in rows:
        table.add_row(name, str(value))
    return table


def return_curve(returns: Any, width: int = 72, height: int = 9) -> Frame:
    """A run's episode returns (a series with ``xs`` and ``ys``) and their 10-episode mean."""
    series = ChartSeries("return", list(returns.xs), list(returns.ys))
    return line_chart([series], width, height, title="episode return", xlabel="env steps",
                      smooth=10, points=True)


def print_frame(console, frame: Frame) -> None:
    """A chart on the console: plain text with NO_COLOR or off a terminal, else in colour."""
    if os.environ.get("NO_COLOR") or not console.is_terminal:
        console.print(frame.to_plain(), highlight=False, markup=False)
    else:
        console.print(frame.to_rich())


def half_blocks(rgb, width: int = 80):
    """An RGB frame as rows of '▀', foreground the upper pixel and background the lower one."""
    from rich.text import Text

    h, w, _ = rgb.shape
    step = max(1, w // width)
    small = rgb[::step, ::step]
    if small.shape[0] % 2:
        small = small[:-1]
    text = Text()
    for y in range(0, small.shape[0], 2):
        for x in range(small.shape[1]):
            top, bottom = small[y, x], small[y + 1, x]
            text.append("▀", style=f"rgb({top[0]},{top[1]},{top[2]}) on "
                                   f"rgb({bottom[0]},{bottom[1]},{bottom[2]})")
        text.append("\n")
    return text
