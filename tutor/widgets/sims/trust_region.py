"""Chapter 3: TRPO's steps on a shaded return surface, each the surrogate's best inside KL ≤ δ."""

from __future__ import annotations

import math

from textual.binding import Binding

import calculators as calc
from calculators.derivation import fmt
from calculators.scenes import SURFACE_PEAK, SURFACE_START
from tutor.plot import Frame, field_plot
from tutor.widgets.sims._common import SimBase, glyph
from tutor.widgets.slider import Slider

DELTAS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.8)
#: θ1 spans twice θ2 and a cell is twice as tall as wide, so 40x10 cells keep the circle round.
XLIM, YLIM = (-3.0, 3.0), (-1.5, 1.5)
FIELD_W, FIELD_H = 40, 10


class TrustRegionSim(SimBase):
    """s takes TRPO's step inside the circle KL ≤ δ; the path stays drawn; r starts again."""

    slug = "trust-region"
    title = "trust region on a return surface"
    side_by_side = True

    BINDINGS = [
        Binding("s", "step", "Step", id="trust.step"),
        Binding("r", "reset", "Reset", id="trust.reset"),
    ]

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.path: list[tuple[float, float]] = [SURFACE_START]
        self.last = None  # the Derivation of the last step taken

    def sliders(self) -> list[Slider]:
        return [Slider("δ", 0.05, values=DELTAS, id="delta")]

    @property
    def delta(self) -> float:
        return self.query_one("#delta", Slider).value

    @property
    def theta(self) -> tuple[float, float]:
        return self.path[-1]

    def action_step(self) -> None:
        self.last = calc.trust_region_step(self.theta, self.delta)
        self.path.append(tuple(self.last.value("new_theta")))
        self.changed()

    def action_reset(self) -> None:
        self.path = [SURFACE_START]
        self.last = None
        self.changed()

    def state(self) -> dict:
        out = {"delta": self.delta, "theta": self.theta, "steps": len(self.path) - 1,
               "j": calc.surface_return(*self.theta)}
        if self.last is not None:
            out |= {"predicted": self.last.value("predicted"), "true": self.last.value("true"),
                    "verdict": self.last.value("verdict")}
        return out

    def _field(self) -> Frame:
        frame, locate = field_plot(calc.surface_return, XLIM, YLIM, FIELD_W, FIELD_H)
        radius = math.sqrt(2 * self.delta)

        def put(x: float, y: float, char: str, style: str) -> None:
            col, row = locate(x, y)
            if 0 <= col < FIELD_W and 0 <= row < FIELD_H:
                frame.put(col, row, char, style)

        cx, cy = self.theta
        for i in range(72):
            t = 2 * math.pi * i / 72
            put(cx + radius * math.cos(t), cy + radius * math.sin(t), glyph("○", "o"), "curve2")
        for x, y in self.path[:-1]:
            put(x, y, glyph("•", "x"), "curve")
        put(*SURFACE_PEAK, glyph("▲", "^"), "good")
        put(cx, cy, glyph("●", "O"), "mark")
        return frame

    def redraw(self) -> None:
        legend_text = glyph("brighter = higher J · ○ KL ≤ δ · • path · ● θ · ▲ peak",
                            "denser = higher J | o KL<=delta | x path | O theta | ^ peak")
        j = calc.surface_return(*self.theta)
        lines = [f"δ = {fmt(self.delta)}, radius √(2δ) = {fmt(math.sqrt(2 * self.delta))}",
                 f"θ = {fmt(self.theta)}",
                 f"J(θ) = {fmt(j)} · steps: {len(self.path) - 1}"]
        if self.last is None:
            lines += ["", "s: TRPO's step, the surrogate's", "best point inside the circle"]
        else:
            d = self.last
            lines += ["last step:",
                      f"  predicted J = {fmt(d.value('predicted'))}",
                      f"  true J      = {fmt(d.value('true'))}",
                      f"  best in circle = {fmt(d.value('best_inside'))}",
                      f"→ {d.value('verdict')}"]
            if d.value("verdict") == "overshot":
                lines.append(f"  J fell: δ = {fmt(self.delta)} is too big here")
        self.show(self._field(), "\n".join(lines), legend_text)
