"""Training charts: downsampled series with a moving average, a threshold line and a legend; and
the charts of one run or several built from their histories (``RunsView``: the episode return,
and one metric panel at a time, for one run, several overlaid, or each seed group as its spread).

Pure Python on top of ``tutor.render.plot`` (no Textual), so the headless CLI, the TUI and the tests draw
the same pictures. Long series are reduced to one point per pixel column before drawing, so a
chart of a million episodes costs what a chart of a hundred does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from algorithms.metrics import PANELS, of_kind
from tutor.render.plot import Frame, Plot, ascii_mode, nice_limits, stack

#: Styles, ASCII marks and line patterns given to overlaid series in turn: the marks (ASCII) and
#: the patterns (braille: solid, dashed, dotted, long dashes), named by the legend's glyphs, keep
#: them apart without colour (NO_COLOR, a monochrome terminal).
SERIES_STYLES = ("curve", "curve2", "curve3", "curve4")
SERIES_MARKS = ("*", "o", "+", "x")
SERIES_DASHES: tuple[tuple[int, int] | bool, ...] = (False, (4, 4), (1, 3), (10, 4))
SERIES_GLYPHS = ("━", "╍", "┈", "┅")


def downsample(xs: Sequence[float], ys: Sequence[float], buckets: int) -> tuple[list[float], list[float]]:
    """At most ``buckets`` points: first the points that share an x become one, at their mean y
    (the 64 reachers of a rollout end their episodes on the same step, and a line through them
    would only run up and down there), then the mean x and mean y of each run of consecutive
    points."""
    xs, ys = _merge_equal_x(xs, ys)
    n = len(xs)
    if n <= buckets or buckets <= 0:
        return list(xs), list(ys)
    out_x, out_y = [], []
    for b in range(buckets):
        lo, hi = b * n // buckets, (b + 1) * n // buckets
        if hi > lo:
            out_x.append(math.fsum(xs[lo:hi]) / (hi - lo))
            out_y.append(math.fsum(ys[lo:hi]) / (hi - lo))
    return out_x, out_y


def _merge_equal_x(xs: Sequence[float], ys: Sequence[float]) -> tuple[list[float], list[float]]:
    """Each run of consecutive points with the same x as one point at their mean y."""
    out_x: list[float] = []
    out_y: list[float] = []
    i = 0
    while i < len(xs):
        j = i + 1
        while j < len(xs) and xs[j] == xs[i]:
            j += 1
        out_x.append(xs[i])
        out_y.append(math.fsum(ys[i:j]) / (j - i))
        i = j
    return out_x, out_y


def moving_average(ys: Sequence[float], window: int) -> list[float]:
    """Trailing mean over the last ``window`` values (shorter at the start)."""
    out, total = [], 0.0
    for i, y in enumerate(ys):
        total += y
        if i >= window:
            total -= ys[i - window]
        out.append(total / min(i + 1, window))
    return out


@dataclass
class ChartSeries:
    name: str
    xs: list[float] = field(default_factory=list)
    ys: list[float] = field(default_factory=list)

    def add(self, x: float, y: float) -> None:
        if math.isfinite(x) and math.isfinite(y):
            self.xs.append(float(x))
            self.ys.append(float(y))


def line_chart(series: Sequence[ChartSeries], width: int, height: int, *, title: str = "",
               xlabel: str = "", threshold: float | None = None, smooth: int = 0,
               points: bool = False, ascii: bool | None = None,
               ylim: tuple[float, float] | None = None) -> Frame:
    """One chart: each series as a line (its moving average when ``smooth`` > 1, with the raw
    points dotted underneath when ``points``), the threshold dashed, a legend on the top row."""
    use_ascii = ascii_mode(ascii)
    legend_row = Frame.blank(width, 1)
    col = 0
    if title:
        legend_row.put(0, 0, title, "label")
        col = len(title) + 2
    for i, s in enumerate(series):
        mark = SERIES_MARKS[i % len(SERIES_MARKS)] if use_ascii else SERIES_GLYPHS[i % 4]
        text = f"{mark} {s.name}"
        legend_row.put(col, 0, text, SERIES_STYLES[i % len(SERIES_STYLES)])
        col += len(text) + 2
    if threshold is not None:
        legend_row.put(col, 0, ("-- " if use_ascii else "┄ ") + f"goal {threshold:g}", "dashed")
    non_empty = [s for s in series if s.xs]
    plot_height = max(4, height - 1)
    if not non_empty:
        body = Frame.blank(width, plot_height)
        body.put(2, plot_height // 2, "waiting for data…", "label")
        return stack(legend_row, body)
    x_lo = min(s.xs[0] for s in non_empty)
    x_hi = max(s.xs[-1] for s in non_empty)
    if x_hi <= x_lo:
        x_hi = x_lo + 1
    if ylim is None:
        values = [y for s in non_empty for y in s.ys]
        if threshold is not None:
            values.append(threshold)
        ylim = nice_limits(min(values), max(values))
    plot = Plot(xlim=(x_lo, x_hi), ylim=ylim, width=width, height=plot_height, ascii=use_ascii,
                xlabel=xlabel)
    columns = max(8, (width - 8) * (1 if use_ascii else 2))
    for i, s in enumerate(series):
        if not s.xs:
            continue
        style = SERIES_STYLES[i % len(SERIES_STYLES)]
        mark = SERIES_MARKS[i % len(SERIES_MARKS)]
        xs, ys = downsample(s.xs, s.ys, columns)
        if smooth > 1:
            if points:
                plot.add(xs, ys, style="dashed", dashed=True, char=".")
            xs, ys = downsample(s.xs, moving_average(s.ys, smooth), columns)
        plot.add(xs, ys, style=style, char=mark,
                 dashed=False if use_ascii else SERIES_DASHES[i % len(SERIES_DASHES)])
    if threshold is not None:
        plot.hlines.append((threshold, "dashed"))
    return stack(legend_row, plot.render())



def _at(xs: Sequence[float], ys: Sequence[float], x: float) -> float | None:
    """A series' value at ``x`` by linear interpolation (None outside its range)."""
    import bisect

    if not xs or x < xs[0] or x > xs[-1]:
        return None
    i = bisect.bisect_left(xs, x)
    if i < len(xs) and xs[i] == x:
        return ys[i]
    x0, x1, y0, y1 = xs[i - 1], xs[i], ys[i - 1], ys[i]
    return y0 + (y1 - y0) * (x - x0) / (x1 - x0)


def _quantile(sorted_values: list[float], q: float) -> float:
    """The q-quantile by linear interpolation between the closest ranks."""
    pos = q * (len(sorted_values) - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(sorted_values) - 1)
    return sorted_values[lo] + (sorted_values[hi] - sorted_values[lo]) * (pos - lo)


def spread(runs: Sequence[ChartSeries], points: int, smooth: int = 10) -> dict[str, list[float]]:
    """The runs' median, quartiles, min and max at ``points`` evenly spaced x values, each run
    first smoothed by a ``smooth``-episode moving average (then one point per x, as in
    ``downsample``); a point counts the runs that have reached it (``count``)."""
    curves = [_merge_equal_x(s.xs, moving_average(s.ys, smooth)) for s in runs if s.xs]
    out: dict[str, list[float]] = {k: [] for k in ("x", "median", "q25", "q75", "min", "max",
                                                     "count")}
    if not curves:
        return out
    lo = min(xs[0] for xs, _ in curves)
    hi = max(xs[-1] for xs, _ in curves)
    for i in range(points):
        x = lo + (hi - lo) * i / max(1, points - 1)
        values = sorted(v for v in (_at(xs, ys, x) for xs, ys in curves) if v is not None)
        if not values:
            continue
        out["x"].append(x)
        out["median"].append(_quantile(values, 0.5))
        out["q25"].append(_quantile(values, 0.25))
        out["q75"].append(_quantile(values, 0.75))
        out["min"].append(values[0])
        out["max"].append(values[-1])
        out["count"].append(float(len(values)))
    return out


def band_chart(runs: Sequence[ChartSeries], width: int, height: int, *, title: str = "",
               xlabel: str = "", threshold: float | None = None, smooth: int = 10,
               show_runs: bool = False, ascii: bool | None = None) -> Frame:
    """Several runs of one setting (seeds) as their spread: the median solid, the middle half
    (interquartile range) shaded, min and max dotted; each run's own line too if ``show_runs``."""
    use_ascii = ascii_mode(ascii)
    legend = Frame.blank(width, 1)
    parts = [(title, "label"), (f"━ median of {len(runs)}", "curve"),
             ("░ middle half" if not use_ascii else ": middle half", "curve2"),
             ("┈ min–max" if not use_ascii else ". min-max", "dashed")]
    if threshold is not None:
        parts.append((("-- " if use_ascii else "┄ ") + f"goal {threshold:g}", "dashed"))
    col = 0
    for text, style in parts:
        if text:
            legend.put(col, 0, text, style)
            col += len(text) + 2
    plot_height = max(4, height - 1)
    points = max(8, (width - 8) * (1 if use_ascii else 2))
    band = spread(runs, points, smooth)
    if not band["x"]:
        body = Frame.blank(width, plot_height)
        body.put(2, plot_height // 2, "waiting for data…", "label")
        return stack(legend, body)
    values = band["min"] + band["max"] + ([threshold] if threshold is not None else [])
    plot = Plot(xlim=(band["x"][0], band["x"][-1] if band["x"][-1] > band["x"][0] else
                      band["x"][0] + 1), ylim=nice_limits(min(values), max(values)), width=width,
                height=plot_height, ascii=use_ascii, xlabel=xlabel)
    plot.fills.append((band["x"], band["q25"], band["q75"], "curve2"))
    if show_runs:
        for i, s in enumerate(runs):
            if s.xs:
                xs, ys = downsample(s.xs, moving_average(s.ys, smooth), points)
                plot.add(xs, ys, style=SERIES_STYLES[(i + 2) % len(SERIES_STYLES)],
                         char=SERIES_MARKS[i % len(SERIES_MARKS)], dashed=(1, 5))
    plot.add(band["x"], band["min"], style="dashed", dashed=(1, 3), char=".")
    plot.add(band["x"], band["max"], style="dashed", dashed=(1, 3), char=".")
    plot.add(band["x"], band["median"], style="curve", char="*")
    if threshold is not None:
        plot.hlines.append((threshold, "dashed"))
    return stack(legend, plot.render())


def groups_chart(groups: Sequence[tuple[str, Sequence[ChartSeries]]], width: int, height: int, *,
                 title: str = "", xlabel: str = "", threshold: float | None = None,
                 smooth: int = 10, ascii: bool | None = None) -> Frame:
    """Several settings, each run on several seeds: per setting its median (its own line
    pattern, named in the legend) over its middle half, shaded in its colour."""
    use_ascii = ascii_mode(ascii)
    legend = Frame.blank(width, 1)
    col = 0
    if title:
        legend.put(0, 0, title, "label")
        col = len(title) + 2
    for i, (name, runs) in enumerate(groups):
        mark = SERIES_MARKS[i % len(SERIES_MARKS)] if use_ascii else SERIES_GLYPHS[i % 4]
        text = f"{mark} {name} ({len(runs)})"
        legend.put(col, 0, text, SERIES_STYLES[i % len(SERIES_STYLES)])
        col += len(text) + 2
    plot_height = max(4, height - 1)
    points = max(8, (width - 8) * (1 if use_ascii else 2))
    spreads = [spread(runs, points, smooth) for _, runs in groups]
    filled = [b for b in spreads if b["x"]]
    if not filled:
        body = Frame.blank(width, plot_height)
        body.put(2, plot_height // 2, "waiting for data…", "label")
        return stack(legend, body)
    values = [v for b in filled for v in b["q25"] + b["q75"] + b["median"]]
    if threshold is not None:
        values.append(threshold)
    x_lo, x_hi = min(b["x"][0] for b in filled), max(b["x"][-1] for b in filled)
    plot = Plot(xlim=(x_lo, x_hi if x_hi > x_lo else x_lo + 1),
                ylim=nice_limits(min(values), max(values)), width=width, height=plot_height,
                ascii=use_ascii, xlabel=xlabel)
    for i, b in enumerate(spreads):
        if b["x"]:
            plot.fills.append((b["x"], b["q25"], b["q75"], SERIES_STYLES[i % len(SERIES_STYLES)]))
    for i, b in enumerate(spreads):
        if b["x"]:
            plot.add(b["x"], b["median"], style=SERIES_STYLES[i % len(SERIES_STYLES)],
                     char=SERIES_MARKS[i % len(SERIES_MARKS)],
                     dashed=False if use_ascii else SERIES_DASHES[i % len(SERIES_DASHES)])
    if threshold is not None:
        plot.hlines.append((threshold, "dashed"))
    return stack(legend, plot.render())


# --- the charts of runs ------------------------------------------------------------------------
CRITIC_PANEL = PANELS[-1][0]
SMOOTH = 10  # training episodes in the return chart's moving average


@dataclass(frozen=True)
class RunsView:
    """What the charts show: the runs (their histories) and the screen's choices."""

    runs: list[Any]
    names: list[str]  # each run's title, unique among them
    groups: list[tuple[str, list[int]]]  # seed groups drawn as their spread (name, run indices)
    view: str = "charts"  # "charts" (the selected run), "compare" (overlaid) or "seeds"
    selected: int = 0
    by_time: bool = False  # x in wall-clock seconds instead of env steps
    seed_lines: bool = False  # in the seeds view, each seed's own line over the spread
    panel: int = 0  # which metric panel (counts on, modulo the panels there are)

    @property
    def xlabel(self) -> str:
        return "seconds" if self.by_time else "env steps"


def as_chart(series: Any, name: str | None = None) -> ChartSeries:
    """A history's series as the charts draw it, under ``name`` if given."""
    return ChartSeries(series.name if name is None else name, list(series.xs), list(series.ys))


def panels(run: Any) -> list[tuple[str, list[ChartSeries]]]:
    """The metric panels a run has something for: (title, its metrics' series)."""
    out = []
    for title, kinds in PANELS:
        present = [as_chart(run.metrics[name]) for kind in kinds
                   for name in of_kind(run.metrics, kind) if run.metrics[name].xs]
        if present:
            out.append((title, present))
    return out


def _returns(v: RunsView, i: int, name: str) -> ChartSeries:
    run = v.runs[i]
    return as_chart(run.returns_by_time if v.by_time else run.returns, name)


def return_chart(v: RunsView, width: int, height: int) -> Frame:
    """The episode return: the selected run's (with its points), every run's, or each group's
    spread, with the env's goal line."""
    threshold = v.runs[v.selected].threshold
    if v.view == "seeds":
        if len(v.groups) > 1:  # several settings, each on several seeds
            named = [(name, [_returns(v, i, v.runs[i].title) for i in idx])
                     for name, idx in v.groups]
            return groups_chart(named, width, height, title="return", xlabel=v.xlabel,
                                threshold=threshold)
        series = [_returns(v, i, v.runs[i].title) for i in range(len(v.runs))]
        return band_chart(series, width, height, title="episode return", threshold=threshold,
                          show_runs=v.seed_lines, xlabel=v.xlabel)
    if v.view == "compare":
        series = [_returns(v, i, name) for i, name in enumerate(v.names)]
    else:
        series = [_returns(v, v.selected, f"{v.runs[v.selected].title} return")]
    return line_chart(series, width, height, title="episode return", threshold=threshold,
                      smooth=SMOOTH, points=v.view == "charts", xlabel=v.xlabel)


def panel_chart(v: RunsView, width: int, height: int) -> Frame:
    """One metric panel: the selected run's metrics, or that metric for every run."""
    if v.view in ("compare", "seeds"):
        return _compare_panel(v, width, height)
    run = v.runs[v.selected]
    shown = panels(run)
    if not shown:
        return line_chart([], width, height, title="metrics")
    title, series = shown[v.panel % len(shown)]
    if v.by_time:
        series = [as_chart(run.in_seconds(s)) for s in series]
    return line_chart(series, width, height, title=f"{title} [m: next]", xlabel=v.xlabel)


def _compare_panel(v: RunsView, width: int, height: int) -> Frame:
    """One metric per run, overlaid: KL per update (TRPO vs PPO), entropy (SAC's α), or the
    critic's bias Q(s₀, μ(s₀)) − observed return (DDPG vs TD3)."""
    titles = [t for t, _ in PANELS if any(t in dict(panels(run)) for run in v.runs)]
    if not titles:
        return line_chart([], width, height, title="metrics")
    title = titles[v.panel % len(titles)]
    kinds = dict(PANELS)[title]
    series, keys_used = [], []
    for run, name in zip(v.runs, v.names, strict=True):
        metrics = run.metrics
        if title == CRITIC_PANEL and "q_estimate" in metrics and "observed_return" in metrics:
            q, seen = metrics["q_estimate"], metrics["observed_return"]
            bias = ChartSeries(name)
            for x, a, b in zip(q.xs, q.ys, seen.ys, strict=False):
                bias.add(x, a - b)
            series.append(as_chart(run.in_seconds(bias)) if v.by_time else bias)
            keys_used.append("bias")
            continue
        key = next((k for kind in kinds for k in of_kind(metrics, kind) if metrics[k].xs), None)
        if key is not None:
            one = as_chart(metrics[key], name)
            series.append(as_chart(run.in_seconds(one)) if v.by_time else one)
            keys_used.append(key)
    label = "critic bias Q − observed" if title == CRITIC_PANEL else title
    if len(set(keys_used)) == 1 and keys_used[0] != "bias":
        label = f"{label}: {keys_used[0]}"  # said once, so the legend has room for the runs
    elif len(set(keys_used)) > 1:  # e.g. TRPO's kl beside PPO's approx_kl: name each
        for one, key in zip(series, keys_used, strict=True):
            one.name = f"{one.name} {key}"
    heading = f"{label} [m: next]"
    if v.view == "seeds" and len(series) == len(v.runs):
        if len(v.groups) > 1:  # each setting's seeds as their spread, as the return chart
            named = [(name, [series[i] for i in idx]) for name, idx in v.groups]
            return groups_chart(named, width, height, title=heading, xlabel=v.xlabel)
        return band_chart(series, width, height, title=heading, xlabel=v.xlabel,
                          show_runs=v.seed_lines)
    return line_chart(series, width, height, title=heading, xlabel=v.xlabel)
