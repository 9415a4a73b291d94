"""A tiny host for one simulation or lab at 80x24, for Pilot and snapshot tests.

``SimHost("sim", "cliff")`` mounts that widget with a footer and focuses it. Run as a file (or
give the app path to pytest-textual-snapshot) and it reads TUTOR_SNAPSHOT_SIM ("sim:cliff").
"""

from __future__ import annotations

import os

from textual.app import App, ComposeResult
from textual.widgets import Footer

from tutor.tui.widgets.registry import widget_class


class SimHost(App):
    """One interactive widget, focused, with the footer showing its keys; records its messages."""

    CSS = "Screen { padding: 0 1; }"

    def __init__(self, kind: str = "", slug: str = "", **widget_kwargs) -> None:
        super().__init__()
        if not slug:
            kind, _, slug = os.environ.get("TUTOR_SNAPSHOT_SIM", "sim:cliff").partition(":")
        self.kind, self.slug = kind, slug
        self.widget_kwargs = widget_kwargs  # e.g. a lab's seed
        self.messages: list = []

    def compose(self) -> ComposeResult:
        yield widget_class(self.kind, self.slug)(**self.widget_kwargs)
        yield Footer()

    def on_mount(self) -> None:
        self.widget.focus()

    @property
    def widget(self):
        from tutor.tui.widgets.base import Interactive

        return self.query_one(Interactive)

    def on_interactive_tried(self, message) -> None:
        self.messages.append(message)

    def on_interactive_solved(self, message) -> None:
        self.messages.append(message)


app = SimHost()

if __name__ == "__main__":
    app.run()
