"""Chapter 3: the importance ratio πnew/πold, and how many times its honest weight a sample carries."""

from __future__ import annotations

from textual.binding import Binding

import calculators as calc
from calculators.derivation import fmt
from tutor.render.figures import probability_bars, ratio_figure, stack
from tutor.tui.widgets.sims._common import PLOT_WIDTH, SimBase, glyph
from tutor.tui.widgets.slider import Slider

PROBS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99)
#: The chapter's two examples, then no change at all: (πold, πnew).
EXAMPLES = ((0.5, 0.9), (0.05, 0.99), (0.5, 0.5))


class RatioSim(SimBase):
    """Two sliders set πold(a|s) and πnew(a|s); x jumps through the chapter's examples."""

    slug = "ratio"
    title = "importance ratio"

    BINDINGS = [Binding("x", "example", "Example", id="ratio.example")]

    _example = 0

    def sliders(self) -> list[Slider]:
        old, new = EXAMPLES[0]
        return [Slider("πnew(a|s)", new, values=PROBS, id="new", label_width=9),
                Slider("πold(a|s)", old, values=PROBS, id="old", label_width=9)]

    @property
    def probs(self) -> tuple[float, float]:
        return self.query_one("#old", Slider).value, self.query_one("#new", Slider).value

    def derivation(self):
        old, new = self.probs
        return calc.ratio(new=new, old=old)

    def action_example(self) -> None:
        self._example = (self._example + 1) % len(EXAMPLES)
        old, new = EXAMPLES[self._example]
        with self.prevent(Slider.Changed):
            self.query_one("#old", Slider).value = old
            self.query_one("#new", Slider).value = new
        self.changed()

    def state(self) -> dict:
        d = self.derivation()
        old, new = self.probs
        return {"old": old, "new": new, "ratio": d.value("ratio"), "inside": d.value("inside")}

    def redraw(self) -> None:
        d = self.derivation()
        old, new = self.probs
        r = d.value("ratio")
        bars = probability_bars([old, new], labels=["πold", "πnew"], width=PLOT_WIDTH)
        line = ratio_figure(r, width=PLOT_WIDTH)
        where = "inside" if d.value("inside") else "outside"
        readout = (f"r = πnew/πold = {fmt(new)} / {fmt(old)} = {fmt(r)}: the sample counts "
                   f"{d.step('weight').display} its honest weight, {where} the band "
                   f"[{fmt(d.value('lower'))}, {fmt(d.value('upper'))}]")
        legend = glyph("▁ the band [1−ε, 1+ε] · ● r", "- the band [1-eps, 1+eps] | O r")
        self.show(stack(bars, line), readout, legend)
