"""The chapter screen: the text, its simulations, labs and computed tables inline, and its quiz."""

from __future__ import annotations

from dataclasses import replace

from rich.console import Group
from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.widgets import Footer, Markdown, Static

from calculators.derivation import Table
from chapters.loader import Block, Chapter, load_chapters
from tutor.runs.experiments import EXPERIMENTS
from tutor.tui.screens.base import TutorScreen
from tutor.tui.widgets.base import Interactive
from tutor.tui.widgets.derivation_view import Worked
from tutor.tui.widgets.quiz import Quiz, QuizQuestion


def table_renderable(block: Block) -> Table:
    """A computed sweep (``::: table``): the calculator's Table, which renders itself in Rich."""
    (table,) = block.derivation().tables
    return table


def try_renderable(name: str) -> Group:
    """A ``::: try`` block: the experiment and the commands that run it for real."""
    experiment = EXPERIMENTS[name]
    lines = [Text(f"Try it for real (press t): {experiment.title}", style="bold"),
             Text(experiment.question, style="italic")]
    lines += [Text(f"  $ {cmd}") for cmd in experiment.commands()]
    return Group(*lines)


class ChapterScreen(TutorScreen):
    """One chapter. n/p move between chapters, q goes home, Tab walks the interactive parts."""

    HELP_TITLE = "a chapter"

    BINDINGS = [
        Binding("n", "next_chapter", "Next ch.", id="chapter.next"),
        Binding("p", "previous_chapter", "Prev ch.", id="chapter.previous"),
        Binding("q,escape", "home", "Home", id="chapter.home"),
        Binding("question_mark", "help", "Help", id="chapter.help"),
        Binding("tab", "focus_next", "Next part", show=False),
        Binding("shift+tab", "focus_previous", "Prev part", show=False),
        Binding("g", "jump_quiz", "Quiz", id="chapter.quiz"),
        Binding("t", "try_it", "Try it", id="chapter.try"),
    ]

    #: the chapter's own keys left out of the footer while a simulation, lab or question has the
    #: focus, so the part's keys fit at 80 columns; they still work, and ? lists them
    PART_HIDES = ("n", "p", "g", "t")

    @property
    def active_bindings(self) -> dict:
        bindings = super().active_bindings
        focused = self.focused
        if focused is None or focused is self.query_one("#chapter-body"):
            return bindings
        for key in self.PART_HIDES:
            active = bindings.get(key)
            if active is not None and active.node is self:
                bindings[key] = active._replace(binding=replace(active.binding, show=False))
        return bindings

    def __init__(self, chapter: Chapter) -> None:
        super().__init__(name=f"chapter-{chapter.id}")
        self.chapter = chapter
        self.total = len(load_chapters())

    def compose(self) -> ComposeResult:
        ch = self.chapter
        yield Static(f" Chapter {ch.id} · {ch.title}  ({ch.id + 1}/{self.total})", id="title-bar")
        with VerticalScroll(id="chapter-body"):
            for block in ch.blocks:
                yield from self._block_widgets(block)
            if ch.quiz or ch.fresh:
                mine = self.app.progress.chapter(ch.id)
                yield Quiz(ch.quiz, mine.quiz, ch.fresh, mine.attempts, self.app.progress.quiz_seed)
            yield Static("End of chapter. n: next chapter · q: home", id="chapter-end")
        yield Footer()

    def _block_widgets(self, block: Block):
        from tutor.tui.widgets.registry import widget_class

        if block.kind == "text":
            yield Markdown(block.text, classes="prose")
        elif block.kind in ("sim", "lab"):
            yield widget_class(block.kind, block.text)()
        elif block.kind == "code":
            from tutor.tui.widgets.code_lab import CodeLabCard

            yield CodeLabCard(block.text)
        elif block.kind == "table":
            yield Static(table_renderable(block), classes="computed-table")
        elif block.kind == "derivation":
            yield Static(Worked(block.derivation()), classes="derivation")
        elif block.kind == "try":
            yield Static(try_renderable(block.text), classes="try")

    def on_mount(self) -> None:
        progress = self.app.progress
        progress.visit(self.chapter.id)
        self.app.save_progress()
        body = self.query_one("#chapter-body", VerticalScroll)
        scroll = progress.chapter(self.chapter.id).scroll
        if scroll:
            self.call_after_refresh(lambda: body.scroll_to(y=scroll * body.max_scroll_y, animate=False))
        self.watch(body, "scroll_y", self._scrolled, init=False)
        body.focus()

    def _scrolled(self, _old: float, new: float) -> None:
        body = self.query_one("#chapter-body", VerticalScroll)
        if body.max_scroll_y and new >= body.max_scroll_y - 1:
            ch = self.app.progress.chapter(self.chapter.id)
            if not ch.read:
                self.app.progress.mark_read(self.chapter.id)
                self.app.save_progress()

    def remember_position(self) -> None:
        body = self.query_one("#chapter-body", VerticalScroll)
        fraction = body.scroll_y / body.max_scroll_y if body.max_scroll_y else 0.0
        self.app.progress.chapter(self.chapter.id).scroll = round(fraction, 4)
        self.app.save_progress()

    # --- messages from the parts ----------------------------------------------------------
    def on_interactive_tried(self, event: Interactive.Tried) -> None:
        if event.kind == "sim":
            self.app.progress.try_sim(self.chapter.id, event.slug)
        elif event.kind == "lab":  # a hand lab touched counts as tried, solved or not
            self.app.progress.chapter(self.chapter.id).labs.setdefault(event.slug, [])
        self.app.save_progress()

    def on_interactive_solved(self, event: Interactive.Solved) -> None:
        self.app.progress.solve_lab(self.chapter.id, event.slug, event.task)
        self.app.save_progress()

    def on_quiz_question_answered(self, event: QuizQuestion.Answered) -> None:
        progress = self.app.progress
        if event.option is None:
            progress.clear_answer(self.chapter.id, event.question.id, event.attempt)
        else:
            progress.answer(self.chapter.id, event.question.id, event.option, event.correct)
        self.app.save_progress()

    # --- actions --------------------------------------------------------------------------
    def action_next_chapter(self) -> None:
        if self.chapter.id + 1 < self.total:
            self.app.open_chapter(self.chapter.id + 1)
        else:
            self.notify("This was the last chapter.", timeout=3)

    def action_previous_chapter(self) -> None:
        if self.chapter.id > 0:
            self.app.open_chapter(self.chapter.id - 1)
        else:
            self.notify("This is the first chapter.", timeout=3)

    def action_home(self) -> None:
        self.app.go_home()

    def action_help(self) -> None:
        self.app.action_show_help_screen()

    def action_jump_quiz(self) -> None:
        quizzes = self.query(Quiz)
        if quizzes:
            quiz = quizzes.first()
            quiz.scroll_visible(top=True, animate=False)
            questions = quiz.query(QuizQuestion)
            if questions:
                questions.first().focus()

    def check_action(self, action: str, parameters: tuple) -> bool | None:
        if action == "try_it":
            return bool(self.chapter.directives("try"))
        return True

    def action_try_it(self) -> None:
        """Run the chapter's (first) experiment for real in the Train mode."""
        blocks = self.chapter.directives("try")
        if blocks:
            self.app.start_experiment(blocks[0].text)

    def action_focus_next(self) -> None:
        self.focus_next()

    def action_focus_previous(self) -> None:
        self.focus_previous()
