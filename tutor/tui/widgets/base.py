"""The base class of every simulation and code lab, and the messages they send to the chapter."""

from __future__ import annotations

from typing import ClassVar

from textual.message import Message
from textual.widget import Widget


class Interactive(Widget, can_focus=True):
    """A focusable block inside a chapter: a simulation (``kind = "sim"``) or a code lab ("lab").

    Subclasses set ``slug`` (the name used by ``::: sim NAME`` / ``::: lab NAME``) and ``title``,
    define their keys in ``BINDINGS`` (each Binding with a short description so the footer shows
    it), compute every number they show with ``calculators``, and call ``self.mark_tried()`` the
    first time the learner changes something. Labs call ``self.mark_solved()`` when an answer is
    right. ``readout`` returns the text line the widget currently shows under its plot, so tests
    and screen readers can check it; ``state`` returns the numbers behind the display.
    """

    kind: ClassVar[str] = "sim"
    slug: ClassVar[str] = ""
    title: ClassVar[str] = ""

    DEFAULT_CSS = """
    Interactive {
        height: auto;
        border: round $primary-darken-1;
        padding: 0 1;
        margin: 1 0;
    }
    Interactive:focus, Interactive:focus-within {
        border: round $accent;
    }
    """

    class Tried(Message):
        """The learner touched this simulation or lab for the first time."""

        def __init__(self, kind: str, slug: str) -> None:
            super().__init__()
            self.kind = kind
            self.slug = slug

    class Solved(Message):
        """A lab task was answered correctly."""

        def __init__(self, slug: str, task: str) -> None:
            super().__init__()
            self.slug = slug
            self.task = task

    _tried = False

    def mark_tried(self) -> None:
        if not self._tried:
            self._tried = True
            self.post_message(self.Tried(self.kind, self.slug))

    def mark_solved(self, task: str) -> None:
        self.mark_tried()
        self.post_message(self.Solved(self.slug, task))

    def readout(self) -> str:
        return ""

    def state(self) -> dict:
        return {}

    def on_mount(self) -> None:
        if self.title and not self.border_title:
            prefix = "Simulation" if self.kind == "sim" else "Lab"
            self.border_title = f"{prefix}: {self.title}"
            self.border_subtitle = "Tab to focus · keys in the footer"
