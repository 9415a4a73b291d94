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

    def on_mount(self) -> None:
        self.app.runs.held = True  # the dialog counts the waiting runs: none starts while it asks

    def on_unmount(self) -> None:
        self.app.runs.held = False

    def compose(self) -> ComposeResult:
        training = [s for s in self.sessions if not s.waiting]
        queued = len(self.sessions) - len(training)
        one = len(training) == 1
        them, each = ("it", "it") if one else ("them", "each")
        # a queue lives in this app: leaving, the runs that never started are dropped; an
        # experiment's are recorded, and its chapter's t offers them next time
        again = "; t in its chapter offers them again" if any(
            s.waiting and s.spec is not None and s.spec.experiment for s in self.sessions) else ""
        dropped = (f" (the {queued} waiting for a CPU {'is' if queued == 1 else 'are'} not "
                   f"started{again})") if queued else ""
        with Vertical(id="quit-box"):
            yield Static(self._question(), id="quit-question")
            yield Static(Text.assemble(
                ("s", "bold reverse"), f" stop {them}: {each} finishes the current update and "
                "saves its parameters and a final status\n",
                ("l", "bold reverse"), f" leave {them} running: training goes on; find "
                f"{them} again on the home screen or under Runs{dropped}\n",
                ("esc", "bold reverse"), " cancel: back to the tutor"), id="quit-choices")
            yield Static("", id="quit-progress")

    def _question(self) -> Text:
        training = [s for s in self.sessions if not s.waiting]
        queued = len(self.sessions) - len(training)
        count = len(training)
        said = [f"{count} run{'s are' if count != 1 else ' is'} training"] if count else []
        if queued:
            runs = "" if count else (" runs" if queued > 1 else " run")
            said.append(f"{queued}{runs} wait{'s' if queued == 1 else ''} for a CPU")
        names = ", ".join(s.data.title for s in (training or self.sessions))
        return Text.assemble((" and ".join(said), "bold"), f": {names}.\nQuit how?")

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
        self.app.runs.drop_waiting()  # never started: nothing to keep, no empty run directory
        self.app.exit()

    def action_cancel(self) -> None:
        if self.stopping_since is None:
            self.dismiss()
