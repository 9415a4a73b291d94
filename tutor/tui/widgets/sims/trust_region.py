"""Chapter 3: TRPO's steps on a shaded return surface: the surrogate's best point on the circle
where the quadratic KL estimate is δ, then the backtracking line search on the exact KL."""

from __future__ import annotations

import math

from textual.binding import Binding

import calculators as calc
from calculators.derivation import fmt
from calculators.scenes import MAX_BACKTRACKS, SURFACE_PEAK, SURFACE_START, kl_boundary
from tutor.render.plot import Frame, field_plot
from tutor.tui.widgets.sims._common import SimBase, glyph
from tutor.tui.widgets.slider import Slider

DELTAS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.8)
#: θ1 spans twice θ2 and a cell is twice as tall as wide, so 40x10 cells keep the circle round.
XLIM, YLIM = (-3.0, 3.0), (-1.5, 1.5)
FIELD_W, FIELD_H = 40, 10


class TrustRegionSim(SimBase):
    """s takes TRPO's step (proposal, then line search); b shows each backtrack; r starts again."""

    slug = "trust-region"
    title = "trust region on a return surface"
    side_by_side = True

    BINDINGS = [
        Binding("s", "step", "Step", id="trust.step"),
        Binding("b", "backtracks", "Backtracks", id="trust.backtracks",
                tooltip="show each line-search candidate's KL and gain"),
        Binding("r", "reset", "Reset", id="trust.reset"),
    ]

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.path: list[tuple[float, float]] = [SURFACE_START]
        self.last = None  # the Derivation of the last step taken
        self.show_backtracks = False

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

    def action_backtracks(self) -> None:
        self.show_backtracks = not self.show_backtracks
        self.changed()

    def action_reset(self) -> None:
        self.path = [SURFACE_START]
        self.last = None
        self.changed()

    def backtracks(self) -> list[tuple]:
        """The last step's line-search candidates: (j, cʲ, KL, J gain, accepted)."""
        if self.last is None or not self.last.tables:
            return []
        return list(self.last.tables[0].values)

    def state(self) -> dict:
        out = {"delta": self.delta, "theta": self.theta, "steps": len(self.path) - 1,
               "j": calc.surface_return(*self.theta), "show_backtracks": self.show_backtracks}
        if self.last is not None:
            out |= {"predicted": self.last.value("predicted"), "true": self.last.value("true"),
                    "verdict": self.last.value("verdict"),
                    "backtracks": self.last.value("backtracks"),
                    "candidates": self.backtracks()}
        return out

    def _field(self) -> Frame:
        frame, locate = field_plot(calc.surface_return, XLIM, YLIM, FIELD_W, FIELD_H)
        radius = math.sqrt(2 * self.delta)

        circle: set[tuple[int, int]] = set()

        def put(x: float, y: float, char: str, style: str, spare: bool = False) -> None:
            col, row = locate(x, y)
            if 0 <= col < FIELD_W and 0 <= row < FIELD_H and not (spare and (col, row) in circle):
                frame.put(col, row, char, style)

        cx, cy = self.theta
        for i in range(72):
            t = 2 * math.pi * i / 72
            x, y = cx + radius * math.cos(t), cy + radius * math.sin(t)
            put(x, y, glyph("○", "o"), "curve2")
            circle.add(locate(x, y))
        # the exact KL = δ where it leaves the estimate's circle: inside it up θ2, outside up θ1
        for dx, dy in kl_boundary(self.delta):
            put(cx + dx, cy + dy, glyph("◦", "~"), "curve3", spare=True)
        for x, y in self.path[:-1]:
            put(x, y, glyph("•", "x"), "curve")
        put(*SURFACE_PEAK, glyph("▲", "^"), "good")
        put(cx, cy, glyph("●", "O"), "mark")
        return frame

    def _backtrack_lines(self) -> list[str]:
        rows = self.backtracks()
        lines = [f"line search, δ = {fmt(self.delta)}:", " j  cʲ     exact KL J gain"]
        for j, frac, kl, gain, accepted in rows:
            if accepted:
                mark = glyph("✓", "ok")
            elif kl > self.delta * (1 + 1e-9):
                mark = glyph("✗ KL", "no KL")
            else:
                mark = glyph("✗ J↓", "no J-")
            lines.append(f" {j}  {fmt(frac, digits=3):<6} {fmt(kl, digits=3):<8} "
                         f"{fmt(gain, digits=3):<7} {mark}")
        if rows and not rows[-1][-1]:
            lines.append(f"none of {MAX_BACKTRACKS + 1} accepted: θ stays")
        return lines

    def redraw(self) -> None:
        legend_text = glyph("brighter = higher J · ○ ½‖Δθ‖² = δ · ◦ KL = δ · • path · ● θ · ▲ peak",
                            "denser = higher J | o est.KL=delta | ~ KL=delta | x path | O theta|^ peak")
        j = calc.surface_return(*self.theta)
        lines = [f"δ = {fmt(self.delta)}, radius √(2δ) = {fmt(math.sqrt(2 * self.delta))}",
                 f"θ = {fmt(self.theta)}",
                 f"J(θ) = {fmt(j)} · steps: {len(self.path) - 1}"]
        if self.last is None:
            lines += ["", "s: step to the surrogate's best", "point on ½‖Δθ‖² = δ, then the",
                      "line search on the exact KL;", "b: each candidate's KL and gain"]
        elif self.show_backtracks:
            lines = lines[:1] + self._backtrack_lines()
        else:
            d = self.last
            n = d.value("backtracks")
            lines += ["last step:",
                      f"  full step's KL = {fmt(d.value('full_kl'))}",
                      f"  full step's J = {fmt(d.value('full_true'))}",
                      f"  backtracks: {n}, took {fmt(d.value('fraction'))}×",
                      f"  predicted J = {fmt(d.value('predicted'))}",
                      f"  true J      = {fmt(d.value('true'))}",
                      f"→ {d.value('verdict')} (b: backtracks)"]
        self.show(self._field(), "\n".join(lines), legend_text)
