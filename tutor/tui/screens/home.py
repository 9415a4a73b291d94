"""The home screen: the ten chapters with the learner's progress, "continue" first."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.widgets import Footer, OptionList, Static

from chapters.index import ChapterInfo, chapter_index
from tutor.progress import parts_tried
from tutor.tui.screens.base import TutorScreen
from tutor.tui.widgets.cursor_list import CursorList


def progress_cells(app, chapter: ChapterInfo) -> tuple[str, str, str]:
    """The read / simulations / quiz columns of one chapter's row."""
    ch = app.progress.chapters.get(chapter.id)
    parts = chapter.parts
    tried = parts_tried(ch)
    read = "✓ read" if ch and ch.read else ("… open" if ch else "")
    sims = f"{tried}/{parts} tried" if parts else ""
    right = sum(1 for ok in ch.quiz_correct.values() if ok) if ch else 0
    quiz = f"quiz {right}/{chapter.questions}" if chapter.questions else ""
    return read, sims, quiz


class HomeScreen(TutorScreen):
    """Pick a chapter. Enter opens it; the first row continues where you left off."""

    HELP_TITLE = "home"

    BINDINGS = [
        Binding("q", "quit", "Quit", id="home.quit",
                tooltip="quit; as the first key after coming back from a chapter (or any screen) "
                        "it asks first, and q again quits; ctrl+q quits at once"),
        Binding("question_mark", "app.show_help_screen", "Help", id="home.help"),
        Binding("c", "calculator", "Calculator", id="home.calculator",
                tooltip="the calculator: any of the lecture's quantities, line by line"),
        Binding("t", "train", "Train", id="home.train", tooltip="the train form: start a run"),
        Binding("r", "runs", "Runs", id="home.runs",
                tooltip="the runs browser: open, re-attach to or compare runs"),
    ]

    def compose(self) -> ComposeResult:
        yield Static(" rl-tutor · advanced model-free RL: NPG, TRPO, PPO, DDPG, TD3, SAC",
                     id="title-bar")
        yield CursorList(id="chapters")  # the cursor row starts with ▶: it shows without colour
        yield Static("", id="home-hint")
        yield Footer()

    def on_mount(self) -> None:
        # the list is filled by on_screen_resume, which also runs when home first shows
        notice = self.app.progress.notice
        if notice:
            self.notify(notice, severity="warning", timeout=8)
            self.app.progress.notice = ""

    #: seconds between looks for runs training in the background
    ACTIVE_RUNS_EVERY = 3.0

    # --- quitting: q quits, but not as the key right after coming back ------------------------
    # q goes home from a chapter (and the runs browser), so "esc q" or "q q" there would leave
    # the app by accident: the first key on home after coming back from a full screen, if it is
    # q, only asks. Counted in keys, not seconds: the ask does not depend on how fast one types.
    _keys_since_back: int | None = None  # None: not come back from a screen (first shown)
    _away = False  # a full screen covers home (not a modal such as help or the palette)

    def on_screen_suspend(self) -> None:
        from textual.screen import ModalScreen

        self._away = not isinstance(self.app.screen, ModalScreen)

    def on_key(self, _event) -> None:
        # runs before the key's binding: the q that asks is key 1, the q after it key 2
        if self._keys_since_back is not None:
            self._keys_since_back += 1

    async def action_quit(self) -> None:
        if self._keys_since_back == 1:
            self.notify("Back on the home screen: q again quits (ctrl+q quits at once).",
                        title="Quit?", timeout=5)
            return
        await self.app.action_quit()

    def on_screen_resume(self) -> None:
        if self._away:
            self._keys_since_back, self._away = 0, False
        self.active: list[dict] = getattr(self, "active", [])
        self.refresh_list()
        # the runs folder is read after the first frame, so home paints as fast as ever
        self.call_after_refresh(self.look_for_active_runs)
        if not getattr(self, "_watching", False):
            self._watching = True
            self.set_interval(self.ACTIVE_RUNS_EVERY, self.look_for_active_runs)

    def look_for_active_runs(self) -> None:
        """Runs still training (started here earlier, or left running when the tutor quit) come
        first on the list, so a run is never lost from sight."""
        if self.app.screen is not self:
            return
        from algorithms import rundir

        try:
            runs = [r for r in rundir.list_runs() if r.get("status") == "running"]
        except rundir.RunDirError:
            runs = []
        # an experiment's runs queued for a CPU have no run directory yet: the app knows them,
        # and one line says how many (Enter shows them with the runs they wait for)
        queued = self.app.runs.waiting()
        if queued:
            runs.append({"run_dir": str(queued[0].run_dir), "name": queued[0].run_dir.name,
                         "waiting": len(queued), "label": queued[0].data.title})
        keys = [(r["run_dir"], r.get("steps")) for r in runs]
        first_look, self._looked = not getattr(self, "_looked", False), True
        if keys != [(r["run_dir"], r.get("steps")) for r in self.active]:
            options = self.query_one("#chapters", CursorList)
            untouched = options.highlighted in (None, 0)
            self.active = runs
            self.refresh_list()
            if first_look and untouched and runs:
                # the tutor just opened on runs left training: the cursor starts on the first,
                # so Enter watches it (later, a row added above keeps the cursor where it is)
                options.highlighted = 0

    def refresh_list(self) -> None:
        options = self.query_one("#chapters", CursorList)
        chapters = chapter_index()
        last = self.app.progress.last_chapter
        rows = []
        for run in getattr(self, "active", []):
            label = str(run.get("label") or run["name"])
            if run.get("waiting"):
                more = run["waiting"] - 1
                line = Text.assemble(("◌ waiting for a CPU: ", "bold"), label,
                                     f" and {more} more" if more else "")
            else:
                line = Text.assemble(("● training: ", "bold yellow"), label,
                                     f" · {int(run.get('steps', 0)):,} steps")
            rows.append((line, f"run:{run['run_dir']}"))
        if last is not None and 0 <= last < len(chapters):
            rows.append((Text.assemble(("Continue: ", "bold"),
                                       f"chapter {last} · {chapters[last].title}"), "continue"))
        for ch in chapters:
            read, sims, quiz = progress_cells(self.app, ch)
            title = ch.title if len(ch.title) <= 44 else ch.title[:43] + "…"
            line = Text.assemble((f"{ch.id} ", "bold"), f"{title:<45}", (f"{read:<7}", "green"),
                                 f"{sims:<9} ", (quiz, "cyan"))
            rows.append((line, f"chapter-{ch.id}"))
        options.set_rows(rows)
        options.focus()
        self._show_summary()

    def _show_summary(self) -> None:
        options = self.query_one("#chapters", OptionList)
        hint = self.query_one("#home-hint", Static)
        index = options.highlighted
        if index is None:
            return
        option_id = options.get_option_at_index(index).id or ""
        chapters = chapter_index()
        if option_id.startswith("run:"):
            hint.update(" Enter: watch this run live (its charts, the env, pause and stop).")
            return
        if option_id == "continue":
            chapter = chapters[self.app.progress.last_chapter]
        else:
            chapter = chapters[int(option_id.split("-")[1])]
        hint.update(f" {chapter.summary}")

    def on_option_list_option_highlighted(self, _event: OptionList.OptionHighlighted) -> None:
        self._show_summary()

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        option_id = event.option.id or ""
        if option_id.startswith("run:"):
            from pathlib import Path

            self.app.open_active(Path(option_id[4:]))
        elif option_id == "continue":
            self.app.open_chapter(self.app.progress.last_chapter)
        elif option_id.startswith("chapter-"):
            self.app.open_chapter(int(option_id.split("-")[1]))

    def action_calculator(self) -> None:
        self.app.open_calculator()

    def action_train(self) -> None:
        self.app.open_train_form()

    def action_runs(self) -> None:
        self.app.open_runs()
