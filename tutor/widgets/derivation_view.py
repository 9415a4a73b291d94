"""A compact view of a calculators Derivation: one line per step, then the result and its meaning."""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Static

from calculators.derivation import Derivation


def compact_text(derivation: Derivation, skip: tuple[str, ...] = ()) -> Text:
    """Numbered steps as ``label: formula = substituted = value``; the result line in bold."""
    text = Text(derivation.title, style="bold")
    for i, s in enumerate((s for s in derivation.steps if s.key not in skip), 1):
        text.append(f"\n{i:>2}. {s.label}: ")
        if s.formula:
            text.append(s.formula, style="italic")
        shown = s.substituted and s.substituted not in (s.display,)
        if shown:
            text.append(f" = {s.substituted}")
        text.append(f" = {s.display}", style="bold" if s.key == derivation.result_key else "")
    text.append("\n→ ")
    text.append(derivation.meaning, style="italic")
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
