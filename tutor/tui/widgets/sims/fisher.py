"""Chapter 2: the parameter ball against the policy (Fisher) ellipse, and the two steps on them."""

from __future__ import annotations

import calculators as calc
from calculators.derivation import fmt
from tutor.render.plot import Mark, Plot
from tutor.tui.widgets.sims._common import SimBase, glyph
from tutor.tui.widgets.slider import Slider

ANISOTROPY = (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0)


def _half_height(d) -> float:
    """Fit the picture to the current shapes (the ball, the ellipse and both steps)."""
    return 1.15 * max(d.value("semi_axis_2"), d.value("semi_axis_1"), d.value("radius"))


class FisherEllipseSim(SimBase):
    """An anisotropy slider warps F = diag(k, 1/k); the vanilla and natural steps show their KL."""

    slug = "fisher-ellipse"
    title = "parameter ball vs policy ellipse"
    side_by_side = True

    def sliders(self) -> list[Slider]:
        return [Slider("anisotropy k", 2.0, values=ANISOTROPY, id="anisotropy")]

    @property
    def anisotropy(self) -> float:
        return self.query_one("#anisotropy", Slider).value

    def derivation(self):
        return calc.fisher_ellipse(self.anisotropy)

    def state(self) -> dict:
        d = self.derivation()
        return {"anisotropy": self.anisotropy, "vanilla_step": d.value("vanilla_step"),
                "vanilla_kl": d.value("vanilla_kl"), "natural_step": d.value("natural_step"),
                "natural_kl": d.value("natural_kl")}

    def redraw(self) -> None:
        d = self.derivation()
        h = _half_height(d)
        plot = Plot(xlim=(-1.0, 1.0), ylim=(-h, h), width=32, height=11,
                    yticks=False, xlabel="θ1", ylabel="θ2").fit_aspect(0.0)
        ball = calc.ellipse_points(d.value("radius"), d.value("radius"))
        ellipse = calc.ellipse_points(d.value("semi_axis_1"), d.value("semi_axis_2"))
        plot.add([p[0] for p in ball], [p[1] for p in ball], style="dashed", dashed=True, char=".")
        plot.add([p[0] for p in ellipse], [p[1] for p in ellipse], style="curve", char="*")
        vx, vy = d.value("vanilla_step")
        nx, ny = d.value("natural_step")
        plot.add([0.0, vx], [0.0, vy], style="curve2", char="v")
        plot.add([0.0, nx], [0.0, ny], style="curve3", char="n")
        plot.marks += [Mark(vx, vy, "V", "V", "curve2"), Mark(nx, ny, "N", "N", "curve3"),
                       Mark(0.0, 0.0, "●", "O", "mark")]
        text = glyph("dashed: ball ‖Δθ‖ ≤ √2δ · solid: KL ≤ δ", "... ball | *** KL <= delta")
        delta = d.inputs["delta"]
        readout = (f"F = {d.step('fisher').display}, δ = {fmt(delta)}\n"
                   f"V vanilla step {fmt(d.value('vanilla_step'))}\n"
                   f"  KL = {fmt(d.value('vanilla_kl'))} = {fmt(d.value('kl_ratio'))}×δ\n"
                   f"N natural step {fmt(d.value('natural_step'))}\n"
                   f"  KL = {fmt(d.value('natural_kl'))} = δ\n"
                   f"gain gᵀΔθ: V {fmt(d.value('gain_vanilla'))}, "
                   f"N {fmt(d.value('gain_natural'))}\n"
                   + ("the same step: F = I" if d.inputs["anisotropy"] == 1 else
                      f"V pays {fmt(d.value('kl_ratio'))}× the budget;\nN leans into θ2, the cheap axis"))
        self.show(plot.render(), readout, text)
