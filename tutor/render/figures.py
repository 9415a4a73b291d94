"""The pictures behind `tutor calc --plot` and the TUI's simulations, built from calculators' numbers.

Each function returns a ``tutor.render.plot.Frame``; the CLI prints it, the TUI's widgets show it.
"""

from __future__ import annotations

from collections.abc import Sequence

import calculators as calc
from tutor.render.plot import Frame, Mark, Plot, bars, nice_limits, stack  # noqa: F401


def clip_figure(rs: Sequence[float], adv: float, eps: float = 0.2, width: int = 60,
                height: int = 12, ascii: bool | None = None) -> Frame:
    """L_CLIP against r with r·A dashed, the band's edges, and each given r marked."""
    r_hi = max(2.0, max(rs) * 1.15 if rs else 2.0)
    lo_val = min(0.0, adv * r_hi, adv * (1 - eps))
    hi_val = max(0.0, adv * r_hi, adv * (1 + eps))
    plot = Plot(xlim=(0.0, r_hi), ylim=nice_limits(lo_val, hi_val), width=width, height=height,
                ascii=ascii, xlabel="r", ylabel="L")
    plot.add_function(lambda r: r * adv, style="dashed", dashed=True, char=".")
    plot.add_function(lambda r: calc.clipped_objective(r, adv, eps), style="curve", char="*")
    plot.vlines += [(1 - eps, "band"), (1 + eps, "band")]
    if adv > 0:
        plot.bands.append((1 + eps, r_hi, "flat"))
    elif adv < 0:
        plot.bands.append((0.0, 1 - eps, "flat"))
    for r in rs:
        plot.marks.append(Mark(r, calc.clipped_objective(r, adv, eps)))
    return plot.render()


def ratio_figure(r: float, eps: float = 0.2, width: int = 60, ascii: bool | None = None) -> Frame:
    """The ratio r on a number line against the band [1−ε, 1+ε]."""
    r_hi = max(2.0, r * 1.1)
    plot = Plot(xlim=(0.0, r_hi), ylim=(0.0, 1.0), width=width, height=5, ascii=ascii, xlabel="r",
                yticks=False)
    plot.vlines += [(1 - eps, "band"), (1 + eps, "band"), (1.0, "axis")]
    plot.bands.append((1 - eps, 1 + eps, "good"))
    inside = 1 - eps <= r <= 1 + eps
    plot.marks.append(Mark(r, 0.5, style="good" if inside else "bad"))
    return plot.render()


def probability_bars(probs: Sequence[float], labels: Sequence[str] | None = None, width: int = 50,
                     ascii: bool | None = None, highlight: int | None = None) -> Frame:
    """One bar per action probability, on a common 0..1 scale."""
    labels = list(labels) if labels else [f"a{i + 1}" for i in range(len(probs))]
    return bars(labels, list(probs), width=width, vmax=1.0, ascii=ascii, highlight=highlight)
