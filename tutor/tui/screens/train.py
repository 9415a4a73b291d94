"""The Train mode: a form to start runs, then live charts, the env acting, and run controls.

Training runs in separate processes (``tutor.runs.session``); this screen only polls their
queues a few times a second and redraws what changed, so it stays responsive while JAX compiles.
"""

from __future__ import annotations

from pathlib import Path

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import Button, Footer, Input, Label, RadioButton, RadioSet, Static

from algorithms.config import ConfigError, FieldInfo, config_class, describe_fields, parse_config
from algorithms.interface import ALGORITHMS, family_of
from algorithms.rundir import new_run_dir
from mini_envs.catalog import envs_for
from tutor.render.charts import ChartSeries, line_chart
from tutor.runs.session import PANELS, RunData, TrainingSession
from tutor.runs.worker import RunSpec
from tutor.tui.screens.base import TutorScreen
from tutor.tui.widgets.chart import ChartView

POLL_SECONDS = 0.4  # charts update at least twice a second
CRITIC_PANEL = PANELS[-1][0]
#: The fields the form asks for in its own boxes (env steps and seed), not among the knobs.
BUDGET_FIELDS = ("total_steps", "seed")


def knobs_of(algo: str) -> list[FieldInfo]:
    """The knobs the form lists for ``algo``: every Config field but the budget and the seed."""
    return [f for f in describe_fields(config_class(algo)) if f.name not in BUDGET_FIELDS]


def knob_label(field: FieldInfo) -> str:
    return f"{field.name} ({field.knob.symbol})" if field.knob.symbol else field.name


def knob_help(field: FieldInfo) -> str:
    rule = "" if field.type_name == "bool" else f" [{field.knob.rule()}]"
    chapter = f" (chapter {field.knob.chapter})" if field.knob.chapter is not None else ""
    return f"{field.knob.doc}{chapter}{rule}"


class TrainFormScreen(TutorScreen):
    """Pick the algorithm, env, budget, seed and the knobs that matter; F5 or Start runs it."""

    HELP_TITLE = "the train form (tab moves between fields; every knob's rule is beside it)"

    BINDINGS = [
        Binding("f5", "start", "Start", id="train.start",
                tooltip="start training with these settings"),
        Binding("escape", "app.go_home", "Home", id="train.form.home"),
        Binding("f2", "runs", "Runs", id="train.form.runs", tooltip="the runs browser"),
        Binding("question_mark", "app.show_help_screen", "Help", id="train.form.help"),
    ]

    def __init__(self, algo: str = "ppo", env_id: str | None = None) -> None:
        super().__init__()
        self.algo = algo
        self.env_id = env_id or envs_for(family_of(algo))[0]

    def compose(self) -> ComposeResult:
        yield Static(" Train · choose, then F5 (or Start). Esc: home, F2: runs", id="title-bar")
        with VerticalScroll(id="train-form"):
            with Horizontal(id="form-top"):
                with RadioSet(id="algo"):
                    for name in ALGORITHMS:
                        yield RadioButton(name, value=name == self.algo, id=f"algo-{name}")
                with RadioSet(id="env"):
                    for env in envs_for("on-policy"):
                        yield RadioButton(env, value=env == self.env_id,
                                          id=f"env-{env.split('/')[-1]}")
                with Vertical(id="budget"):
                    yield Label("env steps")
                    yield Input(self.default_steps(), id="steps")
                    yield Label("seed, or seeds 0-4")
                    yield Input("0", id="seed")
            yield Vertical(id="knobs")
            yield Static("", id="form-summary")
            yield Static("", id="form-error")
            yield Button("Start training (F5)", id="start", variant="primary")
        yield Footer()

    def on_mount(self) -> None:
        self.show_knobs()

    def show_summary(self) -> None:
        # the radio buttons differ only by colour; say the choice in words too (NO_COLOR)
        steps = self.query_one("#steps", Input).value
        self.query_one("#form-summary", Static).update(
            Text.assemble(("Will train: ", "bold"), f"{self.algo} on {self.env_id}, {steps} env steps"))

    def on_input_changed(self, _event: Input.Changed) -> None:
        self.show_summary()

    def default_steps(self) -> str:
        return str(config_class(self.algo)().total_steps)

    def show_knobs(self) -> None:
        box = self.query_one("#knobs", Vertical)
        box.remove_children()
        rows = []
        for knob in knobs_of(self.algo):
            rows.append(Horizontal(
                Label(knob_label(knob), classes="knob-name"),
                Input(knob.default_text(), id=f"knob-{knob.name}", classes="knob-input"),
                Label(knob_help(knob), classes="knob-doc"),
                classes="knob-row"))
        box.mount_all(rows)
        self.query_one("#steps", Input).value = self.default_steps()
        allowed = envs_for(family_of(self.algo))
        for button in self.query("#env RadioButton").results(RadioButton):
            env = str(button.label)
            button.disabled = env not in allowed
        if self.env_id not in allowed:
            self.env_id = allowed[0]
            for button in self.query("#env RadioButton").results(RadioButton):
                button.value = str(button.label) == self.env_id
        self.show_summary()

    def on_radio_set_changed(self, event: RadioSet.Changed) -> None:
        label = str(event.pressed.label)
        if event.radio_set.id == "algo":
            self.algo = label
            self.show_knobs()
        else:
            self.env_id = label
            self.show_summary()

    def on_button_pressed(self, event: Button.Pressed) -> None:
        if event.button.id == "start":
            self.action_start()

    def spec(self) -> RunSpec:
        """The run the form describes, its Config validated; raises ConfigError naming the field."""
        settings = [f"total_steps={self.query_one('#steps', Input).value}",
                    f"seed={self.query_one('#seed', Input).value}"]
        for knob in knobs_of(self.algo):
            text = self.query_one(f"#knob-{knob.name}", Input).value
            if text.strip() != knob.default_text():
                settings.append(f"{knob.name}={text}")
        config = parse_config(self.algo, settings)
        return RunSpec(self.algo, self.env_id, config, out=str(new_run_dir(self.algo)))

    def specs(self) -> list[RunSpec]:
        """One spec, or one per seed when the seed box holds several (0-4, 0,2,5): a seed
        group, which the Train screen draws as its spread."""
        import dataclasses

        from algorithms.rundir import RunDirError, parse_seeds

        text = self.query_one("#seed", Input).value.strip()
        if "-" not in text and "," not in text:
            return [self.spec()]
        try:
            seeds = parse_seeds(text)
        except RunDirError as exc:
            raise ConfigError("seed", exc.problem) from None
        self.query_one("#seed", Input).value = str(seeds[0])
        try:
            first = self.spec()
        finally:
            self.query_one("#seed", Input).value = text
        dirs = [Path(first.out)] + [new_run_dir(self.algo) for _ in seeds[1:]]
        group = f"{dirs[0].name}-seeds"
        return [dataclasses.replace(first, config=dataclasses.replace(first.config, seed=seed),
                                    out=str(d), group=group) for seed, d in zip(seeds, dirs,
                                                                                 strict=True)]

    def action_start(self) -> None:
        try:
            specs = self.specs()
        except ConfigError as exc:
            name = {"total_steps": "env steps"}.get(exc.field, exc.field)
            self.query_one("#form-error", Static).update(
                Text(f"{name}: {exc.rule}", style="bold red"))
            return
        self.app.start_training(specs)

    def action_runs(self) -> None:
        self.app.open_runs()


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

    def __init__(self, entries: list[TrainingSession | RunData], title: str = "",
                 verdict=None) -> None:
        super().__init__()
        self.entries = entries
        self.heading = title
        self.verdict = verdict  # (runs' RunData) -> the status line once every run has ended
        self.selected = 0
        self.show_seed_lines = False
        self.view = ("seeds" if self.is_seed_group() else
                     "compare" if len(entries) > 1 else "charts")
        self.panel_index = 0
        self.by_time = False
        self._seen: tuple = ()
        self._replay = None  # plays an ended run's policy in the env view

    # --- data ---------------------------------------------------------------------------------
    def data(self, i: int | None = None) -> RunData:
        entry = self.entries[self.selected if i is None else i]
        return entry.data if isinstance(entry, TrainingSession) else entry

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
        self.app.start_waiting_runs()
        for entry in self.entries:
            if isinstance(entry, TrainingSession):
                before = entry.saved
                entry.poll()
                if entry.saved is not before and entry.saved is not None:
                    if entry.saved["path"]:
                        self.notify(f"Saved the step-{entry.saved['step']:,} parameters to "
                                    f"{entry.saved['path']}", timeout=5)
                    else:
                        self.notify("Nothing to save yet: no parameters shared so far.", timeout=4)
        self.redraw()

    def redraw(self, force: bool = False) -> None:
        seen = tuple((self.data(i).steps, self.data(i).episodes, self.data(i).updates,
                      self.data(i).status, len(self.data(i).frame)) for i in range(len(self.entries)))
        changed = force or seen != self._seen
        self._seen = seen
        self._update_status()
        if not changed:
            return
        if self.view == "env":
            self._update_env()
        else:
            self.query_one("#chart-return", ChartView).redraw()
            self.query_one("#chart-panel", ChartView).redraw()

    def _update_status(self) -> None:
        names = " · ".join(("▶" if i == self.selected else "") + title
                           for i, title in enumerate(self.titles()))
        self.query_one("#title-bar", Static).update(
            f" Train · {self.heading + ' · ' if self.heading else ''}{names}")
        self.query_one("#train-status", Static).update(self.status_text())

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
        recent = d.recent_return()
        minutes, seconds = divmod(int(d.wall_time), 60)
        # at most 80 columns: the mean return is of the last 10 episodes (the help says so)
        parts = [d.status, f"{d.steps:,} steps", f"{d.steps_per_second():,.0f}/s",
                 f"{minutes:02d}:{seconds:02d}", f"{d.episodes} ep",
                 f"return {recent:.1f}" if recent is not None else "no episode yet"]
        text = Text("  ".join(parts))
        if d.goal_step is not None:
            text.append(f"  goal {d.threshold:g} at {d.goal_step:,}", style="bold")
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
        threshold = runs[0].threshold
        if threshold is not None:
            when = f", the median at {reached[len(reached) // 2]:,}" if reached else ""
            parts.append(f"{len(reached)} reached {threshold:g}{when}")
        return Text("  ".join(parts) + "  (s: each seed's line)")

    def _update_env(self) -> None:
        d = self.data()
        view = self.query_one("#env-view", Static)
        replay = self._replay_for(d)
        if replay is not None and replay.frame:
            view.update(Text(replay.frame))
        elif d.frame:
            view.update(Text(d.frame))
        else:
            view.update(Text("The env view appears once the trainer has shared a policy.",
                             style="italic"))

    def _replay_for(self, d: RunData):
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
    def _return_chart(self, width: int, height: int):
        if self.view == "seeds":
            from tutor.render.charts import band_chart, groups_chart

            def series(i: int) -> ChartSeries:
                d = self.data(i)
                source = d.returns_by_time if self.by_time else d.returns
                return ChartSeries(d.title, source.xs, source.ys)

            xlabel = "seconds" if self.by_time else "env steps"
            groups = self.groups()
            if len(groups) > 1:  # several settings, each on several seeds
                named = [(self.group_name(idx), [series(i) for i in idx]) for idx in groups.values()]
                return groups_chart(named, width, height, title="return", xlabel=xlabel,
                                    threshold=self.data().threshold)
            return band_chart([series(i) for i in range(len(self.entries))], width, height,
                              title="episode return", threshold=self.data().threshold,
                              show_runs=self.show_seed_lines, xlabel=xlabel)
        if self.view == "compare":
            series = []
            for i, title in enumerate(self.titles()):
                d = self.data(i)
                source = d.returns_by_time if self.by_time else d.returns
                series.append(ChartSeries(title, source.xs, source.ys))
            smooth = 10
        else:
            d = self.data()
            source = d.returns_by_time if self.by_time else d.returns
            series = [ChartSeries(f"{d.title} return", source.xs, source.ys)]
            smooth = 10
        threshold = self.data().threshold
        return line_chart(series, width, height, title="episode return", threshold=threshold,
                          smooth=smooth, points=self.view == "charts",
                          xlabel="seconds" if self.by_time else "env steps")

    def _panel_chart(self, width: int, height: int):
        if self.view in ("compare", "seeds"):
            return self._compare_panel_chart(width, height)
        panels = self.data().panels()
        if not panels:
            return line_chart([], width, height, title="metrics")
        title, series = panels[self.panel_index % len(panels)]
        d = self.data()
        if self.by_time:
            series = [d.in_seconds(s) for s in series]
        return line_chart(series, width, height, title=f"{title} [m: next]",
                          xlabel="seconds" if self.by_time else "env steps")

    def _compare_panel_chart(self, width: int, height: int):
        """One metric per run, overlaid: KL per update (TRPO vs PPO), entropy (SAC's α), or the
        critic's bias Q(s₀, μ(s₀)) − observed return (DDPG vs TD3)."""
        runs = [self.data(i) for i in range(len(self.entries))]
        names = self.titles()
        titles = [t for t, _ in PANELS if any(t in dict(d.panels()) for d in runs)]
        if not titles:
            return line_chart([], width, height, title="metrics")
        title = titles[self.panel_index % len(titles)]
        keys = dict(PANELS)[title]
        series, keys_used = [], []
        for d, name in zip(runs, names, strict=True):
            if title == CRITIC_PANEL and "q_estimate" in d.metrics and "observed_return" in d.metrics:
                q, seen = d.metrics["q_estimate"], d.metrics["observed_return"]
                bias = ChartSeries(name)
                for x, a, b in zip(q.xs, q.ys, seen.ys, strict=False):
                    bias.add(x, a - b)
                series.append(d.in_seconds(bias) if self.by_time else bias)
                keys_used.append("bias")
                continue
            key = next((k for k in keys if k in d.metrics and d.metrics[k].xs), None)
            if key is not None:
                one = ChartSeries(name, d.metrics[key].xs, d.metrics[key].ys)
                series.append(d.in_seconds(one) if self.by_time else one)
                keys_used.append(key)
        label = "critic bias Q − observed" if title == CRITIC_PANEL else title
        if len(set(keys_used)) == 1 and keys_used[0] != "bias":
            label = f"{label}: {keys_used[0]}"  # said once, so the legend has room for the runs
        elif len(set(keys_used)) > 1:  # e.g. TRPO's kl beside PPO's approx_kl: name each
            for one, key in zip(series, keys_used, strict=True):
                one.name = f"{one.name} {key}"
        xlabel = "seconds" if self.by_time else "env steps"
        if self.view == "seeds" and len(series) == len(runs):
            from tutor.render.charts import band_chart, groups_chart

            groups = self.groups()
            if len(groups) > 1:  # each setting's seeds as their spread, as the return chart
                named = [(self.group_name(idx), [series[i] for i in idx]) for idx in groups.values()]
                return groups_chart(named, width, height, title=f"{label} [m: next]", xlabel=xlabel)
            return band_chart(series, width, height, title=f"{label} [m: next]", xlabel=xlabel,
                              show_runs=self.show_seed_lines)
        return line_chart(series, width, height, title=f"{label} [m: next]", xlabel=xlabel)

    # --- actions ------------------------------------------------------------------------------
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

    def add_entry(self, entry: TrainingSession | RunData) -> None:
        self.entries.append(entry)
        self.redraw(force=True)
