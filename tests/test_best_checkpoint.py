"""best.npz is chosen by the env's goal: the highest success rate on a success-goal env (ties by
mean return), the highest mean return on a return-goal env; `tutor eval` says which evaluation
it plays in those terms, and runs written before that still read."""

from __future__ import annotations

import json

import jax
import numpy as np
from typer.testing import CliRunner

from algorithms import ppo, rundir
from algorithms.common import policy as pi
from algorithms.common.params_io import flatten_params
from algorithms.config import parse_config
from algorithms.interface import UpdateEvent
from mini_envs.catalog import CARTPOLE, REACHER
from tutor.cli.main import app


def _params(env_id: str, config, seed: int) -> dict:
    """A PPO agent's flat parameters for ``env_id`` (distinct per seed)."""
    obs_dim, spec = pi.spaces_of_env(env_id)
    params, _ = ppo.init_state(config, np.random.default_rng(seed), obs_dim, spec)
    return flatten_params(jax.device_get(dict(params)))


def _write(run_dir, env_id: str, evaluations: list[dict]) -> list[dict]:
    """A run whose periodic evaluations say ``evaluations`` in turn; returns each one's params."""
    config = parse_config("ppo", ["hidden_sizes=8", "eval_episodes=2"], steps=10_000)
    writer = rundir.RunWriter(run_dir, "ppo", env_id, config)
    offered = []
    for i, metrics in enumerate(evaluations, start=1):
        params = _params(env_id, config, seed=i)
        offered.append(params)
        writer.record(UpdateEvent(step=i * 1000, update=i, wall_time=float(i),
                                  metrics=dict(metrics), params=params))
    writer.close("budget")
    return offered


def _saved(run_dir) -> dict:
    return rundir.load_run(run_dir).params("best")


def test_on_a_success_goal_best_is_the_highest_success_not_the_highest_return(tmp_path):
    # success rises while the mean return dips (the reacher case from the issue), and a tie at
    # 90% is broken by the mean return
    evaluations = [{"eval_return": -6.58, "eval_success": 0.8},
                   {"eval_return": -6.62, "eval_success": 0.9},
                   {"eval_return": -6.70, "eval_success": 0.9},
                   {"eval_return": -6.50, "eval_success": 0.7}]
    offered = _write(tmp_path / "run", REACHER, evaluations)
    best = rundir.read_summary(tmp_path / "run")["best_eval"]
    assert best == {"step": 2000, "mean_return": -6.62, "metric": "success", "value": 0.9}
    for name, value in offered[1].items():
        np.testing.assert_array_equal(_saved(tmp_path / "run")[name], value, err_msg=name)


def test_on_a_return_goal_best_is_the_highest_mean_return(tmp_path):
    offered = _write(tmp_path / "run", CARTPOLE, [{"eval_return": 120.0}, {"eval_return": 480.0},
                                                  {"eval_return": 300.0}])
    best = rundir.read_summary(tmp_path / "run")["best_eval"]
    assert best == {"step": 2000, "mean_return": 480.0, "metric": "return", "value": 480.0}
    for name, value in offered[1].items():
        np.testing.assert_array_equal(_saved(tmp_path / "run")[name], value, err_msg=name)


def test_eval_names_the_success_of_the_evaluation_it_plays(tmp_path):
    _write(tmp_path / "run", REACHER, [{"eval_return": -6.58, "eval_success": 0.8},
                                       {"eval_return": -6.62, "eval_success": 0.9}])
    result = CliRunner().invoke(app, ["eval", str(tmp_path / "run"), "--episodes", "2"])
    assert result.exit_code == 0, result.output
    assert "playing the best.npz, the evaluation at step 2,000: success 90%" in result.output
    shown = CliRunner().invoke(app, ["runs", "show", str(tmp_path / "run")])
    assert "best.npz holds the evaluation at step 2,000: success 90%" in " ".join(
        shown.output.replace("│", " ").split())


def test_a_run_written_before_still_reads(tmp_path):
    # best_eval without "metric" and "value": the summary reads, eval says the step and return
    _write(tmp_path / "run", CARTPOLE, [{"eval_return": 200.0}])
    path = tmp_path / "run" / "summary.json"
    summary = json.loads(path.read_text())
    summary["best_eval"] = {"step": 1000, "mean_return": 200.0}
    summary.pop("goal_step", None)
    path.write_text(json.dumps(summary))
    result = CliRunner().invoke(app, ["eval", str(tmp_path / "run"), "--episodes", "1"])
    assert result.exit_code == 0, result.output
    assert "the evaluation at step 1,000: mean return 200.0" in result.output
    assert rundir.read_history(tmp_path / "run").best_eval == {"step": 1000, "mean_return": 200.0}
