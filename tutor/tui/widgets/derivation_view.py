"""How the UI shows a calculators Derivation: its numbered steps laid out for the width they get.

At 80 columns the Derivation's own Rich grid (label, formula, working, value in columns) squeezes
the working into a narrow column that wraps to three lines while the value stands far right.
Here a step whose columns do not fit becomes one line, ``label: formula = working = value``, that
wraps under its own indent. What is shown is still ``Derivation.lines``'s, as in every rendering;
only the layout follows the width.
"""

from __future__ import annotations

from rich.console import Console, ConsoleOptions, RenderResult
from rich.measure import Measurement
from rich.segment import Segment
from rich.table import Table as RichTable
from rich.text import Text
from textual.widgets import Static

from calculators.derivation import HIGHLIGHT_STYLE, Derivation, Line


def step_text(line: Line) -> Text:
    """One step on one line: ``label: formula = working = value``, the result's value in bold."""
    s = line.step
    text = Text(f"{s.label}: ")
    if s.formula:
        text.append(s.formula, style="italic")
    if line.working:
        text.append(f" = {line.working}")
    text.append(f" = {s.display}", style="bold" if line.is_result else "")
    return text


class Hanging:
    """``prefix`` then ``body``, the body's wrapped lines indented under its first character."""

    def __init__(self, prefix: str, body: Text) -> None:
        self.prefix = prefix
        self.body = body

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        indent = len(self.prefix)
        width = max(10, options.max_width - indent)
        for i, row in enumerate(self.body.wrap(console, width)):
            yield Segment(self.prefix if i == 0 else " " * indent)
            yield from row.render(console)
            yield Segment.line()

    def __rich_measure__(self, console: Console, options: ConsoleOptions) -> Measurement:
        return Measurement(len(self.prefix) + 10, len(self.prefix) + self.body.cell_len)


class WorkedSteps:
    """A Derivation's numbered steps: the aligned grid when every column fits the width, else
    one hanging line a step."""

    def __init__(self, grid: RichTable, lines: list[Line]) -> None:
        self.grid = grid
        self.lines = lines

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        unbounded = options.update_width(10_000)  # measured as wide as it likes, not clamped
        if Measurement.get(console, unbounded, self.grid).maximum <= options.max_width:
            yield self.grid
            return
        number = len(f"{len(self.lines)}. ")
        for ln in self.lines:
            yield Hanging(f"{ln.number}.".rjust(number - 1) + " ", step_text(ln))


class Worked:
    """A whole Derivation as it renders in Rich (title, inputs, tables, steps, result, meaning,
    notes), its steps laid out by ``WorkedSteps``."""

    def __init__(self, derivation: Derivation) -> None:
        self.derivation = derivation

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        for part in self.derivation.__rich_console__(console, options):
            # the one Rich table it yields is the steps' grid (its own tables render themselves)
            yield WorkedSteps(part, self.derivation.lines()) if isinstance(part, RichTable) else part


class Compact:
    """A Derivation compactly: its title, any tables, one hanging line a step, then the meaning
    and any notes (``compact_text``, each step wrapped under its own indent)."""

    def __init__(self, derivation: Derivation, skip: tuple[str, ...] = ()) -> None:
        self.derivation = derivation
        self.skip = skip

    def __rich_console__(self, console: Console, options: ConsoleOptions) -> RenderResult:
        d = self.derivation
        yield Text(d.title, style="bold")
        for table in d.tables:
            for line, highlighted in table.text_lines():
                yield Text(line, style=HIGHLIGHT_STYLE if highlighted else "")
        for ln in d.lines(self.skip):
            yield Hanging(f"{ln.number:>2}. ", step_text(ln))
        yield Hanging("→ ", Text(d.meaning, style="italic"))
        for note in d.notes:
            yield Text(f"note: {note}", style="dim")


def compact_text(derivation: Derivation, skip: tuple[str, ...] = ()) -> Text:
    """``Compact``'s lines as one Text (each step one line, unwrapped): numbered steps as
    ``label: formula = substituted = value`` (a sweep as its table), then the meaning and any
    notes; the lines and what each shows are ``Derivation.lines``'s, as in every other
    rendering."""
    text = Text(derivation.title, style="bold")
    for table in derivation.tables:
        for line, highlighted in table.text_lines():
            text.append("\n" + line, style=HIGHLIGHT_STYLE if highlighted else "")
    for ln in derivation.lines(skip):
        text.append(f"\n{ln.number:>2}. ")
        text.append_text(step_text(ln))
    text.append("\n→ ")
    text.append(derivation.meaning, style="italic")
    for note in derivation.notes:
        text.append(f"\nnote: {note}", style="dim")
    return text


class DerivationView(Static):
    """Shows a Derivation compactly; ``show(None)`` empties and hides it."""

    DEFAULT_CSS = """
    DerivationView {
        height: auto;
    }
    DerivationView.-empty {
        display: none;
    }
    """

    def __init__(self, derivation: Derivation | None = None, *, skip: tuple[str, ...] = (),
                 name: str | None = None, id: str | None = None,
                 classes: str | None = None) -> None:
        super().__init__("", name=name, id=id, classes=classes)
        self.skip = skip
        self.derivation: Derivation | None = None
        self.show(derivation)

    def show(self, derivation: Derivation | None) -> None:
        self.derivation = derivation
        self.set_class(derivation is None, "-empty")
        self.update(Compact(derivation, self.skip) if derivation else "")

    def plain(self) -> str:
        return compact_text(self.derivation, self.skip).plain if self.derivation else ""
