"""The Train mode driven from the TUI: a real (tiny) training process per test, Pilot key presses."""

import json
import time
from pathlib import Path

import pytest

from tutor.tui.app import TutorApp
from tutor.tui.screens.train import TrainScreen, panels
from tutor.tui.screens.train_form import TrainFormScreen

RUN_FILES = {"config.json", "metrics.jsonl", "params.npz", "summary.json"}


@pytest.fixture
def runs_dir(tmp_path, monkeypatch):
    root = tmp_path / "runs"
    monkeypatch.setenv("RL_TUTOR_RUNS", str(root))
    return root


async def wait_for(pilot, condition, timeout=180.0):
    start = time.monotonic()
    while time.monotonic() - start < timeout:
        if condition():
            return True
        await pilot.pause(0.3)
    return condition()


async def start_from_form(pilot, steps: str, algo: str | None = None):
    await pilot.press("t")
    await pilot.pause()
    form = pilot.app.screen
    assert isinstance(form, TrainFormScreen)
    if algo:
        await pilot.click(f"#algo-{algo}")
    form.query_one("#steps").value = steps
    await pilot.press("f5")
    await pilot.pause()
    screen = pilot.app.screen
    assert isinstance(screen, TrainScreen)
    return screen


async def test_tiny_run_from_the_form_fills_the_charts_and_the_run_dir(runs_dir, tmp_path):
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await start_from_form(pilot, "2048")
        session = screen.session()
        assert await wait_for(pilot, lambda: not session.running)
        data = screen.data()
        assert data.status == "budget", data.message
        assert data.updates >= 1 and data.returns.xs and data.metrics["approx_kl"].xs
        assert {"losses", "KL and clip fraction"} <= {t for t, _ in panels(data)}
        run_dir = Path(data.run_dir)
        assert {p.name for p in run_dir.iterdir()} >= RUN_FILES
        summary = json.loads((run_dir / "summary.json").read_text())
        assert summary["status"] == "budget" and summary["steps"] == data.steps
        await pilot.press("v")  # the env view
        await pilot.pause()
        assert screen.view == "env"


async def test_pause_resume_stop_keep_the_run_dir(runs_dir, tmp_path):
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await start_from_form(pilot, "400000")
        session = screen.session()
        assert await wait_for(pilot, lambda: screen.data().updates >= 2)
        await pilot.press("space")
        assert session.paused
        await pilot.pause(1.5)  # the update in flight may still land; then nothing more
        held = screen.data().updates
        await pilot.pause(2.0)
        assert screen.data().updates <= held + 1
        await pilot.press("space")
        assert not session.paused
        assert await wait_for(pilot, lambda: screen.data().updates >= held + 2)
        await pilot.press("w")  # save a checkpoint mid-run
        assert await wait_for(pilot, lambda: session.saved is not None, timeout=60)
        assert Path(session.saved["path"]).name == "checkpoint.npz" and session.saved["step"] > 0
        await pilot.press("x")
        assert await wait_for(pilot, lambda: not session.running, timeout=60)
        data = screen.data()
        assert data.status == "stopped"
        assert data.steps < 400000
        run_dir = Path(data.run_dir)
        assert {p.name for p in run_dir.iterdir()} >= RUN_FILES
        lines = (run_dir / "metrics.jsonl").read_text().splitlines()
        assert json.loads(lines[-1])["kind"] == "finished"
        assert json.loads((run_dir / "summary.json").read_text())["status"] == "stopped"


async def test_a_killed_training_process_reads_as_interrupted_and_the_ui_goes_on(runs_dir, tmp_path):
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await start_from_form(pilot, "400000")
        session = screen.session()
        assert await wait_for(pilot, lambda: screen.data().updates >= 1)
        session.process.kill()
        assert await wait_for(pilot, lambda: screen.data().status == "interrupted", timeout=30)
        assert "without a final status" in screen.data().message
        # the status line follows on the screen's next tick
        assert await wait_for(
            pilot, lambda: "interrupted" in str(screen.query_one("#train-status").render()),
            timeout=10)
        assert session.process.poll() is not None
        # the runs browser says the same of it: no process, no final status
        from algorithms import rundir

        assert rundir.read_summary(session.run_dir)["status"] == "interrupted"
        await pilot.press("v")
        await pilot.pause()
        assert screen.view == "env"
        await pilot.press("escape")
        await pilot.pause()
        assert type(app.screen).__name__ == "HomeScreen"


async def test_quitting_with_a_run_asks_then_stops_it_keeping_params_and_status(runs_dir, tmp_path):
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await start_from_form(pilot, "400000")
        session = screen.session()
        assert await wait_for(pilot, lambda: screen.data().updates >= 1)
        await pilot.press("ctrl+q")
        await pilot.pause()
        assert type(app.screen).__name__ == "QuitScreen"
        await pilot.press("escape")  # cancel: still here, still training
        await pilot.pause()
        assert app.screen is screen and session.running
        await pilot.press("ctrl+q")
        await pilot.pause()
        await pilot.press("s")
        assert await wait_for(pilot, lambda: session.process.poll() is not None, timeout=60)
    summary = json.loads((session.run_dir / "summary.json").read_text())
    assert summary["status"] == "stopped" and summary["steps"] < 400000
    assert (session.run_dir / "params.npz").exists()


async def test_leaving_a_run_running_and_reattaching_from_home_starts_no_copy(runs_dir, tmp_path):
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        screen = await start_from_form(pilot, "400000")
        session = screen.session()
        assert await wait_for(pilot, lambda: screen.data().updates >= 1)
        await pilot.press("ctrl+q")
        await pilot.pause()
        await pilot.press("l")  # leave it running
    try:
        assert session.process.poll() is None, "the run trains on after the tutor quits"
        again = TutorApp(progress_path=tmp_path / "p.json")
        async with again.run_test(size=(80, 24)) as pilot:
            await pilot.pause()
            home = again.screen
            options = home.query_one("#chapters")
            assert await wait_for(pilot, lambda: options.option_count and (
                options.get_option_at_index(0).id or "").startswith("run:"), timeout=30)
            first = options.get_option_at_index(0)
            assert "training" in str(first.prompt)
            await pilot.press("enter")  # the active run is the first row
            await pilot.pause()
            live = again.screen
            assert isinstance(live, TrainScreen)
            attached = live.session()
            assert attached.run_dir == session.run_dir and attached.process is None
            steps = live.data().steps
            assert await wait_for(pilot, lambda: live.data().steps > steps, timeout=60)
            # the runs browser opens the same live session, not a snapshot or a second run
            await pilot.press("f2")
            await pilot.pause()
            await pilot.press("enter")
            await pilot.pause()
            assert again.screen.session() is attached
            await pilot.press("x")  # its controls work from here: stop it
            assert await wait_for(pilot, lambda: not attached.running, timeout=60)
            assert attached.data.status == "stopped"
        assert len([p for p in runs_dir.iterdir() if (p / "config.json").exists()]) == 1
    finally:
        session.kill()


async def test_runs_browser_opens_and_compares_recorded_runs(tmp_path, monkeypatch):
    import shutil

    root = tmp_path / "runs"
    for name in ("a", "b"):
        shutil.copytree(Path(__file__).parent / "data" / "recorded_ppo", root / f"ppo-{name}")
    monkeypatch.setenv("RL_TUTOR_RUNS", str(root))
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("r")
        await pilot.pause()
        assert app.screen.query_one("#runs").option_count == 2
        await pilot.press("space", "down", "space", "c")
        await pilot.pause()
        screen = app.screen
        assert isinstance(screen, TrainScreen) and screen.view == "compare"
        assert len(screen.entries) == 2 and all(e.returns.xs for e in screen.entries)
        await pilot.press("k")  # seconds on the x axis
        await pilot.pause()
        assert screen.by_time
        # the compare view overlays one metric per run too: KL per update for both
        first = screen._panel_chart(78, 8).to_plain().splitlines()[0]
        assert first.startswith("losses") and "━ ppo-a" in first and "╍ ppo-b" in first
        await pilot.press("m")
        await pilot.pause()
        first = screen._panel_chart(78, 8).to_plain().splitlines()[0]
        assert first.startswith("KL and clip fraction") and "approx_kl" in first


async def test_the_form_at_80x24_reaches_every_knob_by_tab_with_the_focus_in_sight(tmp_path):
    from algorithms.config import config_class, describe_fields

    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("t")
        await pilot.pause()
        reached = set()
        knobs = {f"knob-{f.name}" for f in describe_fields(config_class("ppo"))
                 if f.name not in ("total_steps", "seed")}
        for _ in range(len(knobs) + 8):
            await pilot.press("tab")
            await pilot.pause()
            focused = app.focused
            assert app.screen.region.contains_region(focused.region), focused.id
            reached.add(focused.id)
            if knobs <= reached:
                break
        assert knobs <= reached
        # each knob's whole rule and help are on the screen with it
        row = app.screen.query_one("#knob-clip_eps").parent
        text = " ".join(str(label.render()) for label in row.query("Label"))
        assert "half-width of the band" in text and "(0, 1)" in text and "chapter 4" in text


def _sweep_runs(root):
    from algorithms import rundir
    from algorithms.config import parse_config

    for eps in ("0.1", "0.3", "0.4"):  # (0.2 is the default: its label is plain "ppo s0")
        config = parse_config("ppo", [f"clip_eps={eps}"])
        writer = rundir.RunWriter(rundir.new_run_dir("ppo", root=root), "ppo",
                                  "mini_envs/CartPole-v0", config)
        writer.close("budget")


def test_an_eps_sweep_lists_uncut_unique_labels_and_ids_at_80_columns(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from tutor.cli.main import app as cli

    _sweep_runs(tmp_path / "runs")
    monkeypatch.setenv("COLUMNS", "80")
    result = CliRunner().invoke(cli, ["runs", "--root", str(tmp_path / "runs")])
    assert result.exit_code == 0, result.output
    assert max(len(line) for line in result.output.splitlines()) <= 80
    ids = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert len(set(ids)) == 3
    for run_id in ids:
        assert run_id in result.output  # whole, so it can be typed into tutor eval
    for eps in ("0.1", "0.3", "0.4"):
        assert f"ppo ε={eps} s0" in result.output
    shown = CliRunner().invoke(cli, ["runs", "--root", str(tmp_path / "runs"), "show",
                                     "ppo ε=0.3 s0"])
    assert shown.exit_code == 0 and "ppo ε=0.3 s0" in shown.output


async def test_compared_runs_differ_without_colour(tmp_path, monkeypatch):
    monkeypatch.setenv("NO_COLOR", "1")
    _sweep_runs(tmp_path / "runs")
    recorded = Path(__file__).parent / "data" / "recorded_ppo"
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_recorded([recorded, recorded], title="compare")
        await pilot.pause()
        legend = app.screen._return_chart(78, 12).to_plain().splitlines()[0]
        assert "━" in legend and "╍" in legend  # two different line patterns, named
        titles = app.screen.titles()
        assert titles[0] != titles[1]  # the same run twice is still told apart
        assert titles[0] in legend and titles[1] in legend


async def test_an_eps_sweep_names_every_run_uncut_in_both_legends(tmp_path):
    # three runs of a sweep at 80 columns: the metric chart says its metric once, in its title,
    # so each run's label fits beside the others as it does in the return chart
    import shutil

    recorded = Path(__file__).parent / "data" / "recorded_ppo"
    runs = []
    for eps in ("0.1", "0.3", "0.4"):
        run = tmp_path / f"ppo-eps-{eps}"
        shutil.copytree(recorded, run)
        summary = json.loads((run / "summary.json").read_text())
        summary["label"] = f"ppo ε={eps} s0"
        (run / "summary.json").write_text(json.dumps(summary))
        runs.append(run)
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_recorded(runs, title="ε sweep")
        await pilot.pause()
        screen = app.screen
        titles = screen.titles()
        assert titles == ["ppo ε=0.1 s0", "ppo ε=0.3 s0", "ppo ε=0.4 s0"]
        for chart in (screen._return_chart(78, 10), screen._panel_chart(78, 8)):
            legend = chart.to_plain().splitlines()[0]
            assert all(title in legend for title in titles), legend
        assert "losses: policy_loss" in screen._panel_chart(78, 8).to_plain().splitlines()[0]


async def test_a_chapters_t_shows_its_running_experiment_instead_of_starting_a_copy(
        runs_dir, tmp_path, monkeypatch):
    # two runs on one CPU: the second waits for the first, and the queue keeps moving while the
    # learner reads the chapter, away from the Train screen
    from tutor.runs import experiments

    tiny = experiments.Experiment("a tiny cliff", "two PPO runs, one after the other", (
        experiments.Run("ppo", "mini_envs/CartPole-v0", 8192, label="first"),
        experiments.Run("ppo", "mini_envs/CartPole-v0", 400_000, label="second")))
    monkeypatch.setitem(experiments.EXPERIMENTS, "cliff", tiny)
    monkeypatch.setenv("RL_TUTOR_PARALLEL", "1")
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_chapter(0)
        await pilot.pause()
        await pilot.press("t")
        await pilot.pause()
        first = app.screen
        assert isinstance(first, TrainScreen)
        one, two = first.entries
        try:
            assert two.waiting
            assert await wait_for(pilot, lambda: first.data().updates >= 1)
            await pilot.press("escape")
            await pilot.pause()
            app.open_chapter(0)
            await pilot.pause()
            assert await wait_for(pilot, lambda: not one.running and not two.waiting)
            await pilot.press("t")
            await pilot.pause()
            again = app.screen
            assert isinstance(again, TrainScreen) and again.entries == [one, two]
            assert one.data.status == "budget", one.data.message
            assert await wait_for(pilot, lambda: two.data.updates >= 1)  # live: steps advance
            runs = [p for p in runs_dir.iterdir() if (p / "config.json").exists()]
            assert len(runs) == 2  # no copy started
        finally:
            one.kill()
            two.kill()


async def test_quitting_leaves_no_trace_of_runs_that_never_started(runs_dir, tmp_path, monkeypatch):
    # a run queued for a CPU lives only in the app: leaving drops it, and the dialog says so
    monkeypatch.setattr(TutorApp, "TEND_RUNS_EVERY", 3600.0)  # keep it queued for the test
    from algorithms.config import parse_config
    from tutor.runs.session import TrainingSession
    from tutor.runs.spec import RunSpec

    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        queued = TrainingSession(RunSpec("ppo", "mini_envs/CartPole-v0", parse_config("ppo"),
                                         out=str(runs_dir / "queued"), label="queued"))
        app.runs.sessions[str(queued.run_dir)] = queued
        assert queued.waiting
        await pilot.press("ctrl+q")
        await pilot.pause()
        assert type(app.screen).__name__ == "QuitScreen"
        text = " ".join(str(w.render()) for w in app.screen.query("Static"))
        assert "1 run waits for a CPU: queued" in text and "not started" in text
        await pilot.press("l")
    assert not queued.running and queued.process is None
    assert not (runs_dir / "queued").exists()
