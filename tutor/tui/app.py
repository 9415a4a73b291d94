"""The Learn mode: a Textual app through the ten chapters, with a command palette and saved progress."""

from __future__ import annotations

from collections.abc import Iterable
from functools import partial
from pathlib import Path

from textual.app import App, SystemCommand
from textual.binding import Binding
from textual.command import DiscoveryHit, Hit, Hits, Provider
from textual.screen import Screen

from tutor.progress import Progress


class JumpProvider(Provider):
    """Command palette entries: every chapter, every simulation and lab, every calculator."""

    def _entries(self) -> list[tuple[str, str, object]]:
        from chapters.loader import load_chapters
        from tutor.tui.screens.calculator import EXAMPLES
        from tutor.tui.widgets.registry import LABS, SIMULATIONS

        app: TutorApp = self.app  # type: ignore[assignment]
        entries = []
        for ch in load_chapters():
            entries.append((f"Chapter {ch.id}: {ch.title}", ch.summary, partial(app.open_chapter, ch.id)))
            for block in ch.blocks:
                if block.kind in ("sim", "lab") and block.text in (SIMULATIONS | LABS):
                    kind = "Simulation" if block.kind == "sim" else "Lab"
                    entries.append((f"{kind}: {block.text} (chapter {ch.id})", ch.title,
                                    partial(app.open_chapter, ch.id, focus=block.text)))
                elif block.kind == "code":
                    from tutor.labs.catalog import lab

                    kind = "Debug lab" if lab(block.text).debug else "Code lab"
                    entries.append((f"{kind}: {block.text} (chapter {ch.id})", ch.title,
                                    partial(app.open_lab, block.text)))
        for name, example in EXAMPLES.items():
            entries.append((f"Calculator: {name}", example, partial(app.open_calculator, name)))
        return entries

    async def discover(self) -> Hits:
        for title, help_text, callback in self._entries():
            yield DiscoveryHit(title, callback, help=help_text)

    async def search(self, query: str) -> Hits:
        matcher = self.matcher(query)
        for title, help_text, callback in self._entries():
            score = matcher.match(title)
            if score > 0:
                yield Hit(score, matcher.highlight(title), callback, help=help_text)


class TutorApp(App):
    """rl-tutor's Learn mode."""

    TITLE = "rl-tutor"
    CSS_PATH = Path(__file__).parent / "styles" / "app.tcss"
    COMMANDS = App.COMMANDS | {JumpProvider}
    ENABLE_COMMAND_PALETTE = True
    BINDINGS = [
        Binding("question_mark", "show_help_screen", "Help", id="app.help", show=False),
        # F1 too, for where ? is typed as text (the calculator's line, a lab's editor and fields)
        Binding("f1", "show_help_screen", "Help", id="app.help.f1", show=False),
        Binding("ctrl+q", "quit", "Quit", id="app.quit", show=False),
    ]

    def __init__(self, start_chapter: int | None = None, progress_path: Path | None = None,
                 start_runs: list | None = None, start_title: str = "",
                 start_lab: str | None = None, start_verdict=None) -> None:
        super().__init__()
        self.progress = Progress.load(progress_path)
        self.progress.claim()  # a first start writes its quiz seed at once (Progress.claim)
        self.start_chapter = start_chapter
        self.start_runs = start_runs or []  # RunSpecs to start training at once
        self.start_title = start_title
        self.start_verdict = start_verdict  # the Train screen's last word on the started runs
        self.start_lab = start_lab  # a code lab to open at once
        self._too_small = False
        from tutor.runs.queue import RunQueue
        from tutor.runs.warmup import Warmer

        self.runs = RunQueue()  # every run this app started or follows, and those waiting
        self.warmer = Warmer(self.runs)  # compiles the run the Train form describes, meanwhile
        self.runs.wait_for = self.warmer.compiling
        self._experiments: dict[str, list] = {}  # experiment -> its sessions, in order
        self._home_shown = False  # screens go on the stack only after the home screen is there

    # --- lifecycle ----------------------------------------------------------------------------
    def get_default_screen(self) -> Screen:
        # home is the bottom screen itself: one screen less to build before the first frame
        from tutor.tui.screens.home import HomeScreen

        return HomeScreen()

    def on_mount(self) -> None:
        if self.start_chapter is not None:
            self.open_chapter(self.start_chapter)
        elif self.start_runs:
            self.start_training(self.start_runs, self.start_title, verdict=self.start_verdict)
        elif self.start_lab:
            self.open_lab(self.start_lab)
        self._home_shown = True
        self.call_after_refresh(self.check_size)
        self.set_interval(self.TEND_RUNS_EVERY, self.tend_runs)
        # a learner's first run starts warm: the default PPO program compiles while they read
        self.set_timer(self.WARM_DEFAULT_AFTER, self.warmer.want_default)

    def on_resize(self) -> None:
        self.check_size()

    def check_size(self) -> None:
        from tutor.tui.screens.small import MIN_HEIGHT, MIN_WIDTH, TooSmallScreen

        if not self._home_shown:
            return
        small = self.size.width < MIN_WIDTH or self.size.height < MIN_HEIGHT
        if small and not self._too_small:
            self._too_small = True
            self.push_screen(TooSmallScreen())
        elif not small and self._too_small:
            self._too_small = False
            if isinstance(self.screen, TooSmallScreen):
                self.pop_screen()

    def save_progress(self) -> None:
        try:
            self.progress.save()
        except OSError as exc:
            self.notify(f"Could not save progress: {exc}", severity="error", timeout=6)

    def on_unmount(self) -> None:
        self.warmer.stop()
        self._remember_chapter_position()
        self.save_progress()

    # --- quitting with runs in flight ---------------------------------------------------------
    def running_sessions(self) -> list:
        """Every run this app follows that has not ended: training, or waiting for a CPU."""
        return self.runs.live()

    async def action_quit(self) -> None:
        """Quit; with runs training, ask first: stop them (keeping what they learned), leave
        them running, or stay."""
        running = self.running_sessions()
        if not running:
            self.exit()
            return
        from tutor.tui.screens.quit import QuitScreen

        if not isinstance(self.screen, QuitScreen):
            self.push_screen(QuitScreen(running))

    # --- the Train mode -----------------------------------------------------------------------
    def open_train_form(self, algo: str = "ppo") -> None:
        from tutor.tui.screens.train_form import TrainFormScreen

        self._remember_chapter_position()
        self._replace_top(TrainFormScreen(algo))

    def start_training(self, specs: list, title: str = "", verdict=None,
                       by_time: bool = False) -> list:
        """Queue one run per spec (``self.runs`` starts them as CPUs free up) and show them
        live; ``verdict(runs)``, if given, is the status line's last word once every run has
        ended."""
        self.warmer.started(specs)
        started = self.runs.submit(specs)
        self.open_sessions(started, title, verdict, by_time)
        return started

    #: Seconds between looks at the runs this app follows, wherever the learner is.
    TEND_RUNS_EVERY = 0.4
    #: Seconds after start before the default PPO cart-pole run compiles in the background.
    WARM_DEFAULT_AFTER = 3.0

    def tend_runs(self) -> None:
        """Keep every run moving while the learner reads elsewhere: read what the live runs
        wrote, and start the ones waiting as CPUs free up (not while the quit dialog asks); keep
        the background compile going, or out of the way of training."""
        self.warmer.tend()
        self.runs.tend()

    def session_for(self, run_dir) -> object:
        """The session following ``run_dir``: this app's own, or a new one attached to it."""
        return self.runs.attach(run_dir)

    def start_experiment(self, name: str) -> None:
        """Start a chapter's experiment; or show it if it is training already, or if an earlier
        tutor left it half done (then offer to start the runs that never started)."""
        from tutor.runs import batches
        from tutor.runs.experiments import EXPERIMENTS

        experiment = EXPERIMENTS[name]
        verdict = partial(self._experiment_outcome, name)
        ours = self._experiments.get(name, [])
        if any(s.running for s in ours):
            # started from this app: all its runs, finished, training and queued, in their order
            self.notify(f"“{experiment.title}” is training already: here it is.", timeout=4)
            self.open_sessions(ours, experiment.title, verdict, experiment.by_time)
            return
        batch = batches.load(name)
        if batch is not None and not batch.complete():
            # an earlier tutor left it: its runs found again, the ones that never started offered
            sessions = [self.session_for(d) for d in batch.started()]
            self._experiments[name] = sessions
            pending = batch.pending()
            if pending:
                from tutor.tui.screens.resume import ResumeBatchScreen

                self.open_sessions(sessions, experiment.title, verdict, experiment.by_time)
                self.push_screen(ResumeBatchScreen(experiment.title, batch),
                                 partial(self._resume_batch, name, batch))
                return
            if any(s.running for s in sessions):
                self.notify(f"“{experiment.title}” is training already: here it is.", timeout=4)
                self.open_sessions(sessions, experiment.title, verdict, experiment.by_time)
                return
        left = [self.session_for(d) for d in self._left_running(name)]
        if left:  # left running by a tutor from before experiments kept their batch
            self.notify(f"“{experiment.title}” is training already: here it is.", timeout=4)
            self.open_sessions(left, experiment.title, verdict, experiment.by_time)
            return
        specs = experiment.specs(name)
        self._experiments[name] = self.start_training(specs, experiment.title, verdict=verdict,
                                                      by_time=experiment.by_time)
        try:
            batches.save(name, self._experiments[name])
        except OSError as exc:
            self.notify(f"Could not record the experiment's runs: {exc}", severity="warning",
                        timeout=5)

    @staticmethod
    def _left_running(name: str) -> list[Path]:
        """Run directories of experiment ``name`` whose process still trains."""
        from algorithms import rundir

        try:
            return [Path(s["run_dir"]) for s in rundir.list_runs()
                    if s.get("status") == "running" and s.get("experiment") == name]
        except rundir.RunDirError:
            return []

    def _resume_batch(self, name: str, batch, start: bool | None) -> None:
        """The answer to "start the runs that never started?": yes queues them beside the ones
        found again; no leaves the experiment as it is."""
        from tutor.runs import batches
        from tutor.runs.experiments import EXPERIMENTS

        if not start:
            return
        sessions = self._experiments.get(name, [])
        added = self.runs.submit(batch.pending_specs())
        ordered = batch.order(sessions + added)
        self._experiments[name] = ordered
        try:
            batches.save(name, ordered)
        except OSError as exc:
            self.notify(f"Could not record the experiment's runs: {exc}", severity="warning",
                        timeout=5)
        self.open_sessions(ordered, EXPERIMENTS[name].title,
                           partial(self._experiment_outcome, name), EXPERIMENTS[name].by_time)

    @staticmethod
    def _experiment_outcome(name: str, runs: list) -> str:
        """The one line saying what the experiment's runs showed ("" when they cannot say yet)."""
        from tutor.runs.experiments import EXPERIMENTS, outcome

        experiment = EXPERIMENTS[name]
        seeds = len(experiment.seeds)
        if len(runs) != len(experiment.runs) * seeds:
            return ""
        first = runs[::seeds]  # each run's first seed, in the order of experiment.runs
        try:
            said = outcome(name, first)
        except (ValueError, KeyError, IndexError, TypeError, ZeroDivisionError):
            return ""
        return said if seeds == 1 else f"seed {experiment.seeds[0]}: {said} (all {seeds} seeds: v)"

    def open_sessions(self, sessions: list, title: str = "", verdict=None,
                      by_time: bool = False) -> None:
        from tutor.tui.screens.train import TrainScreen

        self._remember_chapter_position()
        self._replace_top(TrainScreen(list(sessions), title, verdict=verdict, by_time=by_time))

    def open_recorded(self, run_dirs: list, title: str = "") -> None:
        """Show runs: a live one re-attached (charts moving, its controls working), a finished
        one from its files."""
        from algorithms import rundir
        from tutor.tui.screens.train import TrainScreen

        entries = []
        for path in run_dirs:
            try:
                status = rundir.read_summary(Path(path)).get("status")
            except rundir.RunDirError:
                status = "broken"
            if status == "running" or self.runs.get(path) is not None:
                entries.append(self.session_for(path))
            else:
                entries.append(rundir.read_history(path))
        self._replace_top(TrainScreen(entries, title))

    def open_active(self, run_dir: Path) -> None:
        """Show a run found on the home screen: with the rest of its experiment when this app
        started it as one (so the experiment's queue and its last word stay together)."""
        for name, sessions in self._experiments.items():
            if any(s.run_dir == Path(run_dir) for s in sessions) and any(s.running for s in sessions):
                self.start_experiment(name)
                return
        self.open_recorded([run_dir])

    def open_runs(self) -> None:
        from tutor.tui.screens.runs import RunsScreen

        self._replace_top(RunsScreen())

    # --- navigation ---------------------------------------------------------------------------
    def _remember_chapter_position(self) -> None:
        # duck-typed so quitting from home never imports the chapter screen (and Markdown)
        for screen in self.screen_stack:
            remember = getattr(screen, "remember_position", None)
            if remember is not None and screen.is_mounted:
                remember()

    def open_chapter(self, chapter_id: int, focus: str | None = None) -> None:
        from chapters.loader import load_chapters
        from tutor.tui.screens.chapter import ChapterScreen

        chapters = load_chapters()
        chapter_id = max(0, min(int(chapter_id), len(chapters) - 1))
        self._remember_chapter_position()
        screen = ChapterScreen(chapters[chapter_id])
        self._replace_top(screen)
        if focus:
            self.call_after_refresh(partial(self._focus_part, screen, focus))

    def _focus_part(self, screen: Screen, slug: str) -> None:
        from tutor.tui.widgets.base import Interactive

        for widget in screen.query(Interactive):
            if widget.slug == slug:
                widget.scroll_visible(top=True, animate=False)
                widget.focus()
                return

    def open_lab(self, name: str) -> None:
        """The code lab's editor screen: your file beside its checks."""
        from tutor.tui.screens.lab import LabScreen

        self._remember_chapter_position()
        self._replace_top(LabScreen(name))

    def open_calculator(self, start: str = "clip") -> None:
        from tutor.tui.screens.calculator import CalculatorScreen

        self._remember_chapter_position()
        self._replace_top(CalculatorScreen(start))

    def _replace_top(self, screen: Screen) -> None:
        from tutor.tui.screens.home import HomeScreen

        if isinstance(self.screen, HomeScreen):
            self.push_screen(screen)
        else:
            self.switch_screen(screen)

    def go_home(self) -> None:
        from tutor.tui.screens.home import HomeScreen

        self._remember_chapter_position()
        while len(self.screen_stack) > 1 and not isinstance(self.screen, HomeScreen):
            self.pop_screen()

    def action_go_home(self) -> None:
        self.go_home()

    def action_show_help_screen(self) -> None:
        from tutor.tui.screens.help import HelpScreen

        if isinstance(self.screen, HelpScreen):
            self.screen.dismiss()  # F1 closes it again, as ? does
        else:
            self.push_screen(HelpScreen(self.screen))

    def get_system_commands(self, screen: Screen) -> Iterable[SystemCommand]:
        yield from super().get_system_commands(screen)
        yield SystemCommand("Home", "Back to the chapter list", self.go_home)
        yield SystemCommand("Help", "Every key of the tutor", self.action_show_help_screen)


def run_app(chapter: int | None = None) -> None:
    """Open the tutor (optionally at a chapter)."""
    TutorApp(start_chapter=chapter).run()


def run_training_app(specs: list, title: str = "", verdict=None) -> None:
    """Open the tutor straight on the Train screen with these runs started (`tutor train` and
    `tutor lab train` without --headless)."""
    TutorApp(start_runs=specs, start_title=title, start_verdict=verdict).run()
