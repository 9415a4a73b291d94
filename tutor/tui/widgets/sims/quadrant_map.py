"""Chapter 8: the 2x2 map (on/off-policy × stochastic/deterministic), moved through with arrows."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.widgets import Static

import calculators as calc
from calculators.scenes import QUADRANT_DATA, QUADRANT_POLICY
from tutor.render.plot import ascii_mode
from tutor.tui.widgets.base import Interactive

CELL_W = 26


class QuadrantMapSim(Interactive):
    """Arrows (h/j/k/l) pick a cell, a picks an algorithm in it, Enter or space explains."""

    kind = "sim"
    slug = "map"
    title = "the 2x2 map"

    BINDINGS = [
        Binding("left,h", "move(0, -1)", "←", id="map.left", show=False),
        Binding("right,l", "move(0, 1)", "→", id="map.right", show=False),
        Binding("up,k", "move(-1, 0)", "↑", id="map.up", show=False),
        Binding("down,j", "move(1, 0)", "Move", id="map.down", key_display="←↑↓→"),
        Binding("a", "next_algorithm", "Algorithm", id="map.algorithm"),
        Binding("enter,space", "explain", "Explain", id="map.explain"),
    ]

    DEFAULT_CSS = """
    QuadrantMapSim #grid { height: auto; }
    QuadrantMapSim #explanation { height: auto; min-height: 3; }
    """

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.row, self.col = 0, 0  # row: stochastic/deterministic; col: on/off-policy
        self.algorithm: str | None = None
        self._explanation = "Move with the arrows; Enter explains the cell or the algorithm."

    def compose(self) -> ComposeResult:
        yield Static(id="grid")
        yield Static(id="explanation")

    def on_mount(self) -> None:
        self.redraw()

    @property
    def cell(self) -> tuple[str, str]:
        return QUADRANT_DATA[self.col], QUADRANT_POLICY[self.row]

    def action_move(self, drow: int, dcol: int) -> None:
        self.row = min(max(self.row + drow, 0), 1)
        self.col = min(max(self.col + dcol, 0), 1)
        self.algorithm = None
        self.mark_tried()
        self.redraw()

    def action_next_algorithm(self) -> None:
        names = calc.quadrant_algorithms(*self.cell)
        if not names:
            self.algorithm = None
        elif self.algorithm not in names:
            self.algorithm = names[0]
        else:
            i = names.index(self.algorithm) + 1
            self.algorithm = names[i] if i < len(names) else None
        self.mark_tried()
        self.redraw()

    def action_explain(self) -> None:
        if self.algorithm:
            self._explanation = calc.placement(self.algorithm).meaning
        else:
            d = calc.quadrant(*self.cell)
            self._explanation = f"{d.title}: {d.value('algorithms')}. {d.meaning}"
        self.mark_tried()
        self.redraw()

    def readout(self) -> str:
        return self._explanation

    def state(self) -> dict:
        data, policy = self.cell
        return {"data": data, "policy": policy, "algorithm": self.algorithm,
                "explanation": self._explanation}

    def _cell_lines(self, data: str, policy: str, chosen: bool) -> list[str]:
        names = calc.quadrant_algorithms(data, policy)
        parts = [f"[{n}]" if chosen and n == self.algorithm else n for n in names] or ["(empty)"]
        lines, line = [], ""
        for part in parts:
            piece = part if not line else f"{line}, {part}"
            if len(piece) > CELL_W - 4 and line:
                lines.append(line + ",")
                line = part
            else:
                line = piece
        lines.append(line)
        return (lines + [""])[:2]

    def _grid(self) -> Text:
        plain = ascii_mode()
        h, v, cross, end = ("-", "|", "+", "+") if plain else ("─", "│", "┼", "┤")
        sel_l, sel_r = (">", "<") if plain else ("▶", "◀")
        label_w = 14
        text = Text(" " * label_w + v + "on-policy".center(CELL_W) + v
                    + "off-policy".center(CELL_W) + v)
        for r, policy in enumerate(QUADRANT_POLICY):
            text.append("\n" + h * label_w + cross + h * CELL_W + cross + h * CELL_W + end)
            cells = [self._cell_lines(data, policy, (r, c) == (self.row, self.col))
                     for c, data in enumerate(QUADRANT_DATA)]
            for i in range(2):
                text.append("\n" + (policy.rjust(label_w - 1) + " " if i == 0 else " " * label_w)
                            + v)
                for c, lines in enumerate(cells):
                    chosen = (r, c) == (self.row, self.col)
                    body = lines[i].center(CELL_W - 4)
                    if chosen:
                        body = (f"{sel_l} {body} {sel_r}" if i == 0 else f"  {body}  ")
                        text.append(body, style="reverse bold")
                    else:
                        text.append(f"  {body}  ")
                    text.append(v)
        return text

    def redraw(self) -> None:
        self.query_one("#grid", Static).update(self._grid())
        self.query_one("#explanation", Static).update(Text(self._explanation))
