"""Chapter 4: PPO's L_CLIP against r with r·A dashed; ε and r sliders, the sign of A toggled."""

from __future__ import annotations

from textual.binding import Binding

import calculators as calc
from calculators.derivation import fmt
from tutor.render.plot import Mark, Plot, nice_limits
from tutor.tui.widgets.sims._common import PLOT_WIDTH, SimBase, glyph
from tutor.tui.widgets.slider import Slider

R_MAX = 2.0
ADVANTAGE = 2.0


class ClipCurveSim(SimBase):
    """The flat (zero-gradient) stretch is underlined and named; a flips the advantage's sign."""

    slug = "clip-curve"
    title = "the clipped objective"

    BINDINGS = [Binding("a", "flip", "Flip A", id="clip.flip")]

    adv = ADVANTAGE

    def sliders(self) -> list[Slider]:
        return [Slider("ratio r", 1.5, 0.1, R_MAX, 0.05, id="r", label_width=7),
                Slider("ε", 0.2, 0.05, 0.5, 0.05, id="eps", label_width=7)]

    @property
    def r(self) -> float:
        return self.query_one("#r", Slider).value

    @property
    def eps(self) -> float:
        return self.query_one("#eps", Slider).value

    def derivation(self):
        return calc.clip_region(self.r, self.adv, self.eps)

    def action_flip(self) -> None:
        self.adv = -self.adv
        self.changed()

    def state(self) -> dict:
        d = self.derivation()
        return {"r": self.r, "adv": self.adv, "eps": self.eps, "loss": d.value("loss"),
                "grad": d.value("grad"), "flat": d.value("flat"),
                "flat_region": (d.value("flat_from"), d.value("flat_to"))}

    def redraw(self) -> None:
        d = self.derivation()
        adv, eps, r = self.adv, self.eps, self.r
        lo_val = min(0.0, adv * R_MAX, adv * (1 - eps))
        hi_val = max(0.0, adv * R_MAX, adv * (1 + eps))
        plot = Plot(xlim=(0.0, R_MAX), ylim=nice_limits(lo_val, hi_val), width=PLOT_WIDTH,
                    height=9, xlabel="ratio r", ylabel="L")
        plot.add_function(lambda x: x * adv, style="dashed", dashed=True, char=".")
        plot.add_function(lambda x: calc.clipped_objective(x, adv, eps), style="curve", char="*")
        plot.vlines += [(d.value("lower"), "band"), (d.value("upper"), "band")]
        plot.bands.append((d.value("flat_from"), min(d.value("flat_to"), R_MAX), "flat"))
        plot.marks.append(Mark(r, d.value("loss")))
        sign = "+" if adv > 0 else "−"
        slope = d.step("grad").display
        state = "flat (zero gradient)" if d.value("flat") else f"slope {slope}"
        readout = (f"A = {sign}{fmt(abs(adv))}, ε = {fmt(eps)}: flat where "
                   f"{d.value('flat_region')}. At r = {fmt(r)}: L = {fmt(d.value('loss'))} "
                   f"({d.value('picked')} term), {state}")
        legend = glyph("solid: L_CLIP · dashed: r·A · ▁ flat region · ⡇ band edges · ● r",
                       "* L_CLIP | . r*A | - flat region | : band edges | O r")
        self.show(plot.render(), readout, legend)
