"""Probes and `tutor inspect`: an update's own samples worked by the calculators agree with what
the update computed; probes stay within their bound; inspect reads finished and live runs."""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest
from on_demand import OnDemand
from typer.testing import CliRunner

from algorithms import rundir, trainer
from algorithms.config import parse_config
from algorithms.interface import UpdateEvent
from tutor.cli.main import app
from tutor.render.inspect import agrees, view

CARTPOLE = "mini_envs/CartPole-v0"
CONTINUOUS = "mini_envs/CartPoleContinuous-v0"
OFF_POLICY_TINY = ["hidden_sizes=32,32", "warmup_steps=200", "batch_size=32", "update_every=25",
                   "probe_every=2"]


RUNS = {
    "ppo": (CARTPOLE, ["num_steps=64", "hidden_sizes=16,16", "probe_every=2"], 2048),
    "trpo": (CARTPOLE, ["num_steps=64", "hidden_sizes=16,16", "probe_every=2"], 2048),
    "td3": (CONTINUOUS, OFF_POLICY_TINY, 400),
    "sac": (CONTINUOUS, OFF_POLICY_TINY, 400),
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")

    def train(algo):
        env, settings, steps = RUNS[algo]
        config = parse_config(algo, settings, steps=steps)
        trainer.train_run(algo, env, config, root / algo, eval_episodes=1)
        return root / algo, config

    return OnDemand(train)


@pytest.mark.parametrize("algo", ["ppo", "td3", "sac"])
def test_every_probed_sample_agrees_with_the_calculator(algo, runs):
    run_dir, config = runs[algo]
    probes = rundir.read_probes(run_dir)
    assert len(probes) >= 2
    box = (-1.0, 1.0)
    for probe in probes:
        shown = view(algo, config, probe, box)
        assert len(shown.checked) == config.probe_samples or len(shown.checked) == len(
            probe["reward" if algo != "ppo" else "ratio"])
        for ours, theirs in shown.checked:
            assert agrees(ours, theirs), (algo, ours, theirs)
        assert all(d is not None for d in shown.derivations)
        assert "≠" not in "".join(cell for row in shown.table.rows for cell in row)
    if algo == "ppo":  # the histogram counts the whole batch, split by the sign of Â
        probe = probes[-1]
        total = sum(probe["hist_positive"]) + sum(probe["hist_negative"])
        assert total <= config.num_envs * config.num_steps and total > 0.9 * config.num_envs * 64


def test_trpos_line_search_record_is_the_search_it_made(runs):
    run_dir, config = runs["trpo"]
    for probe in rundir.read_probes(run_dir):
        acceptable = [bool(a) for a in probe["search_acceptable"]]
        if probe["accepted"]:
            taken = int(probe["backtracks"])
            assert acceptable.index(True) == taken  # the first acceptable candidate is taken
            assert probe["search_kl"][taken] <= config.delta
            assert probe["search_kl"][taken] == pytest.approx(probe["measured_kl"], rel=1e-4)
            assert probe["search_improvement"][taken] == pytest.approx(
                probe["measured_improvement"], rel=1e-3, abs=1e-7)
        else:
            assert not any(acceptable)  # a rejected step is never taken
        np.testing.assert_allclose(probe["search_fraction"],
                                   config.backtrack_coef ** np.arange(config.max_backtracks))


def test_line_search_record_against_a_direct_recomputation():
    import jax.numpy as jnp

    from algorithms import trpo
    from algorithms.common.linesearch import backtracking_line_search

    config = parse_config("trpo", ["delta=0.05", "max_backtracks=6"])
    theta, step = jnp.zeros(3), jnp.array([1.0, -2.0, 0.5])

    def mean_kl(t):  # a quadratic KL and a concave surrogate with its best point inside
        return 0.5 * jnp.sum(t**2)

    def surrogate(t):
        return jnp.dot(t, step) - 0.8 * jnp.sum(t**2)

    def acceptable(t):
        return (mean_kl(t) <= config.delta) & (surrogate(t) > surrogate(theta))

    record = trpo.line_search_record(acceptable, surrogate, mean_kl, theta, step, config)
    _, backtracks, accepted = backtracking_line_search(acceptable, theta, step,
                                                       config.max_backtracks, config.backtrack_coef)
    for j in range(config.max_backtracks):
        candidate = theta + config.backtrack_coef**j * step
        kl = 0.5 * float(np.sum(np.asarray(candidate) ** 2))
        gain = float(np.dot(candidate, step) - 0.8 * np.sum(np.asarray(candidate) ** 2))
        assert float(record["kl"][j]) == pytest.approx(kl, rel=1e-6)
        assert float(record["improvement"][j]) == pytest.approx(gain, rel=1e-5, abs=1e-7)
        assert bool(record["acceptable"][j]) == (kl <= config.delta and gain > 0)
    assert bool(accepted) and list(np.asarray(record["acceptable"])).index(1.0) == int(backtracks)


def test_probes_stay_within_their_bound_and_spread_over_the_run(tmp_path):
    writer = rundir.RunWriter(tmp_path / "run", "ppo", CARTPOLE, parse_config("ppo"))
    for update in range(1, 5001):
        writer.record(UpdateEvent(update * 256, update, float(update), {}, probe={"x": [1.0]}))
    writer.close("budget")
    probes = rundir.read_probes(tmp_path / "run")
    assert len(probes) <= rundir.MAX_PROBES
    updates = [p["update"] for p in probes]
    assert updates == sorted(updates) and updates[0] == 1 and updates[-1] > 4000
    gaps = np.diff(updates)
    assert gaps.max() <= 2 * gaps.min()  # evenly spread, not bunched at the start


def test_inspect_prints_the_table_a_row_and_json(runs):
    run_dir, _ = runs["ppo"]
    runner = CliRunner()
    shown = runner.invoke(app, ["inspect", str(run_dir)], env={"NO_COLOR": "1"})
    assert shown.exit_code == 0, shown.output
    assert "L = min(r·Â, clip(r)·Â) at ε = 0.2" in shown.output and "✓" in shown.output
    row = runner.invoke(app, ["inspect", str(run_dir), "--row", "1"], env={"NO_COLOR": "1"})
    assert row.exit_code == 0 and "PPO clipped objective (one sample)" in row.output
    data = json.loads(runner.invoke(app, ["inspect", str(run_dir), "--json", "--row", "2"]).output)
    probe = data["probe"]
    assert data["derivation"]["inputs"]["r"] == pytest.approx(probe["ratio"][1])
    listed = runner.invoke(app, ["inspect", str(run_dir), "--update", "0"])
    assert listed.exit_code == 0 and "probes of updates" in listed.output
    missing = runner.invoke(app, ["inspect", str(run_dir), "--update", "999"])
    assert missing.exit_code == 2 and "--update" in missing.stderr


def test_inspect_reads_a_run_that_is_still_writing(runs, tmp_path):
    import shutil

    run_dir = tmp_path / "live"
    shutil.copytree(runs["sac"][0], run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    summary.update(status="running", pid=os.getpid())
    (run_dir / "summary.json").write_text(json.dumps(summary))
    with open(run_dir / "probes.jsonl", "a") as f:
        f.write('{"update": 99, "step": 1, "rew')  # a line the worker is in the middle of
    shown = CliRunner().invoke(app, ["inspect", str(run_dir)], env={"NO_COLOR": "1"})
    assert shown.exit_code == 0, shown.output
    assert "soft target" in shown.output and "update 99" not in shown.output


async def test_i_in_a_live_ppo_run_walks_two_updates(tmp_path, monkeypatch):
    from algorithms.rundir import new_run_dir
    from tutor.runs.spec import RunSpec
    from tutor.tui.app import TutorApp
    from tutor.tui.screens.inspect import InspectScreen

    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    config = parse_config("ppo", ["probe_every=1"], steps=400_000)
    spec = RunSpec("ppo", CARTPOLE, config, out=str(new_run_dir("ppo")))
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        (session,) = app.start_training([spec])
        try:
            start = time.monotonic()
            while len(rundir.read_probes(session.run_dir)) < 3 and time.monotonic() - start < 120:
                await pilot.pause(0.3)
            for _ in range(30):  # the Train screen reads the probes a moment after the file has them
                await pilot.press("i")
                await pilot.pause()
                if isinstance(app.screen, InspectScreen):
                    break
                await pilot.pause(0.3)
            screen = app.screen
            assert isinstance(screen, InspectScreen)
            latest = screen.probes[screen.current]["update"]
            await pilot.press("left")
            await pilot.pause()
            one_back = screen.probes[screen.current]["update"]
            await pilot.press("left")
            await pilot.pause()
            two_back = screen.probes[screen.current]["update"]
            assert latest > one_back > two_back
            assert f"update {two_back:,}" in str(screen.query_one("#title-bar").render())
            await pilot.press("enter")  # the selected row, worked by the calculator
            await pilot.pause()
            assert "PPO clipped objective" in screen.query_one("#inspect-derivation").plain()
        finally:
            session.kill()


def test_inspect_stays_on_its_update_when_the_writer_thins_old_probes(tmp_path, monkeypatch):
    # with probe_every=1 the writer keeps its bound by dropping old probes; the screen walked
    # back to one must not be left pointing past the end of the shorter list
    from algorithms import rundir as rd
    from tutor.tui.screens.inspect import InspectScreen

    screen = InspectScreen(tmp_path)
    monkeypatch.setattr(screen, "redraw", lambda: None)
    files = iter([[{"update": u} for u in range(1, 11)],
                  [{"update": u} for u in (2, 4, 6, 8, 10, 11)]])
    monkeypatch.setattr(rd, "read_probes", lambda run_dir: next(files))
    screen.refresh_probes()
    screen.index = 8  # walked back to update 9
    screen.refresh_probes()
    assert screen.probes[screen.current]["update"] == 8  # the nearest kept before it
