"""Chapter 4: GAE's λ on one episode, from one-step TD (λ = 0) to Monte Carlo (λ = 1)."""

from __future__ import annotations

import calculators as calc
from calculators.derivation import fmt
from calculators.scenes import GAE_GAMMA, GAE_REWARDS
from tutor.render.plot import Mark, Plot, nice_limits
from tutor.tui.widgets.sims._common import PLOT_WIDTH, SimBase, glyph
from tutor.tui.widgets.slider import Slider

LAMBDAS = (0.0, 0.25, 0.5, 0.7, 0.8, 0.9, 0.95, 1.0)


class GaeLambdaSim(SimBase):
    """Slide λ: the advantages Â_t move from the TD errors δ_t to the Monte Carlo G_t − V(s_t)."""

    slug = "gae-lambda"
    title = "GAE from TD to Monte Carlo"

    def sliders(self) -> list[Slider]:
        return [Slider("λ", 0.5, values=LAMBDAS, id="lam")]

    @property
    def lam(self) -> float:
        return self.query_one("#lam", Slider).value

    def derivation(self):
        return calc.gae_lambda(self.lam)

    def state(self) -> dict:
        d = self.derivation()
        return {"lam": self.lam, "advantages": d.value("advantages"), "td": d.value("td"),
                "mc": d.value("mc"), "adv_0": d.value("adv_0"), "weights": d.value("weights")}

    def redraw(self) -> None:
        d = self.derivation()
        ts = list(range(len(GAE_REWARDS)))
        now, td, mc = d.value("advantages"), d.value("td"), d.value("mc")
        everything = now + td + mc
        plot = Plot(xlim=(0.0, ts[-1]), ylim=nice_limits(min(0.0, *everything), max(everything)),
                    width=PLOT_WIDTH, height=9, xlabel="step t", ylabel="Â")
        if min(everything) < 0:
            plot.hlines.append((0.0, "axis"))
        plot.add(ts, td, style="curve2", dashed=(1, 3), char=".")
        plot.add(ts, mc, style="dashed", dashed=True, char="-")
        plot.add(ts, now, style="curve", char="*")
        plot.marks += [Mark(t, a, "●", "O", "mark") for t, a in zip(ts, now, strict=True)]
        legend = glyph("solid ●: Â at this λ · dotted: λ = 0, TD δ · dashed: λ = 1, G − V",
                       "* O: A at this lambda | . lambda=0, TD | - lambda=1, G - V")
        weights = ", ".join(f"{w:.2f}" for w in d.value("weights"))
        readout = (f"λ = {fmt(self.lam)}, γ = {fmt(GAE_GAMMA)}: Â₀ = {fmt(d.value('adv_0'))} "
                   f"(TD {fmt(td[0])}, Monte Carlo {fmt(mc[0])}); reward only at the last step. "
                   f"Weights (γλ)ᵏ of δ₀…δ₅ in Â₀: {weights}; it looks about "
                   f"{d.step('horizon').display} steps ahead.")
        self.show(plot.render(), readout, legend)
