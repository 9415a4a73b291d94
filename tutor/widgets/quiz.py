"""A chapter's quiz: multiple-choice questions with instant feedback on every option, and a score."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.message import Message
from textual.reactive import reactive
from textual.widget import Widget
from textual.widgets import Static

from chapters.loader import Question


class QuizQuestion(Widget, can_focus=True):
    """One question. Digits pick an option, or arrows then Enter; r clears the answer to retry."""

    BINDINGS = [
        Binding("up", "move(-1)", "Option up", show=False),
        Binding("down", "move(1)", "Option down", show=False),
        Binding("enter,space", "choose", "Answer"),
        Binding("1", "pick(0)", "1-4 pick", show=True),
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
    chosen: reactive[int | None] = reactive(None)

    class Answered(Message):
        def __init__(self, question: Question, option: int | None) -> None:
            super().__init__()
            self.question = question
            self.option = option
            self.correct = option == question.correct

    def __init__(self, question: Question, number: int, chosen: int | None = None) -> None:
        super().__init__(id=f"q-{question.id}")
        self.question = question
        self.number = number
        self.set_reactive(QuizQuestion.chosen, chosen)

    def render(self) -> Text:
        q = self.question
        out = Text()
        out.append(f"Q{self.number}. ", style="bold")
        out.append(q.prompt + "\n", style="bold")
        for i, option in enumerate(q.options):
            pointer = "›" if self.has_focus and i == self.cursor and self.chosen is None else " "
            if self.chosen is None:
                mark = f"{i + 1})"
                style = "reverse" if self.has_focus and i == self.cursor else ""
            elif i == q.correct:
                mark, style = "✓ ", "bold green"
            elif i == self.chosen:
                mark, style = "✗ ", "bold red"
            else:
                mark, style = f"{i + 1})", "dim"
            out.append(f"{pointer}{mark} ", style=style)
            out.append(option.text + "\n", style=style)
            if self.chosen is not None and i in (self.chosen, q.correct):
                out.append(f"     {'Right' if i == q.correct else 'Wrong'}: {option.why}\n",
                           style="italic")
        if self.chosen is not None:
            verdict = "Correct." if self.chosen == q.correct else "Not quite: the ✓ option is right."
            out.append(f"  {verdict} (r to retry)", style="bold")
        return out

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
        if self.chosen is not None:
            self.chosen = None
            self.post_message(self.Answered(self.question, None))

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

    def __init__(self, questions: tuple[Question, ...], answers: dict[str, int]) -> None:
        super().__init__(id="quiz")
        self.questions = questions
        self.answers = dict(answers)
        self.border_title = "Quiz"

    def compose(self) -> ComposeResult:
        yield Static(self._score_text(), id="score")
        for n, q in enumerate(self.questions, 1):
            yield QuizQuestion(q, n, self.answers.get(q.id))

    def score(self) -> tuple[int, int]:
        right = sum(1 for q in self.questions if self.answers.get(q.id) == q.correct)
        return right, len(self.questions)

    def _score_text(self) -> str:
        right, total = self.score()
        answered = sum(1 for q in self.questions if q.id in self.answers)
        return f"Score: {right}/{total}   (answered {answered}; digits pick, r retries)"

    def on_quiz_question_answered(self, event: QuizQuestion.Answered) -> None:
        if event.option is None:
            self.answers.pop(event.question.id, None)
        else:
            self.answers[event.question.id] = event.option
        self.query_one("#score", Static).update(self._score_text())
