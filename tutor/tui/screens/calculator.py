"""The calculator screen: type a calculation as in the chapters, see its derivation line by line.

Every calculator and every input of ``calculators.registry`` is here, under the names the
chapters use (``logp_new=-0.01``, ``mu_next=0.3``, a flag alone: ``done``); under the derivation,
the inputs of the calculator on the line are listed with their defaults.
"""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.widgets import Footer, Input, Static

from calculators.derivation import Derivation
from calculators.registry import CALCULATORS, Calculator, calculator, line_spelling, parse_line
from tutor.tui.screens.base import TutorScreen
from tutor.tui.widgets.derivation_view import Worked

#: Each calculator with its first example (the lecture's numbers).
EXAMPLES: dict[str, str] = {name: calc.examples[0] for name, calc in CALCULATORS.items()}


def inputs_text(calc: Calculator) -> Text:
    """The inputs of one calculator, one line each: name, what it is, its default."""
    text = Text(f"Inputs of {calc.name}: ", style="bold")
    text.append(line_spelling(calc.summary))
    width = max(len(item.name) for item in calc.inputs)
    for item in calc.inputs:
        text.append(f"\n  {item.name:<{width}}  ", style="bold")
        text.append(line_spelling(item.help))
        if item.required:
            text.append("  required", style="italic")
        elif item.default_text():
            text.append(f"  default {item.default_text()}", style="italic")
        if item.kind.describe:
            text.append(f"  ({item.kind.describe})", style="dim")
    return text


class CalculatorScreen(TutorScreen):

    HELP_TITLE = "the calculator"
    BINDINGS = [
        Binding("escape", "app.go_home", "Home", id="calc.home"),
        # the line keeps the focus, so the derivation scrolls from it
        # priority: the line's own page keys would hide these (it has nothing to page through)
        Binding("pagedown", "scroll_output(1)", "Scroll", id="calc.down", priority=True,
                tooltip="scroll the derivation down (pageup: up)"),
        Binding("pageup", "scroll_output(-1)", "Scroll up", id="calc.up", show=False,
                priority=True, tooltip="scroll the derivation up"),
        Binding("f1", "app.show_help_screen", "Help", id="calc.help"),
    ]

    DEFAULT_CSS = """
    #calc-inputs {
        height: auto;
        margin: 1 0 0 0;
        color: $text-muted;
    }
    """

    def __init__(self, start: str = "clip") -> None:
        super().__init__()
        self.start = EXAMPLES.get(start, start)
        #: the derivation on show, or None after a line that could not be computed
        self.derivation: Derivation | None = None

    def compose(self) -> ComposeResult:
        yield Static(" Calculator · edit the line and press Enter (same syntax as the chapters)",
                     id="title-bar")
        # the example stays on the line to be edited, not selected to be typed over
        yield Input(value=self.start, id="calc-input", select_on_focus=False)
        yield Static("Kinds: " + ", ".join(EXAMPLES) + " · a name alone loads its example",
                     id="calc-kinds")
        with VerticalScroll(id="calc-output"):
            yield Static("", id="calc-result")
            yield Static("", id="calc-inputs")
        yield Footer()

    def on_mount(self) -> None:
        self.run_calculation(self.start)
        self.query_one("#calc-input", Input).focus()

    def action_scroll_output(self, pages: int) -> None:
        output = self.query_one("#calc-output", VerticalScroll)
        if pages > 0:
            output.scroll_page_down(animate=False)
        else:
            output.scroll_page_up(animate=False)

    def on_input_submitted(self, event: Input.Submitted) -> None:
        self.run_calculation(event.value)

    def run_calculation(self, text: str) -> None:
        out = self.query_one("#calc-result", Static)
        listing = self.query_one("#calc-inputs", Static)
        text = text.strip()
        if text in EXAMPLES:
            text = EXAMPLES[text]
            box = self.query_one("#calc-input", Input)
            box.value = text
            box.cursor_position = len(text)  # ready to edit at the end, not mid-line
        self.derivation = None
        try:  # a bad line must never crash the tutor
            name, args = parse_line(text)
            calc = calculator(name)
        except (KeyError, ValueError) as exc:
            listing.update("")
            out.update(Text.assemble(("Can't compute: ", "bold red"), _message(exc)))
            return
        listing.update(inputs_text(calc))
        try:
            self.derivation = calc.run(args)
        except ValueError as exc:
            out.update(Text.assemble(("Can't compute: ", "bold red"), _message(exc)))
            return
        out.update(Worked(self.derivation))  # its steps laid out for the width (wrapping, not cramped)


def _message(exc: Exception) -> str:
    from calculators.checks import CalcInputError

    if isinstance(exc, CalcInputError):
        where = f"{exc.param}: " if exc.param else ""
        return line_spelling(where + exc.rule)
    return line_spelling(str(exc.args[0]) if isinstance(exc, KeyError) else str(exc))
