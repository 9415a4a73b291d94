"""Shown instead of a garbled screen when the terminal is smaller than 80x24."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.screen import Screen
from textual.widgets import Static

MIN_WIDTH, MIN_HEIGHT = 80, 24


class TooSmallScreen(Screen):
    def compose(self) -> ComposeResult:
        yield Static("", id="too-small")

    def on_mount(self) -> None:
        self.show_size()

    def on_resize(self) -> None:
        self.show_size()
        self.app.call_after_refresh(self.app.check_size)

    def show_size(self) -> None:
        w, h = self.app.size
        self.query_one("#too-small", Static).update(
            f"Terminal too small: {w}x{h}.\nrl-tutor needs at least {MIN_WIDTH}x{MIN_HEIGHT}.\n"
            "Enlarge the window (ctrl+q quits).")
