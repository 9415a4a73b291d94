"""Quitting while runs train: stop them (they keep what they learned), leave them running, or stay."""

from __future__ import annotations

import time

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Static

#: How long "stop them" waits for the current updates to finish before quitting anyway (the runs
#: then stop on their own: the request is written in their run directories).
STOP_WAIT_SECONDS = 60.0


class QuitScreen(ModalScreen):
    BINDINGS = [
        Binding("s", "stop_all", "Stop them, keep what they learned", id="quit.stop"),
        Binding("l", "leave", "Leave them running", id="quit.leave"),
        Binding("escape,c", "cancel", "Cancel", id="quit.cancel"),
    ]

    def __init__(self, sessions: list) -> None:
        super().__init__()
        self.sessions = sessions
        self.stopping_since: float | None = None

    def compose(self) -> ComposeResult:
        one = len(self.sessions) == 1
        them, each = ("it", "it") if one else ("them", "each")
        with Vertical(id="quit-box"):
            yield Static(self._question(), id="quit-question")
            yield Static(Text.assemble(
                ("s", "bold reverse"), f" stop {them}: {each} finishes the current update and "
                "saves its parameters and a final status\n",
                ("l", "bold reverse"), f" leave {them} running: training goes on; find "
                f"{them} again on the home screen or under Runs\n",
                ("esc", "bold reverse"), " cancel: back to the tutor"), id="quit-choices")
            yield Static("", id="quit-progress")

    def _question(self) -> Text:
        names = ", ".join(s.data.title for s in self.sessions)
        count = len(self.sessions)
        return Text.assemble((f"{count} run{'s are' if count > 1 else ' is'} training", "bold"),
                             f": {names}.\nQuit how?")

    def action_stop_all(self) -> None:
        if self.stopping_since is not None:
            return
        for session in self.sessions:
            session.stop()
        self.stopping_since = time.monotonic()
        self.set_interval(0.3, self._wait_for_stops)
        self._wait_for_stops()

    def _wait_for_stops(self) -> None:
        for session in self.sessions:
            session.poll()
        left = [s for s in self.sessions if s.running]
        waited = time.monotonic() - (self.stopping_since or time.monotonic())
        if not left or waited > STOP_WAIT_SECONDS:
            self.app.exit()
            return
        self.query_one("#quit-progress", Static).update(Text(
            f"Stopping… waiting for {len(left)} run{'s' if len(left) > 1 else ''} to finish "
            f"the current update ({waited:.0f} s; l quits now and lets them stop on their own)",
            style="italic"))

    def action_leave(self) -> None:
        self.app.exit()

    def action_cancel(self) -> None:
        if self.stopping_since is None:
            self.dismiss()
