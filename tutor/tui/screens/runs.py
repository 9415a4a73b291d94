"""Browse the runs on disk (what `tutor runs` lists), open one, or overlay several to compare."""

from __future__ import annotations

from pathlib import Path

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.widgets import Footer, OptionList, Static

from mini_envs.catalog import goal_success
from tutor.tui.screens.base import TutorScreen
from tutor.tui.widgets.cursor_list import CursorList


def read_runs(root: Path | None = None) -> list[dict]:
    """Every run under ``root``, newest first (``rundir.list_runs``; broken runs included)."""
    from algorithms import rundir

    try:
        runs = rundir.list_runs(root)
    except rundir.RunDirError:
        return []
    for run in runs:
        run["path"] = run["run_dir"]
    return runs


class RunsScreen(TutorScreen):
    HELP_TITLE = "the runs browser"
    BINDINGS = [
        # priority: the list's own Enter would hide it from the footer and the help
        Binding("enter", "open", "Open", id="runs.open", priority=True,
                tooltip="open the run: live if it is training, else from its files"),
        Binding("space", "mark", "Mark", id="runs.mark", tooltip="mark / unmark for a comparison"),
        Binding("c", "compare", "Compare marked", id="runs.compare",
                tooltip="overlay the marked runs' curves"),
        Binding("n", "new", "New run", id="runs.new", tooltip="the train form"),
        Binding("question_mark", "app.show_help_screen", "Help", id="runs.help"),
        Binding("escape,q", "app.go_home", "Home", id="runs.home"),
    ]

    def __init__(self, root: Path | None = None) -> None:
        super().__init__()
        self.root = root
        self.marked: set[str] = set()
        self.runs: list[dict] = []

    def compose(self) -> ComposeResult:
        yield Static(" Runs · enter opens, space marks, c compares the marked runs", id="title-bar")
        yield CursorList(id="runs")  # the cursor row starts with ▶: it shows without colour
        yield Static("", id="runs-hint")
        yield Footer()

    def on_mount(self) -> None:
        self.runs = read_runs(self.root)
        self.refresh_list()

    def refresh_list(self) -> None:
        options = self.query_one("#runs", CursorList)
        options.set_rows([(self.prompt(run), run["path"]) for run in self.runs])
        if not self.runs:
            from algorithms.rundir import runs_root

            self.query_one("#runs-hint", Static).update(
                f" No runs yet in {self.root or runs_root()}. Press n to start one.")
        options.focus()

    def prompt(self, run: dict) -> Text:
        """A run's two lines: marked for a comparison (●) and its label; then its id, status,
        steps and returns (the cursor's ▶ goes in front, CursorList's column)."""
        recent = run.get("recent_return")
        recent = recent if isinstance(recent, int | float) else None
        final = run.get("eval") if isinstance(run.get("eval"), dict) else {}
        success = goal_success(final, run.get("env_id", ""))
        evaluation = final.get("mean_return")
        evaluation = evaluation if isinstance(evaluation, int | float) else None
        mark = "● " if run["path"] in self.marked else "  "
        label = str(run.get("label") or run.get("algo") or run["name"])
        status = str(run.get("status", ""))
        details = [run["name"], status, f"{int(run.get('steps', 0)):,} steps"]
        if recent is not None:
            details.append(f"return {recent:.1f}")
        if success is not None:
            details.append(f"eval {success:.0%}")  # a rate: the % says it (80 columns)
        elif evaluation is not None:
            details.append(f"eval {evaluation:.1f}")
        return Text.assemble((mark, "bold"), (label, "bold"), "\n  ",
                             (" · ".join(details), "dim" if status != "running" else "yellow"))

    def _current(self) -> str | None:
        options = self.query_one("#runs", OptionList)
        if options.highlighted is None or not self.runs:
            return None
        return options.get_option_at_index(options.highlighted).id

    def action_open(self) -> None:
        path = self._current()
        if path:
            self.app.open_recorded([Path(path)])

    def action_mark(self) -> None:
        path = self._current()
        if path:
            self.marked.symmetric_difference_update({path})
            self.refresh_list()

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        if event.option.id:
            self.app.open_recorded([Path(event.option.id)])

    def action_compare(self) -> None:
        if len(self.marked) < 2:
            self.notify("Mark two or more runs with space first.", timeout=3)
            return
        self.app.open_recorded([Path(p) for p in sorted(self.marked)], title="compare")

    def action_new(self) -> None:
        self.app.open_train_form()
