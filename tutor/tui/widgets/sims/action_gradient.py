"""Chapter 6: the critic's landscape over a 2-D action, the arrow ∇aQ, and the actor stepping along it."""

from __future__ import annotations

import math

from textual.binding import Binding

from calculators.critic import action_grad, quadratic_q
from calculators.derivation import fmt
from tutor.render.plot import Frame, arrow_head, field_plot
from tutor.tui.widgets.sims._common import SimBase, glyph
from tutor.tui.widgets.slider import Slider

TARGET = (0.5, 0.3)
CURVATURE = (2.0, 1.0)
START = (-1.5, -0.7)
#: a1 spans twice a2 and a cell is twice as tall as wide: 40x10 cells keep distances true.
XLIM, YLIM = (-2.0, 2.0), (-1.0, 1.0)
FIELD_W, FIELD_H = 40, 10
RATES = (0.05, 0.1, 0.25, 0.5, 0.75, 1.0)


class ActionGradientSim(SimBase):
    """s moves the action one actor step a ← a + η∇aQ; the readout puts analytic and numeric side by side."""

    slug = "action-gradient"
    title = "the critic's action gradient"
    side_by_side = True

    BINDINGS = [
        Binding("s", "step", "Actor step", id="actiongrad.step"),
        Binding("r", "reset", "Reset", id="actiongrad.reset"),
    ]

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.path: list[tuple[float, float]] = [START]

    def sliders(self) -> list[Slider]:
        return [Slider("step size η", 0.25, values=RATES, id="lr")]

    @property
    def lr(self) -> float:
        return self.query_one("#lr", Slider).value

    @property
    def action(self) -> tuple[float, float]:
        return self.path[-1]

    def derivation(self):
        return action_grad(self.action, TARGET, CURVATURE, lr=self.lr)

    def action_step(self) -> None:
        self.path.append(tuple(self.derivation().value("next_action")))
        self.changed()

    def action_reset(self) -> None:
        self.path = [START]
        self.changed()

    def state(self) -> dict:
        d = self.derivation()
        return {"action": self.action, "lr": self.lr, "q": d.value("q_value"),
                "analytic": d.value("analytic"), "finite_difference": d.value("finite_difference"),
                "steps": len(self.path) - 1}

    def _field(self, grad: list[float]) -> Frame:
        def q(x: float, y: float) -> float:
            return quadratic_q((x, y), TARGET, CURVATURE)

        frame, locate = field_plot(q, XLIM, YLIM, FIELD_W, FIELD_H)

        def put(x: float, y: float, char: str, style: str) -> None:
            col, row = locate(x, y)
            if 0 <= col < FIELD_W and 0 <= row < FIELD_H:
                frame.put(col, row, char, style)

        ax, ay = self.action
        norm = math.hypot(*grad)
        if norm > 1e-9:
            # The arrow is drawn 0.8 long whatever |∇aQ|; its length is in the readout.
            ux, uy = grad[0] / norm, grad[1] / norm
            for i in range(1, 8):
                put(ax + 0.1 * i * ux, ay + 0.1 * i * uy, glyph("·", "."), "curve2")
            put(ax + 0.8 * ux, ay + 0.8 * uy, arrow_head(ux, uy), "curve2")
        for x, y in self.path[:-1]:
            put(x, y, glyph("•", "x"), "curve")
        put(*TARGET, glyph("★", "X"), "good")
        put(ax, ay, glyph("●", "O"), "mark")
        return frame

    def redraw(self) -> None:
        d = self.derivation()
        grad, fd = d.value("analytic"), d.value("finite_difference")
        lines = [f"a = {fmt(self.action)}",
                 f"Q(s,a) = {fmt(d.value('q_value'))} · steps: {len(self.path) - 1}",
                 "",
                 "∇aQ      analytic   central diff.",
                 f"∂Q/∂a1   {fmt(grad[0]):>8}   {fmt(fd[0]):>8}",
                 f"∂Q/∂a2   {fmt(grad[1]):>8}   {fmt(fd[1]):>8}",
                 f"largest gap {d.step('max_difference').display}",
                 "",
                 f"next: a + η∇aQ = {fmt(d.value('next_action'))}",
                 f"      Q there = {fmt(d.value('q_next'))}"]
        legend = glyph("brighter = higher Q · ● actor's a · → ∇aQ · • path · ★ best a*",
                       "denser = higher Q | O actor's a | > grad | x path | X best a*")
        self.show(self._field(grad), "\n".join(lines), legend)
