"""Terminal plots drawn with braille dots (or plain ASCII): curves, marks, bars and shaded fields.

Pure Python with no Textual import, so `tutor calc --plot` and the TUI's widgets draw with the same
code. A plot renders to a ``Frame``: rows of characters plus a style name per cell; ``Frame``
turns into Rich ``Text`` (colour, dropped under ``NO_COLOR`` by Rich itself) or plain strings.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

# Braille: a character cell holds 2 columns x 4 rows of dots; bit of the dot at (dx, dy).
_BRAILLE_BITS = ((0x01, 0x08), (0x02, 0x10), (0x04, 0x20), (0x40, 0x80))
_SHADES_UNICODE = " ░▒▓█"
_SHADES_ASCII = " .:-=+*#%@"
_EIGHTHS = " ▏▎▍▌▋▊▉█"

#: Style names used by plots -> Rich styles. The TUI and the CLI share this table.
STYLES: dict[str, str] = {
    "axis": "dim",
    "label": "dim",
    "curve": "bold yellow",
    "curve2": "bold cyan",
    "curve3": "bold magenta",
    "curve4": "bold green",
    "dashed": "grey62",
    "mark": "bold red",
    "good": "bold green",
    "bad": "bold red",
    "band": "blue",
    "flat": "bold red",
    "field": "grey50",
    "bar": "cyan",
    "text": "",
}


def ascii_mode(explicit: bool | None = None) -> bool:
    """Plain-ASCII drawing if asked, or if TUTOR_ASCII is set to a true value."""
    if explicit is not None:
        return explicit
    return os.environ.get("TUTOR_ASCII", "").lower() in ("1", "true", "yes", "on")


@dataclass
class Frame:
    """Rows of text with one style name per character cell."""

    rows: list[list[str]]
    styles: list[list[str]]

    @classmethod
    def blank(cls, width: int, height: int) -> Frame:
        return cls([[" "] * width for _ in range(height)], [[""] * width for _ in range(height)])

    @property
    def width(self) -> int:
        return len(self.rows[0]) if self.rows else 0

    def put(self, col: int, row: int, text: str, style: str = "text") -> None:
        if not 0 <= row < len(self.rows):
            return
        for i, ch in enumerate(text):
            c = col + i
            if 0 <= c < self.width:
                self.rows[row][c] = ch
                self.styles[row][c] = style

    def lines(self) -> list[str]:
        return ["".join(r).rstrip() for r in self.rows]

    def to_plain(self) -> str:
        return "\n".join(self.lines())

    def to_rich(self):
        from rich.text import Text

        text = Text()
        for r, (chars, styles) in enumerate(zip(self.rows, self.styles, strict=True)):
            if r:
                text.append("\n")
            run, run_style = "", None
            for ch, st in zip(chars, styles, strict=True):
                if st != run_style and run:
                    text.append(run, style=STYLES.get(run_style or "", ""))
                    run = ""
                run_style = st
                run += ch
            if run:
                text.append(run.rstrip() if run_style in ("", "text") else run,
                            style=STYLES.get(run_style or "", ""))
        return text

    def __rich__(self):
        return self.to_rich()


@dataclass
class Canvas:
    """A grid of character cells addressed by sub-cell pixels (2x4 per cell in braille, 1x1 ASCII)."""

    width: int
    height: int
    ascii: bool = False
    _dots: list[list[int]] = field(init=False)
    _chars: list[list[str]] = field(init=False)
    _style: list[list[str]] = field(init=False)

    def __post_init__(self) -> None:
        self._dots = [[0] * self.width for _ in range(self.height)]
        self._chars = [[""] * self.width for _ in range(self.height)]
        self._style = [[""] * self.width for _ in range(self.height)]

    @property
    def px(self) -> tuple[int, int]:
        """Pixels across and down."""
        return (self.width, self.height) if self.ascii else (self.width * 2, self.height * 4)

    def dot(self, x: int, y: int, style: str = "curve", char: str = "*") -> None:
        """Light the pixel (x, y), y growing downwards; ``char`` is used in ASCII mode."""
        w, h = self.px
        if not (0 <= x < w and 0 <= y < h):
            return
        if self.ascii:
            self._chars[y][x] = char
            self._style[y][x] = style
            return
        col, row = x // 2, y // 4
        self._dots[row][col] |= _BRAILLE_BITS[y % 4][x % 2]
        self._style[row][col] = style

    def line(self, x0: float, y0: float, x1: float, y1: float, style: str = "curve",
             char: str = "*", dashed: bool | tuple[int, int] = False, phase: int = 0) -> int:
        """Join two pixels. ``dashed`` draws ``on`` samples then skips ``off`` ((3, 3) for
        True); ``phase`` continues the pattern from the previous segment, and the new phase is
        returned, so a curve of many short segments is dashed along its whole length."""
        on, off = (3, 3) if dashed is True else (dashed or (1, 0))
        steps = max(1, int(max(abs(x1 - x0), abs(y1 - y0)) * 2))
        for i in range(steps + 1):
            if off and (phase + i) % (on + off) >= on:
                continue
            t = i / steps
            self.dot(round(x0 + (x1 - x0) * t), round(y0 + (y1 - y0) * t), style, char)
        return phase + steps

    def cell(self, col: int, row: int, char: str, style: str = "text") -> None:
        """Write a whole character cell (text, a marker, a shade)."""
        if 0 <= col < self.width and 0 <= row < self.height:
            self._chars[row][col] = char
            self._dots[row][col] = 0
            self._style[row][col] = style

    def frame(self) -> Frame:
        f = Frame.blank(self.width, self.height)
        for r in range(self.height):
            for c in range(self.width):
                if self._chars[r][c]:
                    f.rows[r][c] = self._chars[r][c]
                elif self._dots[r][c]:
                    f.rows[r][c] = chr(0x2800 + self._dots[r][c])
                f.styles[r][c] = self._style[r][c]
        return f


def nice_limits(lo: float, hi: float) -> tuple[float, float]:
    """Widen [lo, hi] to round numbers (multiples of 1, 2 or 5 times a power of ten)."""
    span = hi - lo
    if span <= 0 or not math.isfinite(span):
        return lo - 1, hi + 1
    raw = span / 4
    power = 10 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 5, 10) if m * power >= raw)
    return math.floor(lo / step) * step, math.ceil(hi / step) * step


def _ticks(lo: float, hi: float) -> tuple[str, str]:
    def short(v: float) -> str:
        if abs(v) >= 1e6:
            text = f"{v / 1e6:.3g}M"
        elif abs(v) >= 1e4:
            text = f"{v / 1e3:.3g}k"
        elif abs(v) >= 100:
            text = f"{v:.0f}"
        else:
            text = f"{v:.3g}"
        return text.replace("-", "−")

    return short(lo), short(hi)


@dataclass
class Series:
    """One curve: points (x, y) joined by lines."""

    xs: Sequence[float]
    ys: Sequence[float]
    style: str = "curve"
    dashed: bool | tuple[int, int] = False  # or an (on, off) pattern of samples
    char: str = "*"
    label: str = ""


@dataclass
class Mark:
    x: float
    y: float
    char: str = "●"
    ascii_char: str = "O"
    style: str = "mark"


@dataclass
class Plot:
    """A 2-D line plot with axes: curves, point marks, vertical bands and reference lines."""

    xlim: tuple[float, float]
    ylim: tuple[float, float]
    width: int = 60
    height: int = 12
    ascii: bool | None = None
    series: list[Series] = field(default_factory=list)
    marks: list[Mark] = field(default_factory=list)
    bands: list[tuple[float, float, str]] = field(default_factory=list)  # x0, x1, style
    #: shaded regions between two curves over the same xs: (xs, lower ys, upper ys, style)
    fills: list[tuple[Sequence[float], Sequence[float], Sequence[float], str]] = field(
        default_factory=list)
    vlines: list[tuple[float, str]] = field(default_factory=list)
    hlines: list[tuple[float, str]] = field(default_factory=list)
    xlabel: str = ""
    ylabel: str = ""
    yticks: bool = True

    def add(self, xs: Sequence[float], ys: Sequence[float], **kw) -> Plot:
        self.series.append(Series(list(xs), list(ys), **kw))
        return self

    def add_function(self, fn: Callable[[float], float], samples: int = 0, **kw) -> Plot:
        n = samples or self.width * 2
        x0, x1 = self.xlim
        xs = [x0 + (x1 - x0) * i / (n - 1) for i in range(n)]
        return self.add(xs, [fn(x) for x in xs], **kw)

    def margin(self) -> int:
        """Columns taken by the y tick labels and the axis."""
        lo_y, hi_y = _ticks(*self.ylim) if self.yticks else ("", "")
        return max(len(lo_y), len(hi_y), len(self.ylabel)) + 1

    def fit_aspect(self, xcenter: float = 0.0) -> Plot:
        """Set ``xlim`` around ``xcenter`` so one unit is as long across as it is up (circles stay
        round): a braille dot is square, an ASCII cell is twice as tall as it is wide."""
        plot_w = max(8, self.width - self.margin())
        plot_h = max(3, self.height - 2)
        if ascii_mode(self.ascii):
            px_w, px_h, cell_aspect = plot_w, plot_h, 2.0
        else:
            px_w, px_h, cell_aspect = plot_w * 2, plot_h * 4, 1.0
        yspan = self.ylim[1] - self.ylim[0]
        xspan = yspan * (px_w - 1) / ((px_h - 1) * cell_aspect)
        self.xlim = (xcenter - xspan / 2, xcenter + xspan / 2)
        return self

    def render(self) -> Frame:
        use_ascii = ascii_mode(self.ascii)
        lo_y, hi_y = _ticks(*self.ylim) if self.yticks else ("", "")
        margin = max(len(lo_y), len(hi_y), len(self.ylabel)) + 1
        plot_w = max(8, self.width - margin)
        plot_h = max(3, self.height - 2)
        canvas = Canvas(plot_w, plot_h, ascii=use_ascii)
        pw, ph = canvas.px
        (x0, x1), (y0, y1) = self.xlim, self.ylim

        def to_px(x: float, y: float) -> tuple[float, float]:
            px = (x - x0) / (x1 - x0) * (pw - 1) if x1 != x0 else 0.0
            py = (y1 - y) / (y1 - y0) * (ph - 1) if y1 != y0 else ph / 2
            return px, py

        for bx0, bx1, style in self.bands:
            c0 = int(max(0.0, to_px(max(bx0, x0), 0)[0]) / (pw / plot_w))
            c1 = int(min(pw - 1.0, to_px(min(bx1, x1), 0)[0]) / (pw / plot_w))
            for c in range(c0, c1 + 1):
                canvas.cell(c, plot_h - 1, "-" if use_ascii else "▁", style)
        for xs, lows, highs, style in self.fills:
            # every other pixel row between the two curves: a texture lighter than any line
            for i in range(len(xs) - 1):
                a, b = to_px(xs[i], lows[i]), to_px(xs[i + 1], lows[i + 1])
                top_a, top_b = to_px(xs[i], highs[i])[1], to_px(xs[i + 1], highs[i + 1])[1]
                for px in range(round(a[0]), round(b[0]) + 1):
                    t = 0.0 if b[0] == a[0] else (px - a[0]) / (b[0] - a[0])
                    bottom = a[1] + (b[1] - a[1]) * t
                    top = top_a + (top_b - top_a) * t
                    for py in range(max(0, round(top)), min(ph - 1, round(bottom)) + 1):
                        if (py + px) % 2 == 0:
                            canvas.dot(px, py, style, ":")
        for yv, style in self.hlines:
            if y0 <= yv <= y1:
                _, py = to_px(x0, yv)
                canvas.line(0, py, pw - 1, py, style=style, char=".", dashed=True)
        for xv, style in self.vlines:
            if x0 <= xv <= x1:
                px, _ = to_px(xv, y0)
                canvas.line(px, 0, px, ph - 1, style=style, char=":", dashed=True)
        for s in self.series:
            prev, phase = None, 0
            for x, y in zip(s.xs, s.ys, strict=True):
                if not (math.isfinite(x) and math.isfinite(y)):
                    prev = None
                    continue
                yc = min(max(y, y0 - (y1 - y0)), y1 + (y1 - y0))  # keep lines sane off-scale
                cur = to_px(x, yc)
                if prev is not None:
                    phase = canvas.line(*prev, *cur, style=s.style, char=s.char,
                                        dashed=s.dashed, phase=phase)
                else:
                    canvas.dot(round(cur[0]), round(cur[1]), s.style, s.char)
                prev = cur
        for m in self.marks:
            if x0 <= m.x <= x1 and y0 <= m.y <= y1:
                px, py = to_px(m.x, m.y)
                scale_x, scale_y = (1, 1) if use_ascii else (2, 4)
                canvas.cell(round(px) // scale_x, round(py) // scale_y,
                            m.ascii_char if use_ascii else m.char, m.style)
        inner = canvas.frame()
        frame = Frame.blank(margin + plot_w, plot_h + 2)
        frame.put(0, 0, hi_y.rjust(margin - 1), "label")
        frame.put(0, plot_h - 1, lo_y.rjust(margin - 1), "label")
        if self.ylabel and plot_h > 4:
            frame.put(0, plot_h // 2, self.ylabel.rjust(margin - 1), "label")
        vbar, hbar, corner = ("|", "-", "+") if use_ascii else ("│", "─", "└")
        for r in range(plot_h):
            frame.put(margin - 1, r, vbar, "axis")
            for c in range(plot_w):
                frame.rows[r][margin + c] = inner.rows[r][c]
                frame.styles[r][margin + c] = inner.styles[r][c]
        frame.put(margin - 1, plot_h, corner + hbar * plot_w, "axis")
        lo_x, hi_x = _ticks(*self.xlim)
        frame.put(margin, plot_h + 1, lo_x, "label")
        frame.put(margin + plot_w - len(hi_x), plot_h + 1, hi_x, "label")
        if self.xlabel:
            mid = margin + (plot_w - len(self.xlabel)) // 2
            frame.put(max(margin + len(lo_x) + 1, mid), plot_h + 1, self.xlabel, "label")
        return frame


def bars(labels: Sequence[str], values: Sequence[float], width: int = 40, vmax: float | None = None,
         ascii: bool | None = None, style: str = "bar", decimals: int = 3,
         highlight: int | None = None) -> Frame:
    """Horizontal bars, one row each: label, bar scaled to ``vmax``, value."""
    use_ascii = ascii_mode(ascii)
    vmax = vmax if vmax is not None else max([abs(v) for v in values] + [1e-12])
    lw = max(len(label) for label in labels) if labels else 0
    numbers = [f"{v:.{decimals}f}".replace("-", "−") for v in values]
    nw = max(len(n) for n in numbers) if numbers else 0
    bar_w = max(4, width - lw - nw - 3)
    frame = Frame.blank(lw + bar_w + nw + 3, len(labels))
    for r, (label, v, num) in enumerate(zip(labels, values, numbers, strict=True)):
        frame.put(0, r, label.rjust(lw), "label")
        filled = max(0.0, min(1.0, v / vmax if vmax else 0.0)) * bar_w
        whole = int(filled)
        st = "mark" if highlight == r else style
        if use_ascii:
            frame.put(lw + 1, r, "#" * whole, st)
        else:
            frame.put(lw + 1, r, "█" * whole, st)
            part = int(round((filled - whole) * 8))
            if part and whole < bar_w:
                frame.put(lw + 1 + whole, r, _EIGHTHS[part], st)
        frame.put(lw + bar_w + 2, r, num, "text")
    return frame


_ARROWS_UNICODE = "→↗↑↖←↙↓↘"
_ARROWS_ASCII = ">/^\\<\\v/"


def arrow_head(dx: float, dy: float, ascii: bool | None = None) -> str:
    """The arrow glyph closest to the direction (dx, dy), with dy pointing up."""
    chars = _ARROWS_ASCII if ascii_mode(ascii) else _ARROWS_UNICODE
    octant = round(math.atan2(dy, dx) / (math.pi / 4)) % 8
    return chars[octant]


def shade(value: float, ascii: bool | None = None) -> str:
    """A shading character for a value in [0, 1] (darker = higher)."""
    chars = _SHADES_ASCII if ascii_mode(ascii) else _SHADES_UNICODE
    v = max(0.0, min(1.0, value))
    return chars[min(len(chars) - 1, int(v * (len(chars) - 1) + 0.5))]


def field_plot(fn: Callable[[float, float], float], xlim: tuple[float, float],
               ylim: tuple[float, float], width: int, height: int,
               ascii: bool | None = None) -> tuple[Frame, Callable[[float, float], tuple[int, int]]]:
    """Shade a scalar field f(x, y) over a grid of cells; returns the frame and a cell locator."""
    values = []
    for r in range(height):
        y = ylim[1] - (ylim[1] - ylim[0]) * (r + 0.5) / height
        values.append([fn(xlim[0] + (xlim[1] - xlim[0]) * (c + 0.5) / width, y)
                       for c in range(width)])
    flat = [v for row in values for v in row]
    lo, hi = min(flat), max(flat)
    frame = Frame.blank(width, height)
    for r, row in enumerate(values):
        for c, v in enumerate(row):
            frame.put(c, r, shade((v - lo) / (hi - lo) if hi > lo else 0.0, ascii), "field")

    def locate(x: float, y: float) -> tuple[int, int]:
        col = int((x - xlim[0]) / (xlim[1] - xlim[0]) * width)
        row = int((ylim[1] - y) / (ylim[1] - ylim[0]) * height)
        return col, row

    return frame, locate


def sparkline(values: Sequence[float], width: int = 40, ascii: bool | None = None) -> str:
    """A one-line summary of a series (downsampled to ``width`` by averaging)."""
    if not values:
        return ""
    chars = " .-=+*#" if ascii_mode(ascii) else "▁▂▃▄▅▆▇█"
    n = len(values)
    buckets = [values[i * n // width:(i + 1) * n // width] or [values[min(n - 1, i * n // width)]]
               for i in range(min(width, n))]
    means = [sum(b) / len(b) for b in buckets]
    lo, hi = min(means), max(means)
    span = hi - lo or 1.0
    return "".join(chars[int((m - lo) / span * (len(chars) - 1))] for m in means)


def stack(*frames: Frame) -> Frame:
    """Frames one above the other (left-aligned)."""
    width = max(f.width for f in frames)
    out = Frame.blank(width, sum(len(f.rows) for f in frames))
    row = 0
    for f in frames:
        for r in range(len(f.rows)):
            for c in range(f.width):
                out.rows[row][c] = f.rows[r][c]
                out.styles[row][c] = f.styles[r][c]
            row += 1
    return out
