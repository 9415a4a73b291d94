"""A compact view of a calculators Derivation: one line per step, then the result and its meaning."""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Static

from calculators.derivation import HIGHLIGHT_STYLE, Derivation


def compact_text(derivation: Derivation, skip: tuple[str, ...] = ()) -> Text:
    """Numbered steps as ``label: formula = substituted = value`` (a sweep as its table), the
    result line in bold, then the meaning and any notes; the lines and what each shows are
    ``Derivation.lines``'s, as in every other rendering."""
    text = Text(derivation.title, style="bold")
    for table in derivation.tables:
        for line, highlighted in table.text_lines():
            text.append("\n" + line, style=HIGHLIGHT_STYLE if highlighted else "")
    for ln in derivation.lines(skip):
        s = ln.step
        text.append(f"\n{ln.number:>2}. {s.label}: ")
        if s.formula:
            text.append(s.formula, style="italic")
        if ln.working:
            text.append(f" = {ln.working}")
        text.append(f" = {s.display}", style="bold" if ln.is_result else "")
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
        self.update(compact_text(derivation, self.skip) if derivation else "")

    def plain(self) -> str:
        return compact_text(self.derivation, self.skip).plain if self.derivation else ""
