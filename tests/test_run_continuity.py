"""Runs are never lost from sight: one queue starts every run (the TUI's experiments, `tutor train
--seeds`, `tutor lab train`); an experiment left half done is found again after a relaunch and
offers the runs that never started; a re-attached run shows the goal step its summary has; and
labels name one run each."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from algorithms import rundir
from algorithms.config import parse_config
from algorithms.interface import EpisodeEvent, UpdateEvent
from mini_envs.catalog import CARTPOLE
from tutor.cli.main import app as cli
from tutor.runs import batches
from tutor.runs.queue import RunQueue
from tutor.runs.session import TrainingSession
from tutor.tui.app import TutorApp
from tutor.tui.screens.train import TrainScreen

RECORDED = Path(__file__).parent / "data" / "recorded_ppo"


@pytest.fixture
def runs_dir(tmp_path, monkeypatch):
    root = tmp_path / "runs"
    root.mkdir()
    monkeypatch.setenv("RL_TUTOR_RUNS", str(root))
    return root


@pytest.fixture
def submitted(monkeypatch):
    """RunQueue.submit, recorded: each call's specs; the runs are queued but never started (no
    training in these tests), as a run dropped from the queue is."""
    calls: list[list] = []

    def submit(self, specs):
        specs = list(specs)
        calls.append(specs)
        sessions = []
        for spec in specs:
            session = TrainingSession(spec)
            self.sessions[str(session.run_dir)] = session
            sessions.append(session)
        return sessions

    monkeypatch.setattr(RunQueue, "submit", submit)
    return calls


def test_tutor_train_seeds_goes_through_the_run_queue(runs_dir, submitted, monkeypatch):
    # the seeds never start (the spy queues them only): the group's summary still comes out
    monkeypatch.setattr(TrainingSession, "running", property(lambda self: False))
    result = CliRunner().invoke(cli, ["train", "ppo", "--seeds", "0-2", "--steps", "64",
                                      "--headless"])
    assert result.exit_code == 0, result.output
    (specs,) = submitted
    assert [s.config.seed for s in specs] == [0, 1, 2] and len({s.group for s in specs}) == 1


def test_tutor_lab_train_goes_through_the_run_queue(runs_dir, submitted, tmp_path, monkeypatch):
    from tutor.labs.catalog import lab

    monkeypatch.setenv("RL_TUTOR_LABS", str(tmp_path / "labs"))
    monkeypatch.setattr(TrainingSession, "running", property(lambda self: False))
    (tmp_path / "labs").mkdir()
    (tmp_path / "labs" / lab("clip").file_name).write_text(lab("clip").solution())
    result = CliRunner().invoke(cli, ["lab", "train", "clip", "--steps", "64", "--headless"])
    (specs,) = submitted
    assert [s.lab for s in specs] == ["", "clip"], result.output  # the library's, then yours


async def test_a_chapters_experiment_goes_through_the_run_queue(runs_dir, submitted, tmp_path):
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.start_experiment("trpo-vs-ppo")
        await pilot.pause()
        (specs,) = submitted
        assert [s.algo for s in specs] == ["trpo", "ppo"]
        assert isinstance(app.screen, TrainScreen)


def _half_done(runs_dir: Path) -> tuple[Path, Path]:
    """The batch an earlier tutor left of experiment trpo-vs-ppo: its TRPO run finished (a
    recorded run stands in), its PPO run never started (its directory gone)."""
    from tutor.runs.experiments import EXPERIMENTS

    specs = EXPERIMENTS["trpo-vs-ppo"].specs("trpo-vs-ppo")
    done, never = Path(specs[0].out), Path(specs[1].out)
    shutil.rmtree(done)
    shutil.copytree(RECORDED, done)
    never.rmdir()

    class Planned:
        def __init__(self, spec):
            self.spec, self.run_dir = spec, Path(spec.out)

    batches.save("trpo-vs-ppo", [Planned(s) for s in specs])
    return done, never


async def test_a_half_done_experiment_is_found_again_and_offers_what_never_started(
        runs_dir, submitted, tmp_path):
    done, never = _half_done(runs_dir)
    app = TutorApp(progress_path=tmp_path / "p.json")  # the next launch
    async with app.run_test(size=(80, 24)) as pilot:
        app.start_experiment("trpo-vs-ppo")
        await pilot.pause()
        assert type(app.screen).__name__ == "ResumeBatchScreen"
        text = " ".join(str(w.render()) for w in app.screen.query("Static"))
        assert "half done" in text and "1 run never did" in text
        await pilot.press("s")
        await pilot.pause()
        (specs,) = submitted  # only the run that never started, into its planned directory
        assert [(s.algo, s.out) for s in specs] == [("ppo", str(never))]
        screen = app.screen
        assert isinstance(screen, TrainScreen)
        assert [Path(screen.data(i).run_dir) for i in range(2)] == [done, never]
        assert screen.data(0).status == "budget"  # the finished run, found again


async def test_leaving_the_offer_keeps_the_runs_that_did_start(runs_dir, submitted, tmp_path):
    done, _ = _half_done(runs_dir)
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.start_experiment("trpo-vs-ppo")
        await pilot.pause()
        await pilot.press("escape")
        await pilot.pause()
        assert submitted == [] and isinstance(app.screen, TrainScreen)
        assert [Path(app.screen.data(i).run_dir) for i in range(1)] == [done]


def _live_run(run_dir: Path, goal_at: int) -> None:
    """A run still training (its process: this one) whose evaluation reached 475 first at
    ``goal_at`` and again later."""
    writer = rundir.RunWriter(run_dir, "ppo", CARTPOLE, parse_config("ppo"))
    for i, ret in enumerate((20.0, 480.0, 300.0, 490.0), start=1):
        step = goal_at * i // 2
        writer.record(EpisodeEvent(step, ret, 100, float(i)))
        writer.record(UpdateEvent(step, i, float(i), {"eval_return": ret}))
    writer.write_summary()
    writer.metrics_file.close()


async def test_the_goal_step_after_re_attaching_is_the_summarys(runs_dir, tmp_path):
    run = runs_dir / "ppo-live"
    _live_run(run, 15_104)
    summary = rundir.read_summary(run)
    assert summary["status"] == "running" and summary["goal_step"] == 15_104
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_recorded([run])
        await pilot.pause()
        screen = app.screen
        assert isinstance(screen, TrainScreen) and isinstance(screen.entries[0], TrainingSession)
        assert screen.data().goal_step == summary["goal_step"]
        assert "goal 475 at 15,104" in str(screen.status_text())


def test_labels_name_one_run_each(runs_dir):
    config = parse_config("ppo")
    for name in ("a", "b", "c"):
        writer = rundir.RunWriter(runs_dir / name, "ppo", CARTPOLE, config, label="ppo library s0")
        writer.close("budget")
    labels = [rundir.read_summary(runs_dir / n)["label"] for n in ("a", "b", "c")]
    assert labels == ["ppo library s0", "ppo library s0 (2)", "ppo library s0 (3)"]
    assert rundir.resolve_run("ppo library s0 (2)") == runs_dir / "b"
    assert rundir.resolve_run("ppo library s0") == runs_dir / "a"


def test_the_train_title_fits_its_two_rows_with_fifteen_runs():
    histories = []
    for i in range(15):
        histories.append(rundir.RunHistory(rundir.RunState(
            "ppo", CARTPOLE, f"/tmp/r{i}", label=f"PPO ε = 0.{i % 9 + 1} s{i}")))
    screen = TrainScreen(histories, "PPO with ε = 0.1, 0.2 and 0.4")
    title = screen.title_text()
    assert len(title) <= TrainScreen.TITLE_ROOM and "▶PPO ε = 0.1 s0 (run 1 of 15" in title
    few = TrainScreen(histories[:2], "two").title_text()
    assert "▶PPO ε = 0.1 s0 · PPO ε = 0.2 s1" in few


async def test_a_reacher_run_shows_its_last_evaluations_success_until_the_goal(runs_dir, tmp_path):
    from mini_envs.catalog import REACHER

    run = runs_dir / "ppo-reacher"
    writer = rundir.RunWriter(run, "ppo", REACHER, parse_config("ppo", env_id=REACHER))
    for i, success in enumerate((0.1, 0.4), start=1):
        writer.record(EpisodeEvent(3200 * i, -9.0, 50, float(i)))
        writer.record(UpdateEvent(3200 * i, i, float(i), {"eval_return": -9.0,
                                                          "eval_success": success}))
    writer.close("budget")
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_recorded([run])
        await pilot.pause()
        text = str(app.screen.status_text())
        assert text.endswith("return -9.0  eval 40% success") and len(text) <= 80


async def test_the_lists_of_runs_give_a_reachers_final_evaluation_as_its_success(runs_dir,
                                                                               tmp_path):
    from mini_envs.catalog import REACHER
    from tutor.tui.screens.runs import RunsScreen

    writer = rundir.RunWriter(runs_dir / "reach", "ppo", REACHER, parse_config("ppo", env_id=REACHER))
    writer.state.eval = {"episodes": 10, "mean_return": -6.5, "success_rate": 0.6}
    writer.close("budget")
    writer = rundir.RunWriter(runs_dir / "pole", "ppo", CARTPOLE, parse_config("ppo"))
    writer.state.eval = {"episodes": 10, "mean_return": 480.0}
    writer.close("budget")
    listed = CliRunner().invoke(cli, ["runs"], env={"COLUMNS": "100"}).output
    assert "60%" in next(line for line in listed.splitlines() if "reach" in line)
    assert "480" in next(line for line in listed.splitlines() if "pole" in line)
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.push_screen(RunsScreen())
        await pilot.pause()
        shown = [str(app.screen.prompt(run)) for run in app.screen.runs]
        assert any("eval 60%" in text for text in shown), shown
        assert any("eval 480.0" in text for text in shown), shown


def test_a_seed_groups_summary_keeps_each_reacher_seeds_success(runs_dir):
    from mini_envs.catalog import REACHER, goal_of

    paths = []
    for seed, rate in ((0, 0.9), (1, 0.4)):
        writer = rundir.RunWriter(runs_dir / f"s{seed}", "ppo", REACHER,
                                  parse_config("ppo", env_id=REACHER, seed=seed))
        writer.state.eval = {"episodes": 10, "mean_return": -5.0, "success_rate": rate}
        writer.close("budget")
        paths.append(runs_dir / f"s{seed}")
    group = rundir.write_group_summary(runs_dir, "g", paths, goal_of(REACHER))
    assert [r["success"] for r in group["runs"]] == [0.9, 0.4]
    assert [r["eval"] for r in group["runs"]] == [-5.0, -5.0]
