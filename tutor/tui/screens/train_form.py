"""The Train form: pick the algorithm, the env, the budget, the seed (or seeds) and the knobs that
matter, then F5 queues the run (or the seed group) and shows it live."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import Button, Footer, Input, Label, RadioButton, RadioSet, Static

from algorithms.config import (
    ConfigError,
    FieldInfo,
    config_class,
    describe_fields,
    parse_config,
    value_to_text,
)
from algorithms.interface import ALGORITHMS, family_of
from algorithms.rundir import new_run_dir
from mini_envs.catalog import default_env, envs_for
from tutor.runs.spec import RunSpec
from tutor.tui.screens.base import TutorScreen
from tutor.tui.widgets.choice import Choice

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
        # F1, not ?: the form's boxes take ? as text, and the footer should name a key that
        # works wherever the focus is (? still opens the help from the radio sets)
        Binding("f1", "app.show_help_screen", "Help", id="train.form.help"),
    ]

    def __init__(self, algo: str = "ppo", env_id: str | None = None) -> None:
        super().__init__()
        self.algo = algo
        self.env_id = env_id or default_env(family_of(algo))
        self.shown: dict[str, str] = {}  # each box's starting text (the knob's default on this env)

    def compose(self) -> ComposeResult:
        yield Static(" Train · choose, then F5 (or Start). Esc: home, F2: runs", id="title-bar")
        with VerticalScroll(id="train-form"):
            with Horizontal(id="form-top"):
                with RadioSet(id="algo"):
                    for name in ALGORITHMS:
                        yield Choice(name, value=name == self.algo, id=f"algo-{name}")
                with RadioSet(id="env"):
                    for env in envs_for("on-policy"):
                        yield Choice(env, value=env == self.env_id,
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
        self.call_after_refresh(self.warm, True)

    def show_summary(self) -> None:
        # the choice in words too, with the budget: what F5 will start
        steps = self.query_one("#steps", Input).value
        self.query_one("#form-summary", Static).update(
            Text.assemble(("Will train: ", "bold"), f"{self.algo} on {self.env_id}, {steps} env steps"))

    def on_input_changed(self, _event: Input.Changed) -> None:
        self.show_summary()
        if self.shown:
            self.warm()

    def default_steps(self) -> str:
        return self.defaults()["total_steps"]

    def defaults(self) -> dict[str, str]:
        """Each knob's starting text for this algorithm on this env: its default, or the value
        the benches tuned for the env (``algorithms.config.tuned``)."""
        base = parse_config(self.algo, [], env_id=self.env_id)
        return {f.name: value_to_text(getattr(base, f.name)) for f in describe_fields(type(base))}

    def show_knobs(self) -> None:
        box = self.query_one("#knobs", Vertical)
        box.remove_children()
        allowed = envs_for(family_of(self.algo))
        for button in self.query("#env RadioButton").results(RadioButton):
            env = str(button.label)
            button.disabled = env not in allowed
        if self.env_id not in allowed:
            self.env_id = default_env(family_of(self.algo))
            for button in self.query("#env RadioButton").results(RadioButton):
                button.value = str(button.label) == self.env_id
        self.shown = self.defaults()
        rows = []
        for knob in knobs_of(self.algo):
            rows.append(Horizontal(
                Label(knob_label(knob), classes="knob-name"),
                Input(self.shown[knob.name], id=f"knob-{knob.name}", classes="knob-input"),
                Label(knob_help(knob), classes="knob-doc"),
                classes="knob-row"))
        box.mount_all(rows)
        self.query_one("#steps", Input).value = self.shown["total_steps"]
        self.show_summary()

    def follow_env(self) -> None:
        """The env changed: every box the learner left as it was takes the new env's value; a
        box they edited keeps their text."""
        before, self.shown = self.shown, self.defaults()
        boxes = [("total_steps", self.query_one("#steps", Input))] + [
            (knob.name, self.query_one(f"#knob-{knob.name}", Input)) for knob in knobs_of(self.algo)]
        for name, box in boxes:
            if box.value.strip() == before.get(name):
                box.value = self.shown[name]

    def on_radio_set_changed(self, event: RadioSet.Changed) -> None:
        label = str(event.pressed.label)
        if event.radio_set.id == "algo":
            self.algo = label
            self.show_knobs()
        else:
            self.env_id = label
            self.follow_env()
            self.show_summary()
        self.call_after_refresh(self.warm)

    def on_button_pressed(self, event: Button.Pressed) -> None:
        if event.button.id == "start":
            self.action_start()

    def config(self):
        """The Config the form describes, validated; raises ConfigError naming the field."""
        settings = [f"total_steps={self.query_one('#steps', Input).value}",
                    f"seed={self.query_one('#seed', Input).value}"]
        for knob in knobs_of(self.algo):
            text = self.query_one(f"#knob-{knob.name}", Input).value
            if text.strip() != self.shown.get(knob.name):
                settings.append(f"{knob.name}={text}")
        return parse_config(self.algo, settings, env_id=self.env_id)

    def spec(self) -> RunSpec:
        """The run the form describes, in a new run directory."""
        config = self.config()
        return RunSpec(self.algo, self.env_id, config, out=str(new_run_dir(self.algo)))

    def warm(self, at_once: bool = False) -> None:
        """Ask the app to compile the run the form describes while the learner reads on (a
        seed range compiles its first seed's: the same program); ``at_once`` for the settings
        the form opens on."""
        warmer = getattr(self.app, "warmer", None)
        if warmer is None:
            return
        text = self.query_one("#seed", Input).value.strip()
        try:
            if "-" in text or "," in text:
                from algorithms.rundir import parse_seeds

                self.query_one("#seed", Input).value = str(parse_seeds(text)[0])
                try:
                    config = self.config()
                finally:
                    self.query_one("#seed", Input).value = text
            else:
                config = self.config()
        except (ConfigError, ValueError):
            return  # half-typed: nothing to compile yet
        warmer.want(RunSpec(self.algo, self.env_id, config, out=""), at_once=at_once)

    def specs(self) -> list[RunSpec]:
        """One spec, or one per seed when the seed box holds several (0-4, 0,2,5): a seed
        group (``tutor.runs.seeds``), which the Train screen draws as its spread."""
        from algorithms.rundir import RunDirError, parse_seeds
        from tutor.runs.seeds import seed_group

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
        return seed_group(first, seeds)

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
