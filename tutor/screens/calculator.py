"""The calculator screen: type a calculation as in the chapters, see its derivation line by line."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.widgets import Footer, Input, Static

from chapters.loader import ChapterError, compute, parse_reference
from tutor.screens.base import TutorScreen

#: The calculators with an example each (the lecture's numbers).
EXAMPLES: dict[str, str] = {
    "ratio": "ratio new=0.99 old=0.05",
    "clip": "clip r=1.5 adv=2 eps=0.2",
    "kl": "kl p=0.5,0.5 q=0.9,0.1",
    "entropy": "entropy p=0.9,0.05,0.05 alpha=0.2",
    "returns": "returns rewards=1,0,1 values=0.5,0.4,0.3 gamma=0.99 lam=0.95",
    "npg": "npg fisher=2,0;0,0.5 grad=1,1 delta=0.01",
    "td3-target": "td3-target r=1 gamma=0.99 q1=10 q2=9",
    "sac-target": "sac-target r=1 gamma=0.99 q1=10 q2=9 alpha=0.2 logp=-1.2",
    "action-grad": "action-grad action=0.2,-0.1 target=0.5,0.3 curvature=1,2",
}


class CalculatorScreen(TutorScreen):
    BINDINGS = [Binding("escape", "app.go_home", "Home", id="calc.home")]

    def __init__(self, start: str = "clip") -> None:
        super().__init__()
        self.start = EXAMPLES.get(start, start)

    def compose(self) -> ComposeResult:
        yield Static(" Calculator · edit the line and press Enter (same syntax as the chapters)",
                     id="title-bar")
        yield Input(value=self.start, id="calc-input")
        yield Static("Kinds: " + ", ".join(EXAMPLES), id="calc-kinds")
        with VerticalScroll(id="calc-output"):
            yield Static("", id="calc-result")
        yield Footer()

    def on_mount(self) -> None:
        self.run_calculation(self.start)
        self.query_one("#calc-input", Input).focus()

    def on_input_submitted(self, event: Input.Submitted) -> None:
        self.run_calculation(event.value)

    def run_calculation(self, text: str) -> None:
        out = self.query_one("#calc-result", Static)
        text = text.strip()
        if text in EXAMPLES:
            text = EXAMPLES[text]
            self.query_one("#calc-input", Input).value = text
        try:
            kind, args, _, _ = parse_reference(text)
            derivation = compute(kind, args)
        except (ChapterError, KeyError, ValueError) as exc:  # a bad line must never crash the tutor
            out.update(Text.assemble(("Can't compute: ", "bold red"), str(exc)))
            return
        out.update(derivation)
