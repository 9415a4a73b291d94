"""The Derivation value: ordered steps, a result and what it means, rendered as Rich, plain text or JSON.

Every calculator returns one of these, and the CLI, the chapters, the TUI and the code labs all
show the same object, so a number is computed once and printed the same way everywhere.

JSON schema ``rl-tutor.derivation/1`` (stable; new keys may be added, none removed or renamed)::

    {
      "schema": "rl-tutor.derivation/1",
      "kind": "clip",                       # the calculator's name
      "title": "PPO clipped objective",     # a heading
      "inputs": {"r": 1.5, "adv": 2.0, "eps": 0.2},
      "steps": [                            # in the order they are worked
        {"key": "unclipped",                # stable machine name of the step
         "label": "unclipped term",         # what is computed
         "formula": "r·A",                  # the formula in the lecture's notation
         "substituted": "1.5 × 2",          # the same formula with the numbers put in
         "value": 3.0,                      # number, bool, string, or list of numbers
         "display": "3"}                    # the value as shown
      ],
      "result": {"key": "loss", "label": "...", "value": 2.4, "display": "2.4"},
      "meaning": "One line saying what the result means.",
      "tables": [{"title": "...", "columns": ["..."], "rows": [["..."]], "values": [[...]],
                  "highlight": [1]}],       # indices of rows the calculator marks (e.g. a kink)
      "notes": ["extra remarks, e.g. the tanh-squashing caveat"]
    }

One set of rules decides what every rendering shows, so plain text, Rich, JSON, the compact view of
the chapters' labs and the chapters' tables agree: ``Step.working`` says whether the substituted
formula is shown, ``Derivation.lines`` numbers the steps (and a derivation with tables shows its
tables instead of its steps), and a table's ``highlight`` names the rows to set apart; the
calculator that builds the table knows why those rows matter, the renderers do not.
"""

from __future__ import annotations

import json
import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

SCHEMA = "rl-tutor.derivation/1"
#: The Rich style of a table row the calculator highlights.
HIGHLIGHT_STYLE = "bold yellow"

Value = float | int | bool | str | tuple[float, ...]


#: Every number is shown with this many significant digits (trailing zeros dropped) ...
SIGNIFICANT = 4
#: ... unless, to 12 digits (below that is rounding noise), it has at most this many: then it
#: is shown exactly, so a worked line checks by hand (1 + 0.99 × 10.3 = 11.197, not 11.2).
EXACT_DIGITS = 6


def _significant_digits(text: str) -> int:
    """How many significant digits a number's decimal text has: '0.000159' → 3, '11.197' → 5."""
    mantissa = text.lower().lstrip("-").partition("e")[0].replace(".", "")
    return max(len(mantissa.strip("0")), 1)


def _scientific(mantissa: str, exponent: int) -> str:
    """``1.500`` and ``-5`` → ``1.5e−5``: trailing zeros dropped, no padding of the exponent."""
    if "." in mantissa:
        mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}e{exponent}"


def fmt(value: Any, places: int | None = None, digits: int = SIGNIFICANT) -> str:
    """Format a value for display with ``digits`` significant digits.

    A value that is a short decimal to 12 digits (at most ``EXACT_DIGITS`` significant digits:
    11.197, 0.000159) is shown exactly; any other is rounded to ``digits`` significant digits (0.0894427… → 0.08944),
    never rounding away the digits before the point (12345.67 → 12346). Trailing zeros are dropped,
    so integers and round numbers stay clean (3, 2.4, 0.5). ``places`` asks for at least that many
    decimals, as the lecture's tables print them (1.80, −3.00), never for fewer significant
    digits. Below 1e−4 and from 1e6 on a value is written as 1.593e−5 or 2.5e8; a number beyond
    the float range (a ``Decimal``) is written the same way.
    """
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, str):
        return value
    if isinstance(value, list | tuple):
        return "(" + ", ".join(fmt(v, places, digits) for v in value) + ")"
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        return str(value)
    if math.isnan(x):
        return "nan"
    # a Decimal keeps its own exponent: it may lie beyond the float range
    exact: Any = value if hasattr(value, "is_finite") else x
    if math.isinf(x) and not (exact is not x and exact.is_finite()):
        return "∞" if x > 0 else "−∞"
    if exact == 0:
        return "0." + "0" * places if places else "0"
    shortest = _significant_digits(format(exact, ".12g"))  # 11.197000000000001 is 11.197
    if digits < shortest <= EXACT_DIGITS:
        digits = shortest
    # the decade of the value: 999999 stays positional, 0.0000159 does not
    if exact is x:
        decade = math.floor(math.log10(abs(x)))
    else:
        decade = int(format(exact, ".16e").partition("e")[2])
    if decade < -4 or decade >= 6:
        mantissa, _, exponent = format(exact, f".{digits - 1}e").partition("e")
        text = _scientific(mantissa, int(exponent))
    else:
        # one decimal too many where rounding reaches the next decade (9.99996): it is a 0, dropped
        decimals = max(digits - 1 - decade, places or 0, 0)
        text = f"{x:.{decimals}f}"
        if decimals > (places or 0):
            keep = text.index(".") + (places or 0)
            text = text[:keep + 1] + text[keep + 1:].rstrip("0")
            text = text.rstrip(".")
    return text.replace("-", "−")


def fmtp(value: Any, places: int | None = None, digits: int = SIGNIFICANT) -> str:
    """Like ``fmt`` but a negative number comes in parentheses, for use after an operator."""
    text = fmt(value, places, digits)
    return f"({text})" if text.startswith("−") else text


def _jsonable(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


@dataclass(frozen=True)
class Step:
    """One line of working: what, the formula, the numbers put in, and the value."""

    key: str
    label: str
    formula: str
    substituted: str
    value: Value
    display: str = ""

    def __post_init__(self) -> None:
        if not self.display:
            object.__setattr__(self, "display", fmt(self.value))

    @property
    def working(self) -> str:
        """The substituted formula, or "" where it would only repeat the value (or is empty)."""
        if self.substituted in ("", self.display, fmt(self.value)):
            return ""
        return self.substituted

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "label": self.label,
            "formula": self.formula,
            "substituted": self.substituted,
            "value": _jsonable(self.value),
            "display": self.display,
        }


@dataclass(frozen=True)
class Table:
    """A sweep shown as one table (e.g. the clip at several ratios).

    ``highlight`` holds the indices of rows to set apart (the clip marks the rows where r sits on
    a kink of L); renderers style them without looking at what the cells say.
    """

    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]  # displayed cells
    values: tuple[tuple[Value, ...], ...] = ()  # raw values behind the cells
    highlight: tuple[int, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "title": self.title,
            "columns": list(self.columns),
            "rows": [list(r) for r in self.rows],
            "values": [[_jsonable(v) for v in r] for r in self.values],
            "highlight": list(self.highlight),
        }

    def text_lines(self) -> list[tuple[str, bool]]:
        """The table as aligned text, each line with whether it is a highlighted row: numbers
        right-aligned, the last (verdict) column left."""
        widths = [max(len(c), *(len(r[i]) for r in self.rows)) for i, c in enumerate(self.columns)]

        def line(cells: Sequence[str]) -> str:
            out = []
            for i, (cell, w) in enumerate(zip(cells, widths, strict=True)):
                out.append(cell.rjust(w) if i < len(cells) - 1 else cell.ljust(w))
            return "  ".join(out).rstrip()

        head = [self.title] if self.title else []
        head += [line(self.columns), "  ".join("-" * w for w in widths)]
        return [(h, False) for h in head] + [(line(r), i in self.highlight)
                                             for i, r in enumerate(self.rows)]

    def plain_lines(self) -> list[str]:
        return [text for text, _ in self.text_lines()]

    def __rich__(self) -> Any:
        from rich.table import Table as RichTable

        last = len(self.columns) - 1
        grid = RichTable(title=self.title, title_justify="left", show_edge=False,
                         header_style="bold", pad_edge=False)
        for i, col in enumerate(self.columns):
            grid.add_column(col, justify="left" if i == last else "right")
        for i, row in enumerate(self.rows):
            grid.add_row(*row, style=HIGHLIGHT_STYLE if i in self.highlight else None)
        return grid


class Line(NamedTuple):
    """One numbered line of working, as every rendering shows it."""

    number: int
    step: Step
    working: str  # the substituted formula, or "" (see Step.working)
    is_result: bool


@dataclass(frozen=True)
class Derivation:
    """A worked calculation: inputs, ordered steps, the result and one line on what it means."""

    kind: str
    title: str
    inputs: dict[str, Any]
    steps: tuple[Step, ...]
    result_key: str
    meaning: str
    tables: tuple[Table, ...] = ()
    notes: tuple[str, ...] = ()
    children: tuple[Derivation, ...] = field(default=())  # e.g. one derivation per row of a sweep

    # --- access -------------------------------------------------------------------------------
    def step(self, key: str) -> Step:
        for s in self.steps:
            if s.key == key:
                return s
        raise KeyError(f"{self.kind} has no step {key!r}; steps: {[s.key for s in self.steps]}")

    def value(self, key: str | None = None) -> Any:
        """The value of step ``key`` (the result if omitted); tuples come back as lists."""
        v = self.step(key or self.result_key).value
        return list(v) if isinstance(v, tuple) else v

    @property
    def result(self) -> Step:
        return self.step(self.result_key)

    def keys(self) -> list[str]:
        return [s.key for s in self.steps]

    # --- what every rendering shows -----------------------------------------------------------
    def inputs_text(self) -> str:
        return ", ".join(f"{k} = {fmt(v)}" for k, v in self.inputs.items())

    def lines(self, skip: Sequence[str] = ()) -> list[Line]:
        """The numbered steps to show: none when the derivation has tables (they show the sweep),
        and none of the keys in ``skip`` (a lab may hide the step the learner must work out)."""
        if self.tables:
            return []
        shown = [s for s in self.steps if s.key not in skip]
        return [Line(i, s, s.working, s.key == self.result_key) for i, s in enumerate(shown, 1)]

    # --- renderings ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "kind": self.kind,
            "title": self.title,
            "inputs": {k: _jsonable(v) for k, v in self.inputs.items()},
            "steps": [s.to_dict() for s in self.steps],
            "result": {
                "key": self.result.key,
                "label": self.result.label,
                "value": _jsonable(self.result.value),
                "display": self.result.display,
            },
            "meaning": self.meaning,
            "tables": [t.to_dict() for t in self.tables],
            "notes": list(self.notes),
        }

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent, ensure_ascii=False)

    def to_plain(self, width: int = 80) -> str:
        """Plain text: no colour, no box drawing; aligned columns."""
        lines = [self.title, "=" * min(len(self.title), width)]
        if self.inputs:
            lines.append("inputs: " + self.inputs_text())
        lines.append("")
        for table in self.tables:
            lines.extend(table.plain_lines())
            lines.append("")
        shown = self.lines()
        if shown:
            lw = max(len(ln.step.label) for ln in shown)
            fw = max(len(ln.step.formula) for ln in shown)
            for ln in shown:
                s = ln.step
                sub = f" = {ln.working}" if ln.working else ""
                lines.append(f"{ln.number:>2}. {s.label:<{lw}}  {s.formula:<{fw}}{sub} = {s.display}")
            lines.append("")
        lines.append(f"result: {self.result.label} = {self.result.display}")
        lines.extend(textwrap.wrap(self.meaning, width))
        for note in self.notes:
            lines.extend(textwrap.wrap(f"note: {note}", width, subsequent_indent="      "))
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_plain()

    def __rich_console__(self, console: Any, options: Any) -> Any:
        from rich.table import Table as RichTable
        from rich.text import Text

        yield Text(self.title, style="bold")
        if self.inputs:
            yield Text("inputs: " + self.inputs_text(), style="dim")
        yield from self.tables
        shown = self.lines()
        if shown:
            grid = RichTable(show_header=False, show_edge=False, box=None, pad_edge=False)
            grid.add_column(justify="right", style="dim")
            grid.add_column()
            grid.add_column(style="cyan")
            grid.add_column()
            grid.add_column(justify="right")
            for ln in shown:
                s = ln.step
                grid.add_row(f"{ln.number}.", s.label, s.formula,
                             f"= {ln.working}" if ln.working else "",
                             Text(f"= {s.display}", style="bold green" if ln.is_result else "bold"))
            yield grid
        yield Text.assemble(("result: ", "bold"), (f"{self.result.label} = ", ""),
                            (self.result.display, "bold reverse green"))
        yield Text(self.meaning, style="italic")
        for note in self.notes:
            yield Text(f"note: {note}", style="dim")
