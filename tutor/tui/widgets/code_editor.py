"""A Python editor for an 80-column terminal: Textual's TextArea with a Python programmer's keys.

Enter keeps the line's indentation (one step more after a colon or an open bracket, one step
less after ``return``, ``pass``, ``raise``, ``break`` or ``continue``); Tab indents by four
spaces (every selected line when the selection spans lines) and shift+tab dedents, so Tab never
moves focus out of the editor; backspace inside the indentation goes back one step. Long lines
wrap instead of scrolling sideways, so the indentation of every line stays on screen; a wrapped
row has no line number. Without colour (NO_COLOR), the cursor and the selection are drawn in
reverse video. Keys act in the order they were typed, however fast (``pending``).
"""

from __future__ import annotations

from rich.style import Style
from textual import events
from textual.binding import Binding
from textual.widgets import TextArea
from textual.widgets.text_area import LanguageDoesNotExist, Selection, TextAreaTheme

from tutor.tui.widgets.pending import run_own_binding

INDENT = 4
#: A line whose code ends with one of these opens a block or a bracket: the next line goes in.
OPENERS = (":", "(", "[", "{")
#: A line starting with one of these ends its block: the next line comes out one step.
ENDERS = ("return", "pass", "raise", "break", "continue")
#: The cursor and the selection without colour (NO_COLOR): reverse video, plain text elsewhere.
NO_COLOR_THEME = TextAreaTheme(name="rl-tutor-no-color", cursor_style=Style(reverse=True),
                               selection_style=Style(reverse=True),
                               cursor_line_gutter_style=Style(bold=True))


def code_part(line: str) -> str:
    """The line without its comment and trailing blanks (a # inside a string is kept)."""
    quote = ""
    i = 0
    while i < len(line):
        ch = line[i]
        if quote:
            if ch == "\\":
                i += 1
            elif ch == quote:
                quote = ""
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            return line[:i].rstrip()
        i += 1
    return line.rstrip()


def next_indent(before: str) -> str:
    """The indentation a new line gets after ``before`` (the text left of the cursor)."""
    width = len(before) - len(before.lstrip(" "))
    code = code_part(before).strip()
    if code.endswith(OPENERS):
        width += INDENT
    elif code.split(" ", 1)[0].split("(", 1)[0] in ENDERS:
        width = max(0, width - INDENT)
    return " " * width


class CodeEditor(TextArea):
    """The lab's editor: Python keys on top of Textual's TextArea (see the module docstring)."""

    BINDINGS = [
        Binding("shift+tab", "dedent", "Dedent", id="editor.dedent", show=False,
                tooltip="remove one step of indentation from the line (or the selected lines)"),
        Binding("ctrl+home", "file_edge(0)", "File start", id="editor.start", show=False,
                tooltip="the cursor to the start of the file"),
        Binding("ctrl+end", "file_edge(1)", "File end", id="editor.end", show=False,
                tooltip="the cursor to the end of the file"),
        # priority: the focus moves before the next key is handed out, so a key typed right
        # after esc (q, c, ...) reaches the pane it was meant for, not the code
        Binding("escape", "leave", "Leave editor", id="editor.leave", priority=True,
                tooltip="leave the editor for the next pane"),
    ]

    def __init__(self, text: str = "", *, id: str | None = None) -> None:
        try:
            super().__init__(text, language="python", soft_wrap=True, tab_behavior="indent",
                             show_line_numbers=True, theme="monokai", id=id)
        except LanguageDoesNotExist:  # no tree-sitter grammar for Python: plain text
            super().__init__(text, language=None, soft_wrap=True, tab_behavior="indent",
                             show_line_numbers=True, theme="monokai", id=id)
        self.indent_type = "spaces"
        self.indent_width = INDENT

    def on_mount(self) -> None:
        if self.app.no_color:
            self.register_theme(NO_COLOR_THEME)
            self.theme = NO_COLOR_THEME.name

    # --- keys ---------------------------------------------------------------------------------
    async def _on_key(self, event: events.Key) -> None:
        # runs before TextArea's own handler, which inserts a bare newline and an unaligned tab;
        # the editor's bound keys (backspace, arrows, undo, ...) run here too, in typing order
        if self.read_only:
            return
        handled = {"enter": self._newline, "tab": self._tab, "backspace": self._backspace}
        handler = handled.get(event.key)
        if handler is not None and handler():
            event.stop()
            event.prevent_default()
            return
        await run_own_binding(self, event)

    def _type(self, text: str, start, end) -> None:
        """Replace start..end with ``text`` as typing does: the cursor ends after it."""
        self.replace(text, start, end, maintain_selection_offset=False)

    def _newline(self) -> bool:
        start, end = self.selection
        first = min(start, end)
        before = self.document.get_line(first[0])[:first[1]]
        self._type("\n" + next_indent(before), start, end)
        return True

    def _tab(self) -> bool:
        start, end = self.selection
        if start[0] == end[0]:  # on one line: spaces to the next stop, over any selection
            column = min(start, end)[1]
            self._type(" " * (INDENT - column % INDENT), start, end)
            return True
        self._shift_lines(+1)
        return True

    def _backspace(self) -> bool:
        start, end = self.selection
        row, column = end
        if start != end or column == 0:
            return False
        before = self.document.get_line(row)[:column]
        if before.strip(" "):
            return False
        back = (column - 1) % INDENT + 1
        self._type("", (row, column - back), end)
        return True

    def action_leave(self) -> None:
        self.screen.focus_next()

    def action_file_edge(self, end: int) -> None:
        self.move_cursor(self.document.end if end else (0, 0))

    def action_dedent(self) -> None:
        if not self.read_only:
            self._shift_lines(-1)

    def _shift_lines(self, direction: int) -> None:
        """Indent (+1) or dedent (-1) every line the selection touches, keeping it selected."""
        start, end = self.selection
        top, bottom = sorted((start[0], end[0]))
        if bottom > top and max(start, end)[1] == 0:
            bottom -= 1  # a selection ending at a line's start leaves that line alone
        lines = [self.document.get_line(row) for row in range(top, bottom + 1)]
        if direction > 0:
            changed = [(" " * INDENT + line) if line.strip() else line for line in lines]
        else:
            changed = [line[min(INDENT, len(line) - len(line.lstrip(" "))):] for line in lines]
        if changed == lines:
            return
        shifts = [len(new) - len(old) for old, new in zip(lines, changed, strict=True)]
        self.replace("\n".join(changed), (top, 0), (bottom, len(lines[-1])))

        def moved(location: tuple[int, int]) -> tuple[int, int]:
            row, column = location
            if top <= row <= bottom:
                return row, max(0, column + shifts[row - top])
            return location

        self.selection = Selection(moved(start), moved(end))
