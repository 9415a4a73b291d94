"""Run directories, reloading and evaluation, stopping (Ctrl-C, NaN), failures, best.npz, and the
train/runs/eval CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from typer.testing import CliRunner

from algorithms import rundir, trainer
from algorithms.config import parse_config
from tutor.cli.main import app

CARTPOLE = "mini_envs/CartPole-v0"
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def jax_cache(tmp_path_factory):
    path = tmp_path_factory.mktemp("jax-cache")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("RL_TUTOR_JAX_CACHE", str(path))
        yield path


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory, jax_cache):
    run_dir = tmp_path_factory.mktemp("runs") / "ppo-run"
    config = parse_config("ppo", ["num_steps=64", "hidden_sizes=32,32", "eval_every=2048",
                                  "eval_episodes=5"], steps=8192, seed=1)
    state = trainer.train_run("ppo", CARTPOLE, config, run_dir, eval_episodes=5)
    return run_dir, config, state


def test_run_directory_holds_config_metrics_params_and_summary(saved_run):
    run_dir, config, state = saved_run
    assert sorted(p.name for p in run_dir.iterdir()) == [
        "best.npz", "config.json", "metrics.jsonl", "params.npz", "probes.jsonl", "summary.json"
    ]
    saved = json.loads((run_dir / "config.json").read_text())
    assert saved["algo"] == "ppo" and saved["env_id"] == CARTPOLE
    assert rundir.load_run(run_dir).config == config
    events = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    kinds = {e["kind"] for e in events}
    assert kinds == {"episode", "update", "finished"} and events[-1]["kind"] == "finished"
    updates = [e for e in events if e["kind"] == "update"]
    assert [e["update"] for e in updates] == list(range(1, 8192 // (8 * 64) + 1))
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "budget" and summary["steps"] == 8192
    assert summary["episodes"] == sum(e["kind"] == "episode" for e in events)
    assert len(summary["eval"]["returns"]) == 5
    with np.load(run_dir / "params.npz") as params:
        assert "policy/net/0/w" in params.files and params["policy/net/0/w"].shape == (4, 32)


def test_a_saved_run_reloads_and_evaluates_to_the_same_return(saved_run):
    run_dir, _, state = saved_run
    loaded = rundir.load_run(run_dir)
    again = trainer.evaluate_run(loaded, episodes=5)
    assert again["returns"] == state.eval["returns"]
    assert again["mean_return"] > 30  # it learned something in 8k steps: random is ~22
    result = CliRunner().invoke(app, ["eval", str(run_dir), "--episodes", "5", "--params", "final"])
    assert result.exit_code == 0, result.output
    assert f"mean return {state.eval['mean_return']:.2f}" in result.output


def test_best_npz_holds_the_best_periodic_evaluations_parameters(saved_run):
    run_dir, config, state = saved_run
    evals = [e for e in rundir.read_events(run_dir)
             if e["kind"] == "update" and "eval_return" in e["metrics"]]
    assert [e["step"] for e in evals] == [2048, 4096, 6144, 8192]
    returns = [e["metrics"]["eval_return"] for e in evals]
    best = max(range(len(evals)), key=lambda i: (returns[i], -i))  # the first of the best
    assert state.best_eval == {"step": evals[best]["step"], "mean_return": returns[best],
                               "metric": "return", "value": returns[best]}
    # evaluated again on the same seeds, the saved parameters give that same mean return
    again = trainer.evaluate_run(rundir.load_run(run_dir), episodes=5, which="best")
    assert again["mean_return"] == pytest.approx(returns[best])
    result = CliRunner().invoke(app, ["eval", str(run_dir), "--episodes", "5"])
    assert result.exit_code == 0, result.output
    assert f"best.npz, the evaluation at step {evals[best]['step']:,}" in result.output


def test_eval_render_draws_the_episode_in_the_terminal(saved_run):
    run_dir, _, _ = saved_run
    result = CliRunner().invoke(app, ["eval", str(run_dir), "--episodes", "1", "--render", "--fps", "0"])
    assert result.exit_code == 0, result.output
    assert "t=0 " in result.output and "mean return" in result.output


def test_runs_lists_and_shows_a_run(saved_run):
    run_dir, _, _ = saved_run
    runner = CliRunner()
    listed = runner.invoke(app, ["runs", "--root", str(run_dir.parent)])
    assert listed.exit_code == 0 and "ppo-run" in listed.output and "budget" in listed.output
    shown = runner.invoke(app, ["runs", "--root", str(run_dir.parent), "show", "ppo-r"])
    assert shown.exit_code == 0, shown.output
    assert "episode return" in shown.output and "eval return" in shown.output
    assert "8,192" in shown.output


def test_should_stop_ends_after_the_current_update_and_keeps_the_parameters(tmp_path, jax_cache):
    config = parse_config("npg", ["num_steps=32", "hidden_sizes=8"], steps=100_000)
    seen = []

    def on_event(event, state):
        seen.append(event.kind)

    state = trainer.train_run(
        "npg", CARTPOLE, config, tmp_path / "run", on_event=on_event,
        should_stop=lambda: seen.count("update") >= 2, eval_episodes=2,
    )
    assert state.status == "stopped" and state.updates == 2
    assert (tmp_path / "run" / "params.npz").exists()
    assert seen[-1] == "finished"


def test_nan_in_the_loss_stops_the_run_naming_the_update(tmp_path, jax_cache):
    config = parse_config(
        "ppo", ["learning_rate=1e30", "max_grad_norm=1e30", "num_steps=16"], steps=2048
    )
    state = trainer.train_run("ppo", CARTPOLE, config, tmp_path / "run", eval_episodes=1)
    assert state.status == "nan"
    assert "update 1 " in state.message and "non-finite" in state.message
    assert (tmp_path / "run" / "params.npz").exists()
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "nan"


def test_ctrl_c_leaves_a_readable_run_directory(tmp_path, jax_cache):
    run_dir = tmp_path / "interrupted"
    env = dict(os.environ, RL_TUTOR_JAX_CACHE=str(jax_cache), PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-m", "tutor", "train", "ppo", "--env", CARTPOLE, "--steps", "10000000",
         "--set", "num_steps=16", "--out", str(run_dir), "--headless"],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 120
        metrics = run_dir / "metrics.jsonl"
        while time.monotonic() < deadline:
            if metrics.exists() and '"kind": "update"' in metrics.read_text():
                break
            time.sleep(0.2)
        else:
            pytest.fail("no update event within 120 s")
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err.decode()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "stopped"
    events = [json.loads(line) for line in metrics.read_text().splitlines()]
    assert events[-1]["kind"] == "finished" and events[-1]["reason"] == "stopped"
    assert summary["steps"] == events[-1]["step"] < 10_000_000
    assert (run_dir / "params.npz").exists() and rundir.load_run(run_dir).params()
    assert b"stopped by Ctrl-C" in out


# --- bad input --------------------------------------------------------------------------------------
class _MultiDiscreteAction(gym.ActionWrapper):
    def __init__(self, env):
        super().__init__(env)
        self.action_space = gym.spaces.MultiDiscrete([2, 2])

    def action(self, action):
        return int(action[0])


gym.register(
    id="TestOnly/MultiDiscrete-v0",
    entry_point=lambda: _MultiDiscreteAction(gym.make("CartPole-v1").unwrapped),
)


@pytest.mark.parametrize(
    "args, names",
    [
        (["train", "nosuch", "--headless"], ["ALGO", "nosuch"]),
        (["train", "ppo", "--env", "NoSuchEnv-v9", "--headless"], ["--env", "NoSuchEnv-v9"]),
        (["train", "ppo", "--set", "bogus=1", "--headless"], ["--set", "bogus"]),
        (["train", "ppo", "--set", "num_envs=many", "--headless"], ["--set", "num_envs"]),
        (["train", "ppo", "--set", "anneal_lr=perhaps", "--headless"], ["anneal_lr"]),
        (["train", "ppo", "--set", "clip_eps", "--headless"], ["key=value"]),
        (["train", "ppo", "--steps", "0", "--headless"], ["--steps"]),
        (["train", "trpo", "--env", "TestOnly/MultiDiscrete-v0", "--headless"], ["MultiDiscrete"]),
        (["train", "npg", "--env", "Blackjack-v1", "--headless"], ["Box observations"]),
        (["train", "ppo", "--set", "num_minibatches=7", "--steps", "512", "--headless"], ["divide"]),
        (["train", "ppo", "--set", "clip_eps=-1", "--headless"], ["--set", "clip_eps", "(0, 1)"]),
        (["train", "ppo", "--set", "gamma=2", "--headless"], ["gamma", "[0, 1]"]),
        (["train", "ppo", "--seed", "-1", "--headless"], ["--seed", "≥ 0"]),
        (["train", "ppo", "--steps", "100000000000000000000000", "--headless"], ["--steps"]),
        (["eval", "no-such-run"], ["RUN", "no-such-run"]),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(args, names, tmp_path, monkeypatch, jax_cache):
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path))
    if "--out" not in args and args[0] == "train":
        args = [*args, "--out", str(tmp_path / "run")]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tutor: error:"), result.stderr
    for name in names:
        assert name in lines[0]


def test_compilation_cache_goes_where_it_is_told(tmp_path):
    # a fresh process: JAX reads the cache directory once, at its first compilation
    code = (
        "from algorithms.common.jax_setup import configure_jax; configure_jax(); import jax; "
        "jax.jit(lambda x: x * 3.0 + 1.0)(1.0).block_until_ready()"
    )
    env = dict(os.environ, RL_TUTOR_JAX_CACHE=str(tmp_path / "cache"), PYTHONPATH=str(REPO))
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=120)
    assert any((tmp_path / "cache").iterdir())


# --- failures after the run began ----------------------------------------------------------------
def test_a_failing_final_evaluation_leaves_a_final_status(tmp_path, jax_cache, monkeypatch):
    def broken(*args, **kwargs):
        raise ValueError("the policy returned a NaN action")

    monkeypatch.setattr("algorithms.common.evaluation.evaluate_policy", broken)
    config = parse_config("ppo", ["num_steps=16"], steps=256)
    with pytest.raises(trainer.TrainingFailed, match="final evaluation failed"):
        trainer.train_run("ppo", CARTPOLE, config, tmp_path / "run", eval_episodes=1)
    summary = rundir.read_summary(tmp_path / "run")
    assert summary["status"] == "error"
    assert summary["message"] == ("the final evaluation failed: ValueError: the policy returned "
                                  "a NaN action")
    assert (tmp_path / "run" / "params.npz").exists()  # what it learned is kept
    events = rundir.read_events(tmp_path / "run")
    assert events[-1]["kind"] == "finished"


def test_a_crash_while_training_is_recorded_not_left_running(tmp_path, jax_cache):
    def on_event(event, state):
        if event.kind == "update":
            raise OSError(28, "No space left on device")

    config = parse_config("ppo", ["num_steps=16"], steps=1024)
    with pytest.raises(trainer.TrainingFailed, match="No space left"):
        trainer.train_run("ppo", CARTPOLE, config, tmp_path / "run", on_event=on_event)
    summary = rundir.read_summary(tmp_path / "run")
    assert summary["status"] == "error" and "training failed: OSError" in summary["message"]
    result = CliRunner().invoke(app, ["runs", "--root", str(tmp_path)])
    assert result.exit_code == 0 and "error" in result.output


def test_a_killed_run_reads_as_interrupted(tmp_path):
    run_dir = tmp_path / "killed"
    writer = rundir.RunWriter(run_dir, "ppo", CARTPOLE, parse_config("ppo"))
    writer.metrics_file.close()
    summary = json.loads((run_dir / "summary.json").read_text())
    summary["pid"] = 2**22 + 12345  # no such process
    (run_dir / "summary.json").write_text(json.dumps(summary))
    assert rundir.read_summary(run_dir)["status"] == "interrupted"


def test_a_run_whose_pid_a_later_process_took_reads_as_interrupted(tmp_path):
    # after a reboot (or a wrap of the pid counter) the pid a "running" run recorded can belong
    # to another process: one that began after the run did is not the run's
    run_dir = tmp_path / "reused"
    writer = rundir.RunWriter(run_dir, "ppo", CARTPOLE, parse_config("ppo"))
    writer.metrics_file.close()
    assert rundir.read_summary(run_dir)["status"] == "running"  # this process: the run's own
    summary = json.loads((run_dir / "summary.json").read_text())
    summary["started"] = "2001-01-01T00:00:00+00:00"  # long before this process began
    (run_dir / "summary.json").write_text(json.dumps(summary))
    if rundir.process_start(os.getpid()) is None:
        pytest.skip("no /proc here: the pid alone decides")
    assert rundir.read_summary(run_dir)["status"] == "interrupted"
    for unknown in (None, "not a time"):  # an old summary, a damaged one: the pid decides
        assert rundir.process_alive(os.getpid(), unknown)
