"""What the code labs share: reading a typed number, a tolerance check, and a one-answer task lab."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.widgets import Input, Label, Static

from calculators.derivation import Derivation, fmt
from tutor.tui.widgets.base import Interactive
from tutor.tui.widgets.derivation_view import DerivationView
from tutor.tui.widgets.pending import run_own_binding

#: Scoped to each lab class by Textual, so the selectors name only the parts.
LAB_CSS = """
.answer-row { height: 1; margin: 1 0 0 0; }
.answer-row Label { width: auto; padding: 0 1 0 0; }
.answer-row Input, .answer-row Input:focus {
    width: 14; height: 1; border: none; padding: 0 1; background: $boost;
}
#feedback { height: auto; min-height: 1; margin: 1 0 0 0; }
#prompt { height: auto; }
"""


class AnswerBox(Input):
    """A lab's answer box: an Input whose editing keys (backspace, arrows, ...) act in the order
    they were typed, however fast they come (``tutor.tui.widgets.pending``)."""

    async def _on_key(self, event: events.Key) -> None:
        if not event.is_printable:
            await run_own_binding(self, event)


def parse_number(text: str) -> float | None:
    """A typed number: accepts the Unicode minus and a decimal comma; None if it is not one."""
    cleaned = text.strip().replace("−", "-").replace(",", ".").replace(" ", "")
    if not cleaned:
        return None
    try:
        value = float(cleaned)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def close(a: float, b: float, tol: float) -> bool:
    return abs(a - b) <= tol


@dataclass
class Task:
    """One question: its text, the check of a typed answer, and the working shown afterwards.

    ``check`` returns (right, message); the message of a wrong answer is the hint.
    """

    key: str
    prompt: str
    label: str
    check: Callable[[str], tuple[bool, str]]
    working: Callable[[], Derivation]


class LabBase(Interactive):
    """What every lab shares: focus lands in its first answer box, never on the lab itself, and
    esc leaves the box for the chapter text (a second esc goes home).

    Tab, shift+tab and esc are priority bindings here: the focus moves when the key is dispatched,
    before the next key is handed to a box, so keys typed fast after a Tab (or sent in one burst
    over SSH) land in the next box, not in the one Tab left (see ``tutor.tui.widgets.pending``).
    """

    kind = "lab"
    can_focus = False  # Tab goes straight into the answer boxes; the border shows focus-within

    BINDINGS = [
        Binding("escape", "leave", "Leave the lab", id="lab.leave", show=False, priority=True,
                tooltip="leave the answer box for the chapter text"),
        Binding("tab", "move_focus(1)", "Next box", id="lab.tab", show=False, priority=True,
                tooltip="the next answer box (after the last, the next part of the chapter)"),
        Binding("shift+tab", "move_focus(-1)", "Previous box", id="lab.shift-tab", show=False,
                priority=True, tooltip="the previous answer box"),
    ]

    def action_move_focus(self, direction: int) -> None:
        if direction > 0:
            self.screen.focus_next()
        else:
            self.screen.focus_previous()

    def action_leave(self) -> None:
        body = self.screen.query("#chapter-body")
        # set_focus at once (Widget.focus would queue it behind the keys already sent)
        self.screen.set_focus(body.first() if body else None, scroll_visible=False)

    def focus(self, scroll_visible: bool = True):
        """Focusing the lab (e.g. a palette jump) puts the cursor in its first answer box."""
        self.query(Input).first().focus(scroll_visible)
        return self


class TaskLab(LabBase):
    """A lab of one-answer tasks: type into the box, Enter checks.

    ctrl+n / ctrl+y (or F4 / F3) move between tasks, ctrl+o (F2) shows the working. Letters go
    into the box, so the keys are ctrl+letters; ctrl+b is avoided (tmux's prefix) and ctrl+p too
    (the command palette).
    """

    BINDINGS = [
        Binding("ctrl+n,f4", "task(1)", "Next task", id="lab.next"),
        Binding("ctrl+y,f3", "task(-1)", "Prev task", id="lab.previous"),
        Binding("ctrl+o,f2", "toggle_working", "Working", id="lab.working"),
    ]

    DEFAULT_CSS = LAB_CSS


    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.tasks = self.make_tasks()
        self.index = 0
        self.solved: set[str] = set()
        self._feedback = ""

    def make_tasks(self) -> list[Task]:
        raise NotImplementedError

    @property
    def task(self) -> Task:
        return self.tasks[self.index]

    def compose(self) -> ComposeResult:
        yield Static(id="prompt")
        with Horizontal(classes="answer-row"):
            yield Label("", id="answer-label")
            yield AnswerBox(placeholder="________", id="answer")
        yield Static(id="feedback")
        yield DerivationView(id="working")

    def on_mount(self) -> None:
        self.show_task()

    def show_task(self) -> None:
        t = self.task
        done = " ✓ solved" if t.key in self.solved else ""
        self.query_one("#prompt", Static).update(
            Text(f"Task {self.index + 1} of {len(self.tasks)}{done} · {t.prompt}"))
        self.query_one("#answer-label", Label).update(Text(t.label))
        self.query_one("#answer", Input).value = ""
        self.set_feedback("")
        self.query_one("#working", DerivationView).show(None)

    def set_feedback(self, text: str) -> None:
        self._feedback = text
        self.query_one("#feedback", Static).update(Text(text))

    def readout(self) -> str:
        return self._feedback

    def state(self) -> dict:
        return {"task": self.task.key, "index": self.index, "solved": sorted(self.solved)}

    def submit(self, text: str) -> bool:
        """Check an answer to the current task (what Enter does); True if it was right."""
        self.mark_tried()
        right, message = self.task.check(text)
        if right:
            self.set_feedback(f"Right. {message}")
            if self.task.key not in self.solved:
                self.solved.add(self.task.key)
                self.mark_solved(self.task.key)
            self.query_one("#working", DerivationView).show(self.task.working())
        else:
            self.set_feedback(f"Not yet: {message}")
        return right

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        self.submit(event.value)

    def action_task(self, direction: int) -> None:
        self.index = (self.index + direction) % len(self.tasks)
        self.show_task()

    def action_toggle_working(self) -> None:
        view = self.query_one("#working", DerivationView)
        view.show(None if view.derivation else self.task.working())


def number_check(expected: float, tol: float,
                 diagnose: Callable[[float], str | None]) -> Callable[[str], tuple[bool, str]]:
    """A check for a numeric answer: right within ``tol``; else the first hint ``diagnose`` finds."""

    def check(text: str) -> tuple[bool, str]:
        value = parse_number(text)
        if value is None:
            return False, f"type a number (for example {fmt(0.25)})"
        if close(value, expected, tol):
            return True, f"{fmt(expected)} (within ±{fmt(tol)})."
        return False, diagnose(value) or "recheck the recipe step by step."

    return check
