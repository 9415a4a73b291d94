"""A chapter's quiz: multiple-choice questions with instant feedback on every option, and a score.

Questions with fresh numbers (``chapters.loader.FreshQuestion``) are drawn from the progress
file's seed and the question's attempt number; r clears the answer and draws the next attempt.
"""

from __future__ import annotations

from rich.console import Group
from rich.table import Table
from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.message import Message
from textual.reactive import reactive
from textual.widget import Widget
from textual.widgets import Static

from chapters.loader import FreshQuestion, Question


class QuizQuestion(Widget, can_focus=True):
    """One question. Digits pick an option, or arrows then Enter; r clears the answer to retry."""

    BINDINGS = [
        Binding("up", "move(-1)", "Option up", show=False),
        Binding("down", "move(1)", "Option down", show=False),
        Binding("enter,space", "choose", "Answer"),
        Binding("1", "pick(0)", "Pick", key_display="1-4"),
        Binding("2", "pick(1)", show=False),
        Binding("3", "pick(2)", show=False),
        Binding("4", "pick(3)", show=False),
        Binding("r", "retry", "Retry"),
    ]

    DEFAULT_CSS = """
    QuizQuestion { height: auto; padding: 0 1; margin: 0 0 1 0; border-left: tall $panel; }
    QuizQuestion:focus { border-left: tall $accent; }
    """

    cursor = reactive(0)
    # an answer adds a line of why under every option, a retry takes them away: the height
    # follows (a repaint alone left the old rows standing empty)
    chosen: reactive[int | None] = reactive(None, layout=True)

    class Answered(Message):
        """An answer (``option``), or a retry (``option`` None; ``attempt`` is the next attempt
        of a question with fresh numbers, None for a written one)."""

        def __init__(self, question: Question, option: int | None, attempt: int | None = None) -> None:
            super().__init__()
            self.question = question
            self.option = option
            self.correct = option == question.correct
            self.attempt = attempt

    def __init__(self, question: Question, number: int, chosen: int | None = None,
                 fresh: FreshQuestion | None = None, seed: int = 0, attempt: int = 0) -> None:
        super().__init__(id=f"q-{question.id}")
        self.question = question
        self.number = number
        self.fresh = fresh
        self.seed = seed
        self.attempt = attempt
        self.set_reactive(QuizQuestion.chosen, chosen)

    def render(self) -> Group:
        q = self.question
        prompt = Text.assemble((f"Q{self.number}. ", "bold"), (q.prompt, "bold"))
        if self.fresh is not None:
            prompt.append(f"\n(numbers drawn for you, attempt {self.attempt + 1}; r draws new ones)",
                          style="dim italic")
        grid = Table.grid(padding=(0, 1))
        grid.add_column(width=3, no_wrap=True)
        grid.add_column(ratio=1)
        for i, option in enumerate(q.options):
            cursor_here = self.has_focus and i == self.cursor and self.chosen is None
            if self.chosen is None:
                mark, style = f"{i + 1})", "reverse" if cursor_here else ""
            elif i == q.correct:
                mark, style = "✓", "bold green"
            elif i == self.chosen:
                mark, style = "✗", "bold red"
            else:
                mark, style = f"{i + 1})", "dim"
            cell = Text(option.text, style=style)
            if self.chosen is not None:  # after an answer, every option says why
                cell.append("\n" + option.why,
                            style="italic" if i in (self.chosen, q.correct) else "dim italic")
            grid.add_row(Text(("›" if cursor_here else " ") + mark, style=style), cell)
        parts: list = [prompt, grid]
        if self.chosen is not None:
            verdict = "Correct." if self.chosen == q.correct else "Not quite: ✓ marks the right one."
            again = "r for new numbers" if self.fresh is not None else "r to retry"
            parts.append(Text(f"{verdict} ({again})", style="bold"))
        return Group(*parts)

    def action_move(self, delta: int) -> None:
        if self.chosen is None:
            self.cursor = (self.cursor + delta) % len(self.question.options)
        else:
            self.screen.focus_next() if delta > 0 else self.screen.focus_previous()

    def action_pick(self, index: int) -> None:
        if index < len(self.question.options):
            self.cursor = index
            self.action_choose()

    def action_choose(self) -> None:
        if self.chosen is None:
            self.chosen = self.cursor
            self.post_message(self.Answered(self.question, self.chosen))

    def action_retry(self) -> None:
        if self.chosen is None:
            return
        attempt = None
        if self.fresh is not None:  # a new attempt: new numbers
            self.attempt += 1
            attempt = self.attempt
            self.question = self.fresh.draw(self.seed, self.attempt)
            self.cursor = 0
        self.chosen = None
        self.post_message(self.Answered(self.question, None, attempt))

    def on_focus(self) -> None:
        self.refresh()

    def on_blur(self) -> None:
        self.refresh()


class Quiz(Vertical):
    """All questions of a chapter and the running score."""

    DEFAULT_CSS = """
    Quiz { height: auto; border: round $secondary; padding: 0 1; margin: 1 0; }
    Quiz > #score { margin: 0 0 1 0; text-style: bold; }
    """

    def __init__(self, questions: tuple[Question, ...], answers: dict[str, int],
                 fresh: tuple[FreshQuestion, ...] = (), attempts: dict[str, int] | None = None,
                 seed: int = 0) -> None:
        super().__init__(id="quiz")
        self.answers = dict(answers)
        self.attempts = dict(attempts or {})
        self.seed = seed
        self.fresh = fresh
        self.written = questions
        self.border_title = "Quiz"

    @property
    def questions(self) -> list[Question]:
        """Every question as it stands now: the written ones, then this attempt's fresh ones."""
        shown = {w.question.id: w.question for w in self.query(QuizQuestion)}
        drawn = [shown.get(f.id) or f.draw(self.seed, self.attempts.get(f.id, 0)) for f in self.fresh]
        return [*self.written, *drawn]

    def compose(self) -> ComposeResult:
        yield Static(self._score_text(), id="score")
        n = 0
        for n, q in enumerate(self.written, 1):
            yield QuizQuestion(q, n, self.answers.get(q.id))
        for m, f in enumerate(self.fresh, n + 1):
            attempt = self.attempts.get(f.id, 0)
            yield QuizQuestion(f.draw(self.seed, attempt), m, self.answers.get(f.id), fresh=f,
                               seed=self.seed, attempt=attempt)

    def score(self) -> tuple[int, int]:
        questions = self.questions
        right = sum(1 for q in questions if self.answers.get(q.id) == q.correct)
        return right, len(questions)

    def _score_text(self) -> str:
        right, total = self.score()
        answered = sum(1 for q in self.questions if q.id in self.answers)
        return f"Score: {right}/{total}   (answered {answered}; digits pick, r retries)"

    def on_quiz_question_answered(self, event: QuizQuestion.Answered) -> None:
        if event.option is None:
            self.answers.pop(event.question.id, None)
            if event.attempt is not None:
                self.attempts[event.question.id] = event.attempt
        else:
            self.answers[event.question.id] = event.option
        self.query_one("#score", Static).update(self._score_text())
