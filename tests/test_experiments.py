"""The line that says what an experiment showed, on synthetic runs whose story is known."""

from __future__ import annotations

import pytest

from algorithms.rundir import RunHistory, RunState
from tutor.runs.experiments import (
    EXPERIMENTS,
    collapsed,
    outcome,
    return_story,
    smoothed,
    steps_text,
)


def make_run(title: str, returns: list[tuple[int, float]], metrics=None,
             seconds_per_step: float = 0.001) -> RunHistory:
    """A run's history fed the events a trainer would send: episodes, then updates carrying
    metrics."""
    data = RunHistory(RunState("ppo", "", "", label=title))
    for step, value in returns:
        data.add({"kind": "episode", "step": step, "episode_return": value,
                  "wall_time": step * seconds_per_step})
    for key, points in (metrics or {}).items():
        for step, value in points:
            data.add({"kind": "update", "step": step, "metrics": {key: value},
                      "wall_time": step * seconds_per_step})
    return data


def flat(start: int, stop: int, every: int, value: float) -> list[tuple[int, float]]:
    return [(s, value) for s in range(start, stop, every)]


def test_the_moving_average_is_the_last_ten_episodes():
    xs = list(range(1, 13))
    ys = [float(x * x) for x in xs]
    expected = [(xs[i], sum(ys[i - 9:i + 1]) / 10) for i in range(9, 12)]
    assert smoothed(xs, ys) == pytest.approx(expected)
    assert smoothed([1, 2], [4.0, 8.0]) == [(1, 4.0), (2, 6.0)]  # fewer than ten: running mean


def test_cliff_says_who_held_and_who_fell():
    reinforce = make_run("REINFORCE, default step",
                         flat(100, 40_000, 100, 30.0) + flat(40_000, 300_000, 1000, 500.0))
    times10 = make_run("REINFORCE, step ×10",
                       flat(100, 5000, 100, 20.0) + flat(5000, 6000, 40, 164.0)
                       + flat(6000, 300_000, 20, 9.0))
    ppo = make_run("PPO", flat(100, 11_000, 100, 40.0) + flat(11_000, 100_000, 400, 500.0))
    line = outcome("cliff", [reinforce, times10, ppo])
    assert line == ("REINFORCE, default step reached 475 at 49k steps and held; "
                    "REINFORCE, step ×10 peaked at 164 at 5.4k steps, then fell to 9; "
                    "PPO reached 475 at 15k steps and held.")
    assert collapsed(list(zip(times10.returns.xs, times10.returns.ys, strict=True)))


def test_return_story_dipped_and_ended():
    dipped = make_run("A", flat(0, 10_000, 100, 500.0) + flat(10_000, 11_000, 100, 100.0)
                      + flat(11_000, 20_000, 100, 500.0))
    assert return_story(dipped, 475.0) == "A reached 475 at 900 steps, dipped to 100, ended at 500"
    fell = make_run("B", flat(0, 10_000, 100, 500.0) + flat(10_000, 20_000, 100, 10.0))
    assert return_story(fell, 475.0) == "B reached 475 at 900 steps, then fell to 10"
    climbing = make_run("C", [(s, s / 100) for s in range(100, 20_100, 100)])
    assert return_story(climbing, 475.0) == "C climbed to 196 by 20k steps"
    assert return_story(make_run("D", []), 475.0) == "D finished no episode"


def test_kl_line_reports_each_algorithms_own_kl_and_trpos_delta():
    delta = EXPERIMENTS["trpo-vs-ppo"].runs[0].config().delta
    trpo = make_run("TRPO", flat(0, 10_000, 100, 500.0),
                    {"kl": [(1024 * k, 0.004 * k) for k in range(1, 6)]})
    ppo = make_run("PPO", flat(0, 10_000, 100, 500.0),
                   {"approx_kl": [(256 * k, v) for k, v in enumerate([0.01, 0.03, 0.02], 1)]})
    line = outcome("trpo-vs-ppo", [trpo, ppo])
    assert line == (f"TRPO's KL per update median 0.012, largest 0.02 (δ = {delta:g}); reached "
                    "475 at 900 steps and held; PPO's KL per update median 0.02, largest 0.03; "
                    "reached 475 at 900 steps and held.")


def test_overestimation_is_the_second_half_mean_of_q_minus_observed():
    ddpg = make_run("DDPG", flat(0, 50_000, 500, 500.0),
                    {"overestimation": [(10_000, 100.0), (30_000, 40.0), (50_000, 60.0)]})
    td3 = make_run("TD3", flat(0, 50_000, 500, 500.0),
                   {"overestimation": [(10_000, -30.0), (30_000, 2.0), (50_000, 4.0)]})
    line = outcome("ddpg-vs-td3", [ddpg, td3])
    assert line.startswith("critic's estimate minus the observed return over the second half: "
                           "DDPG +50, TD3 +3; DDPG reached 475")


def test_entropy_line_shows_where_entropy_and_alpha_went():
    n = 100
    fixed = make_run("SAC, α = 0.2 fixed", flat(0, 30_000, 300, 500.0),
                     {"entropy": [(300 * k, 1.0 - k / 200) for k in range(n)],
                      "alpha": [(300 * k, 0.2) for k in range(n)]})
    auto = make_run("SAC, automatic α", flat(0, 30_000, 300, 500.0),
                    {"entropy": [(300 * k, 1.0 - k / 50) for k in range(n)],
                     "alpha": [(300 * k, 0.2 / (k + 1)) for k in range(n)]})
    # the means over the first and the last tenth of the updates (k < 10, k ≥ 90): entropy
    # 1 − 4.5/200 and 1 − 94.5/200 with α fixed (no α shown: it did not move); 1 − 4.5/50 and
    # 1 − 94.5/50 learned, α from 0.2·H(10)/10 = 0.0586 to 0.02·(H(100) − H(90)) = 0.0021
    assert outcome("sac-alpha", [fixed, auto]) == (
        "SAC, α = 0.2 fixed: entropy 0.98 → 0.53; reached 475 at 2.7k steps and held; "
        "SAC, automatic α: entropy 0.91 → -0.89, α 0.0586 → 0.0021; reached 475 at 2.7k steps "
        "and held.")


def test_quadrants_give_steps_and_seconds_to_the_goal():
    ppo = make_run("PPO", flat(100, 12_000, 100, 20.0) + flat(12_000, 30_000, 100, 500.0),
                   seconds_per_step=0.0002)
    sac = make_run("SAC", flat(100, 8000, 100, 20.0) + flat(8000, 30_000, 100, 500.0),
                   seconds_per_step=0.003)
    td3 = make_run("TD3", flat(100, 30_000, 100, 300.0), seconds_per_step=0.003)
    assert outcome("quadrants", [ppo, sac, td3]) == (
        "PPO reached 475 at 13k steps, 3 s; SAC reached 475 at 8.9k steps, 27 s; "
        "TD3 did not reach 475 (best 300).")


def test_a_missing_run_leaves_the_others_described():
    ppo = make_run("PPO", flat(0, 10_000, 100, 500.0))
    assert outcome("cliff", [ppo]) == "PPO reached 475 at 900 steps and held."


@pytest.mark.parametrize("step, text", [(640, "640"), (6144, "6.1k"), (11_000, "11k"),
                                        (1_200_000, "1.2M")])
def test_steps_text(step, text):
    assert steps_text(step) == text


def test_the_race_says_who_reached_80_percent_first_in_seconds():
    from mini_envs.catalog import REACHER

    def run(title, seconds_per_step, reach_at, steps):
        data = RunHistory(RunState("ppo", REACHER, "", label=title))
        for step in range(1000, steps + 1, 1000):
            success = 0.9 if step >= reach_at else 0.3
            data.add({"kind": "update", "step": step, "wall_time": step * seconds_per_step,
                      "metrics": {"eval_success": success, "eval_return": -5.0}})
        return data

    ppo = run("PPO (on-policy, 64 arms at once)", 0.0002, 160_000, 300_000)  # 32 s to 80%
    sac = run("SAC (off-policy, replay)", 0.003, 35_000, 60_000)  # 105 s to 80%
    line = outcome("race", [ppo, sac])
    assert line == ("PPO reached 80% success in 32 s (160k steps); SAC reached 80% success in "
                    "105 s (35k steps); PPO first, 3.3× sooner.")
    late = run("SAC (off-policy, replay)", 0.003, 10**9, 60_000)
    assert "SAC did not reach 80% success in 60k steps (best 30%)" in outcome("race", [ppo, late])
