"""Training charts: downsampled series with a moving average, a threshold line and a legend.

Pure Python on top of ``tutor.plot`` (no Textual), so the headless CLI, the TUI and the tests draw
the same pictures. Long series are reduced to one point per pixel column before drawing, so a
chart of a million episodes costs what a chart of a hundred does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from tutor.plot import Frame, Plot, ascii_mode, nice_limits, stack

#: Styles, ASCII marks and line patterns given to overlaid series in turn: the marks (ASCII) and
#: the patterns (braille: solid, dashed, dotted, long dashes), named by the legend's glyphs, keep
#: them apart without colour (NO_COLOR, a monochrome terminal).
SERIES_STYLES = ("curve", "curve2", "curve3", "curve4")
SERIES_MARKS = ("*", "o", "+", "x")
SERIES_DASHES: tuple[tuple[int, int] | bool, ...] = (False, (4, 4), (1, 3), (10, 4))
SERIES_GLYPHS = ("━", "╍", "┈", "┅")


def downsample(xs: Sequence[float], ys: Sequence[float], buckets: int) -> tuple[list[float], list[float]]:
    """At most ``buckets`` points: the mean x and mean y of each run of consecutive points."""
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

