"""Chapter 0: the cliff. The true return along the gradient, its tangent line, and a step-size slider."""

from __future__ import annotations

import calculators as calc
from calculators.derivation import fmt
from tutor.render.plot import Mark, Plot, nice_limits
from tutor.tui.widgets.sims._common import PLOT_WIDTH, SimBase, glyph
from tutor.tui.widgets.slider import Slider

STEP_MAX = 2.0


class CliffSim(SimBase):
    """Move the step size; the readout compares the tangent's promise with the true return."""

    slug = "cliff"
    title = "one step along the gradient"

    def sliders(self) -> list[Slider]:
        return [Slider("step size s", 0.2, 0.0, STEP_MAX, 0.05, id="step")]

    @property
    def step_size(self) -> float:
        return self.query_one("#step", Slider).value

    def derivation(self):
        return calc.cliff(self.step_size)

    def state(self) -> dict:
        d = self.derivation()
        return {"step": self.step_size, "promised": d.value("promised"), "true": d.value("true"),
                "verdict": d.value("verdict")}

    def redraw(self) -> None:
        d = self.derivation()
        s = self.step_size
        j0, slope = d.value("j0"), d.value("slope")
        # The tangent runs off the top past s ≈ 1.5; the readout still gives its value.
        plot = Plot(xlim=(0.0, STEP_MAX), ylim=nice_limits(calc.cliff_return(STEP_MAX), 3.5),
                    width=PLOT_WIDTH, height=9, xlabel="step size s", ylabel="J")
        plot.bands.append((d.value("cliff_at"), STEP_MAX, "bad"))
        plot.add_function(lambda x: j0 + x * slope, style="dashed", dashed=True, char=".")
        plot.add_function(calc.cliff_return, samples=PLOT_WIDTH * 4, style="curve", char="*")
        plot.vlines.append((s, "axis"))
        plot.marks.append(Mark(s, d.value("promised"), "○", "o", "curve2"))
        plot.marks.append(Mark(s, d.value("true"), "●", "O", "mark"))
        text = glyph("solid: true J(s) · dashed: tangent · ○ promise · ● landing · ▁ cliff",
                     "* true J(s) | . tangent | o promise | O landing | - cliff")
        kept = d.value("kept")
        readout = (f"s = {fmt(s)} · promised J(0)+s·J′(0) = {fmt(d.value('promised'))} · "
                   f"true J(s) = {fmt(d.value('true'))} · gain kept {fmt(100 * kept, 0)}% "
                   f"→ {d.value('verdict')}")
        self.show(plot.render(), readout, text)
