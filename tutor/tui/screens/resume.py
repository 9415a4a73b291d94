"""An experiment found half done: some of its runs never started. Start them now, or leave it."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Static


class ResumeBatchScreen(ModalScreen[bool]):
    """Asks once; dismisses with True (start the runs that never started) or False."""

    BINDINGS = [
        Binding("s,enter", "start", "Start them", id="resume.start"),
        Binding("escape,l", "leave", "Leave it", id="resume.leave"),
    ]

    def __init__(self, title: str, batch) -> None:
        super().__init__()
        self.title_text = title
        self.batch = batch

    def compose(self) -> ComposeResult:
        pending, started = len(self.batch.pending()), len(self.batch.started())
        runs = "run" if pending == 1 else "runs"
        with Vertical(id="quit-box"):
            yield Static(Text.assemble(
                (f"“{self.title_text}” is half done", "bold"),
                f": {started} of its runs started, {pending} {runs} never did (the tutor quit "
                "while they waited for a CPU).\n"), id="quit-question")
            yield Static(Text.assemble(
                ("s", "bold reverse"), f" start the {pending} {runs} now, beside the others\n",
                ("esc", "bold reverse"), " leave it as it is: the runs that did start stay shown"),
                id="quit-choices")

    def action_start(self) -> None:
        self.dismiss(True)

    def action_leave(self) -> None:
        self.dismiss(False)
