"""The Train screen: live charts of one run or several, the env acting, and the run controls.

Training runs in separate processes, started and tended by the app's run queue
(``tutor.runs.queue``); this screen redraws what their run directories say a few times a second,
so it stays responsive while JAX compiles. A finished run is shown from its files
(``algorithms.rundir.read_history``): the same history a live one has.
"""

from __future__ import annotations

from pathlib import Path

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.widgets import Footer, Static

from algorithms.rundir import RunHistory
from tutor.render.charts import RunsView, panel_chart, panels, return_chart
from tutor.runs.session import TrainingSession
from tutor.tui.screens.base import TutorScreen
from tutor.tui.widgets.chart import ChartView

POLL_SECONDS = 0.4  # charts update at least twice a second

__all__ = ["TrainScreen", "panels"]


class TrainScreen(TutorScreen):
    """Live (or recorded) runs: charts, the env view, a status line and the controls."""

    HELP_TITLE = ("a training run (the status line: status, env steps, steps per second, time, "
                  "episodes, the mean return of the last 10, and the step at which the "
                  "deterministic evaluation first reached the goal)")

    BINDINGS = [
        Binding("space", "pause", "Pause", id="train.pause",
                tooltip="pause / resume the selected run (it waits between updates)"),
        Binding("x", "stop", "Stop", id="train.stop",
                tooltip="stop after the current update; parameters and a final status are saved"),
        Binding("v", "view", "View", id="train.view",
                tooltip="charts → the env acting with the policy → compare (several runs)"),
        Binding("m", "panel", "Metric", id="train.panel",
                tooltip="next metric panel: losses; KL and clip fraction; entropy and α; critic"),
        Binding("i", "inspect", "Inspect", id="train.inspect",
                tooltip="the chapter's table filled with an update's own samples (its probe)"),
        Binding("question_mark", "app.show_help_screen", "Help", id="train.help"),
        Binding("escape,q", "app.go_home", "Home", id="train.home",
                tooltip="home; running runs keep training and stay on the home screen"),
        Binding("s", "seed_lines", "Seed lines", id="train.seeds", show=False,
                tooltip="in the seeds view: each seed's own line over the spread, or not"),
        Binding("w", "save", "Save", id="train.save", show=False,
                tooltip="save the latest parameters now, to checkpoint.npz in the run directory"),
        Binding("k", "xaxis", "Steps/sec", id="train.xaxis", show=False,
                tooltip="x axes in env steps or in seconds (sample efficiency vs wall clock)"),
        Binding("left_square_bracket", "select(-1)", "Prev run", id="train.previous",
                show=False, tooltip="previous run of this screen"),
        Binding("right_square_bracket", "select(1)", "Next run", id="train.next", show=False,
                tooltip="next run of this screen"),
        Binding("n", "new", "New", id="train.new", show=False, tooltip="the train form"),
        Binding("f2", "runs", "Runs", id="train.runs", show=False, tooltip="the runs browser"),
    ]

    VIEWS = ("charts", "env", "compare")
    SEED_VIEWS = ("seeds", "compare", "charts", "env")  # several seeds of one setting

    def __init__(self, entries: list[TrainingSession | RunHistory], title: str = "",
                 verdict=None, by_time: bool = False) -> None:
        super().__init__()
        self.entries = entries
        self.heading = title
        self.verdict = verdict  # (runs' histories) -> the status line once every run has ended
        self.selected = 0
        self.show_seed_lines = False
        self.view = ("seeds" if self.is_seed_group() else
                     "compare" if len(entries) > 1 else "charts")
        self.panel_index = 0
        self.by_time = by_time
        self._seen: tuple = ()
        # the checkpoint each session had at the last look: a new one is announced
        self._saved = {id(e): e.saved for e in entries if isinstance(e, TrainingSession)}
        self._replay = None  # plays an ended run's policy in the env view

    # --- data ---------------------------------------------------------------------------------
    def data(self, i: int | None = None) -> RunHistory:
        entry = self.entries[self.selected if i is None else i]
        return entry.data if isinstance(entry, TrainingSession) else entry

    def frame(self, i: int | None = None) -> str:
        entry = self.entries[self.selected if i is None else i]
        return entry.frame if isinstance(entry, TrainingSession) else ""

    def is_seed_group(self) -> bool:
        """Runs in seed groups (tutor train --seeds, an experiment on several seeds), each group
        of at least two: drawn as their spread."""
        groups = self.groups()
        return bool(groups) and all(len(members) > 1 for members in groups.values()) and sum(
            len(m) for m in groups.values()) == len(self.entries)

    def groups(self) -> dict[str, list[int]]:
        """Group name -> the indices of its runs (runs outside any group left out)."""
        out: dict[str, list[int]] = {}
        for i in range(len(self.entries)):
            group = self.data(i).group
            if group:
                out.setdefault(group, []).append(i)
        return out

    def group_name(self, indices: list[int]) -> str:
        """A group's name: its runs' common title without the seed ("PPO ε = 0.1")."""
        import re

        titles = [re.sub(r"\s*\bs\d+$", "", self.data(i).title) for i in indices]
        return titles[0] if len(set(titles)) == 1 else self.data(indices[0]).group

    def titles(self) -> list[str]:
        """Each run's title, made unique: a title two runs share gets the run's number."""
        titles = [self.data(i).title for i in range(len(self.entries))]
        return [t if titles.count(t) == 1 else f"{t} #{i + 1}" for i, t in enumerate(titles)]

    def session(self) -> TrainingSession | None:
        entry = self.entries[self.selected]
        return entry if isinstance(entry, TrainingSession) else None

    # --- layout -------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        yield Static("", id="title-bar")
        with Vertical(id="train-charts"):
            yield ChartView(self._return_chart, id="chart-return")
            yield ChartView(self._panel_chart, id="chart-panel")
        yield Static("", id="env-view")
        yield Static("", id="train-status")
        yield Footer()

    def on_mount(self) -> None:
        self.set_interval(POLL_SECONDS, self.tick)
        self.set_interval(0.1, self._refresh_replay)
        self.apply_view()
        self.tick()

    def apply_view(self) -> None:
        self.query_one("#train-charts").display = self.view in ("charts", "compare", "seeds")
        self.query_one("#chart-panel").display = self.view in ("charts", "compare", "seeds")
        self.query_one("#env-view").display = self.view == "env"
        if self.view != "env":
            self._stop_replay()
        self.redraw(force=True)

    # --- the loop -----------------------------------------------------------------------------
    def tick(self) -> None:
        self.app.tend_runs()
        for entry in self.entries:
            if (isinstance(entry, TrainingSession) and entry.saved is not None
                    and entry.saved is not self._saved.get(id(entry))):
                self._saved[id(entry)] = entry.saved  # a checkpoint written since the last look
                self._said_saved(entry)
        self.redraw()

    def _said_saved(self, entry: TrainingSession) -> None:
        if entry.saved["path"]:
            self.notify(f"Saved the step-{entry.saved['step']:,} parameters to "
                        f"{entry.saved['path']}", timeout=5)
        else:
            self.notify("Nothing to save yet: no parameters shared so far.", timeout=4)

    def redraw(self, force: bool = False) -> None:
        seen = tuple((self.data(i).steps, self.data(i).episodes, self.data(i).updates,
                      self.data(i).status, len(self.frame(i))) for i in range(len(self.entries)))
        changed = force or seen != self._seen
        self._seen = seen
        self._update_status()
        if changed:
            self.refresh_bindings()  # a run that ended no longer offers pause and stop
        if not changed:
            return
        if self.view == "env":
            self._update_env()
        else:
            self.query_one("#chart-return", ChartView).redraw()
            self.query_one("#chart-panel", ChartView).redraw()

    #: The title bar's room: two rows of 80 columns.
    TITLE_ROOM = 2 * 80 - 2

    def _update_status(self) -> None:
        self.query_one("#title-bar", Static).update(self.title_text())
        self.query_one("#train-status", Static).update(self.status_text())

    def title_text(self) -> str:
        """Every run's name, the selected one marked ▶; when they do not fit the title's two
        rows (a seed group of fifteen), the selected one and where it stands among them."""
        head = f" Train · {self.heading + ' · ' if self.heading else ''}"
        titles = self.titles()
        names = " · ".join(("▶" if i == self.selected else "") + title
                           for i, title in enumerate(titles))
        if len(head) + len(names) <= self.TITLE_ROOM:
            return head + names
        return (f"{head}▶{titles[self.selected]} (run {self.selected + 1} of {len(titles)}; "
                "[ ] the others)")

    def status_text(self) -> Text:
        """The selected run's status line: what is happening now, in words."""
        if self.view == "seeds":
            return self.seeds_text()
        d = self.data()
        session = self.session()
        if self.verdict is not None and not any(
                isinstance(e, TrainingSession) and e.running for e in self.entries):
            said = self.verdict([self.data(i) for i in range(len(self.entries))])
            if said:
                return Text(said, style="bold")
        if d.status in ("starting", "compiling") and session is not None and not d.updates:
            return Text(f"starting: loading JAX and compiling the update ({session.elapsed():.0f} s"
                        "; a run with knobs compiled before loads them from the cache)")
        recent = d.recent_return
        minutes, seconds = divmod(int(d.wall_time), 60)
        # at most 80 columns: the mean return is of the last 10 episodes (the help says so)
        parts = [d.status, f"{d.steps:,} steps", f"{d.steps_per_second():,.0f}/s",
                 f"{minutes:02d}:{seconds:02d}", f"{d.episodes} ep",
                 f"return {recent:.1f}" if recent is not None else "no episode yet"]
        text = Text("  ".join(parts))
        if d.goal_step is not None and d.goal is not None:
            text.append(f"  goal {d.goal.short()} at {d.goal_step:,}", style="bold")
        elif d.goal is not None and d.goal.metric == "success" and d.last_eval is not None:
            # the training return does not tell a reacher's success: its last evaluation does
            text.append(f"  eval {d.last_eval:.0%} success")
        if d.status in ("error", "broken"):
            return Text(f"{d.status}: {d.message}", style="bold red")
        if d.status == "interrupted":
            return Text(f"interrupted: {d.message}; what it wrote is kept", style="bold yellow")
        if d.message and d.status in ("nan", "stopped"):
            text.append(f"  {d.message}")
        return text

    def seeds_text(self) -> Text:
        """How the seeds are doing: how many are still training, how many reached the goal."""
        runs = [self.data(i) for i in range(len(self.entries))]
        live = sum(1 for e in self.entries if isinstance(e, TrainingSession) and e.running)
        queued = sum(1 for e in self.entries if isinstance(e, TrainingSession) and e.waiting)
        if not live and self.verdict is not None:
            said = self.verdict(runs)
            if said:
                return Text(said, style="bold")
        reached = sorted(d.goal_step for d in runs if d.goal_step is not None)
        groups = len(self.groups())
        parts = [f"{len(runs)} runs in {groups} groups" if groups > 1 else f"{len(runs)} seeds",
                 (f"{live - queued} training, {queued} waiting" if queued else
                  f"{live} training" if live else "all ended")]
        goal = runs[0].goal
        if goal is not None:
            when = f", the median at {reached[len(reached) // 2]:,}" if reached else ""
            parts.append(f"{len(reached)} reached {goal.short()}{when}")
        return Text("  ".join(parts) + "  (s: each seed's line)")

    def _update_env(self) -> None:
        d = self.data()
        view = self.query_one("#env-view", Static)
        replay = self._replay_for(d)
        if replay is not None and replay.frame:
            view.update(Text(replay.frame))
        elif self.frame():
            view.update(Text(self.frame()))
        else:
            view.update(Text("The env view appears once the trainer has shared a policy.",
                             style="italic"))

    def _replay_for(self, d: RunHistory):
        """When the selected run has ended with parameters, play them (best.npz first)."""
        from tutor.runs.replay import Replay

        session = self.session()
        ended = session is None or not session.running
        if not ended or not d.run_dir or d.status in ("broken",):
            self._stop_replay()
            return None
        if self._replay is None or self._replay.run_dir != Path(d.run_dir):
            self._stop_replay()
            self._replay = Replay(Path(d.run_dir)).start()
        return self._replay

    def _refresh_replay(self) -> None:
        if self.view == "env" and self._replay is not None and self._replay.frame:
            self.query_one("#env-view", Static).update(Text(self._replay.frame))

    def _stop_replay(self) -> None:
        if self._replay is not None:
            self._replay.stop()
            self._replay = None

    def on_unmount(self) -> None:
        self._stop_replay()

    # --- charts -------------------------------------------------------------------------------
    def charts_view(self) -> RunsView:
        """What the charts draw now: the runs, their names and groups, and the view's choices."""
        groups = self.groups()
        return RunsView([self.data(i) for i in range(len(self.entries))], self.titles(),
                        [(self.group_name(idx), idx) for idx in groups.values()]
                        if self.view == "seeds" else [],
                        self.view, self.selected, self.by_time, self.show_seed_lines,
                        self.panel_index)

    def _return_chart(self, width: int, height: int):
        return return_chart(self.charts_view(), width, height)

    def _panel_chart(self, width: int, height: int):
        return panel_chart(self.charts_view(), width, height)

    # --- actions ------------------------------------------------------------------------------
    #: Keys that act on a run still training: the footer offers them only for one.
    LIVE_ACTIONS = ("pause", "stop", "save")

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        if action in self.LIVE_ACTIONS:
            session = self.session()
            return session is not None and session.running and not session.waiting
        return True

    def action_pause(self) -> None:
        session = self.session()
        if session is None or not session.running:
            self.notify("This run is not running.", timeout=3)
            return
        session.resume() if session.paused else session.pause()
        self._update_status()

    def action_stop(self) -> None:
        session = self.session()
        if session is not None and session.running:
            session.stop()
            self.notify("Stopping after the current update; the run directory is kept.", timeout=4)
        self._update_status()

    def action_save(self) -> None:
        session = self.session()
        if session is None or not session.running:
            self.notify("Only a running run can be saved; a finished one is on disk.", timeout=3)
            return
        session.save()

    def action_view(self) -> None:
        views = (self.SEED_VIEWS if self.is_seed_group() else
                 self.VIEWS if len(self.entries) > 1 else self.VIEWS[:2])
        self.view = views[(views.index(self.view) + 1) % len(views)] if self.view in views else views[0]
        self.apply_view()

    def action_seed_lines(self) -> None:
        self.show_seed_lines = not self.show_seed_lines
        self.redraw(force=True)

    def action_panel(self) -> None:
        self.panel_index += 1
        self.query_one("#chart-panel", ChartView).redraw()

    def action_xaxis(self) -> None:
        self.by_time = not self.by_time
        self.redraw(force=True)

    def action_select(self, delta: int) -> None:
        self.selected = (self.selected + delta) % len(self.entries)
        self.redraw(force=True)

    def action_new(self) -> None:
        self.app.open_train_form()

    def action_inspect(self) -> None:
        from tutor.tui.screens.inspect import InspectScreen

        d = self.data()
        if not d.run_dir:
            self.notify("This run has no run directory yet.", timeout=3)
            return
        self.app.push_screen(InspectScreen(Path(d.run_dir)))

    def action_runs(self) -> None:
        self.app.open_runs()
