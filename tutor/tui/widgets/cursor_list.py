"""An OptionList whose highlighted row starts with ▶: the cursor shows without colour (NO_COLOR).

Textual's OptionList shows its highlight by a background alone. Here every option starts with
a column of its own (in place of the list's left padding) that holds ▶ on the highlighted
option's first line, so nothing else moves when the cursor does.
"""

from __future__ import annotations

from collections.abc import Sequence

from rich.text import Text
from textual.widgets import OptionList
from textual.widgets.option_list import Option


class CursorList(OptionList):
    """Options set with ``set_rows``; the highlighted one's first line starts with ``CURSOR``."""

    CURSOR = "▶"

    DEFAULT_CSS = """
    CursorList { padding: 0 1 0 0; }
    """

    def __init__(self, *, id: str | None = None, classes: str | None = None) -> None:
        super().__init__(id=id, classes=classes)
        self._prompts: list[Text] = []
        self._cursor_at: int | None = None  # the row drawn with the cursor

    def set_rows(self, rows: Sequence[tuple[Text, str | None]]) -> None:
        """Replace every option with ``(prompt, id)`` rows; the highlight stays on the option it
        was on (by id: a row added above does not move it), else keeps its place (or the last
        row's, when the list got shorter)."""
        highlighted = self.highlighted
        was_on = self.get_option_at_index(highlighted).id if highlighted is not None else None
        ids = [option_id for _, option_id in rows]
        self.clear_options()
        self._prompts = [prompt for prompt, _ in rows]
        if was_on is not None and was_on in ids:
            at = ids.index(was_on)
        else:
            at = min(highlighted or 0, len(rows) - 1) if rows else None
        self._cursor_at = at
        self.add_options([Option(self._drawn(i, i == at), id=option_id)
                          for i, (_, option_id) in enumerate(rows)])
        if at is not None:
            self.highlighted = at

    def _drawn(self, index: int, cursor: bool) -> Text:
        """The prompt behind its cursor column (▶ and a space, or two spaces), each further
        line indented as much, so they stay under the first."""
        out = Text()
        for n, line in enumerate(self._prompts[index].split("\n", allow_blank=True)):
            if n:
                out.append("\n")
            out.append(f"{self.CURSOR} " if cursor and not n else "  ", style="bold")
            out.append_text(line)
        return out

    def on_option_list_option_highlighted(self, event: OptionList.OptionHighlighted) -> None:
        # the glyph follows the highlight: the row it left and the row it reached redrawn
        # (the message goes on to the screen as well)
        for i in {self._cursor_at, event.option_index}:
            if i is not None and 0 <= i < len(self._prompts):
                self.replace_option_prompt_at_index(i, self._drawn(i, i == event.option_index))
        self._cursor_at = event.option_index
