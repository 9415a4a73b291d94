"""Chapter 7: the temperature dial. softmax(Q/α) over three actions, its entropy H and the bonus αH."""

from __future__ import annotations

import calculators as calc
from calculators.derivation import fmt
from calculators.scenes import TEMPERATURE_VALUES
from tutor.render.figures import probability_bars, stack
from tutor.render.plot import bars
from tutor.tui.widgets.sims._common import PLOT_WIDTH, SimBase
from tutor.tui.widgets.slider import Slider

ALPHAS = (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0)


class TemperatureSim(SimBase):
    """Slide α: cold makes the policy greedy, hot makes it uniform; H and αH follow."""

    slug = "temperature"
    title = "the temperature dial"

    def sliders(self) -> list[Slider]:
        return [Slider("temperature α", 0.5, values=ALPHAS, id="alpha")]

    @property
    def alpha(self) -> float:
        return self.query_one("#alpha", Slider).value

    def derivation(self):
        return calc.temperature_policy(self.alpha)

    def state(self) -> dict:
        d = self.derivation()
        return {"alpha": self.alpha, "probs": d.value("probs"), "entropy": d.value("entropy"),
                "bonus": d.value("bonus")}

    def redraw(self) -> None:
        d = self.derivation()
        probs = d.value("probs")
        labels = [f"π(a{i + 1}), Q = {fmt(q)}" for i, q in enumerate(TEMPERATURE_VALUES)]
        best = probs.index(max(probs))
        top = probability_bars(probs, labels=labels, width=PLOT_WIDTH, highlight=best)
        h, h_max = d.value("entropy"), d.value("max_entropy")
        gauge = bars(["entropy H (of ln 3)"], [h], width=PLOT_WIDTH, vmax=h_max, style="curve2",
                     decimals=4)
        readout = (f"α = {fmt(self.alpha)}: H = {fmt(h)} nats of at most ln 3 = {fmt(h_max)}, "
                   f"bonus αH = {fmt(d.value('bonus'))}. Policy {d.value('shape')}.")
        self.show(stack(top, gauge), readout)
