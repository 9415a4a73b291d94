"""`tutor envs` and `tutor envs show` driven through the real root app."""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import tutor.cli.envs as envs_cli
from tutor.cli.main import app

runner = CliRunner()


def test_envs_lists_every_env_with_its_spaces():
    result = runner.invoke(app, ["envs"])
    assert result.exit_code == 0, result.output
    for name, env_id in envs_cli._names().items():
        assert name in result.output and env_id in result.output
    assert "Discrete(2)" in result.output
    assert "Box(-1, 1, (1,)) float32" in result.output and "Box(-1, 1, (2,)) float32" in result.output
    assert "500 steps, solved at return ≥ 475" in result.output
    assert "50 steps, solved at success rate ≥ 80%" in result.output  # the catalog's goals
    assert max(len(line) for line in result.output.splitlines()) <= 80


def test_show_cartpole_plays_an_episode_and_prints_the_return():
    result = runner.invoke(app, ["envs", "show", "cartpole", "--policy", "random", "--episodes", "1"])
    assert result.exit_code == 0, result.output
    assert "┼" in result.output and "◘" in result.output  # the last frame: track and cart
    lines = [line for line in result.output.splitlines() if line.startswith("episode 1: return ")]
    assert len(lines) == 1
    total, steps = lines[0].split()[3], lines[0].split()[5]
    assert float(total) == float(steps) > 0  # +1 per step


@pytest.mark.parametrize("name", ["cartpole", "cartpole-continuous", "reacher"])
def test_show_without_animation_prints_one_line_per_episode(name):
    result = runner.invoke(app, ["envs", "show", name, "--policy", "zero", "--episodes", "2", "--no-animate"])
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert [line.split(":")[0] for line in lines] == ["episode 1", "episode 2", "mean return over 2 episodes"]
    if name == "reacher":
        assert "over 50 steps (time limit), final distance" in lines[0]


def test_show_is_reproducible_with_a_seed():
    args = ["envs", "show", "cartpole-continuous", "--episodes", "3", "--no-animate", "--seed", "7"]
    assert runner.invoke(app, args).output == runner.invoke(app, args).output


@pytest.mark.parametrize(
    "args,message",
    [
        (["show", "carpole"], "ENV: must be one of cartpole, cartpole-continuous, reacher or their "
                              "ids (got 'carpole'); did you mean mini_envs/CartPole-v0?"),
        (["show", "Pendulum-v1"], "ENV: must be one of cartpole"),  # Gymnasium's, not ours
        (["show", "cartpole", "--policy", "greedy"], "--policy: must be one of random, zero"),
        (["show", "cartpole", "--episodes", "0"], "--episodes: must be in [1, 100,000]"),
        (["show", "cartpole", "--seed", "-1"], "--seed: must be a whole number in [0, "),
        (["show", "cartpole", "--fps", "nan"], "--fps: must be a finite positive"),
        (["show", "cartpole", "--fps", "-5"], "--fps: must be a finite positive"),
        (["show", "cartpole", "--episodes", "many"], "'many' is not a valid int"),
        (["show"], "Missing argument 'ENV'"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(args, message):
    result = runner.invoke(app, ["envs", *args])
    assert result.exit_code == 2
    errors = result.stderr.strip().splitlines()
    assert len(errors) == 1 and errors[0].startswith("tutor: error: ") and message in errors[0]


def test_animation_redraws_in_place_on_a_terminal(monkeypatch):
    monkeypatch.setattr(envs_cli, "_is_terminal", lambda: True)
    monkeypatch.setattr(envs_cli.time, "sleep", lambda seconds: None)
    result = runner.invoke(app, ["envs", "show", "cartpole", "--fps", "1000", "--episodes", "2"])
    assert result.exit_code == 0, result.output
    steps = [int(part.split()[0]) for part in result.output.split(" over ")[1:3]]
    frame_height = 12
    # every frame after an episode's first goes back up over the previous one; a new episode starts
    # below the last frame and its return line, so no line of the first episode is overwritten
    assert result.output.count(f"\x1b[{frame_height}F") == sum(steps)
    assert result.output.count(f"\x1b[{frame_height + 1}F") == 0
    first_line_end = result.output.index("episode 1: return")
    assert "\x1b[" not in result.output[first_line_end:].split("\n")[0]
    assert result.output.splitlines()[-1].startswith("\x1b[?25hmean return over 2 episodes: ")  # cursor back


def test_ctrl_c_stops_cleanly(monkeypatch):
    calls = []

    def sleep(seconds):
        calls.append(seconds)
        if len(calls) == 3:
            raise KeyboardInterrupt

    monkeypatch.setattr(envs_cli, "_is_terminal", lambda: True)
    monkeypatch.setattr(envs_cli.time, "sleep", sleep)
    result = runner.invoke(app, ["envs", "show", "reacher", "--fps", "20"])
    assert result.exit_code == 130
    assert calls == [0.05] * 3
    assert "stopped in episode 1 after 2 steps, return so far" in result.output
    assert result.output.index("\x1b[?25h") > result.output.index("stopped")  # cursor shown again
    assert result.stderr == "tutor: error: interrupted by Ctrl-C\n"


def test_envs_cli_import_stays_light():
    code = "import sys, tutor.cli.envs; print(sorted({'gymnasium', 'pymunk', 'mini_envs', 'numpy'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_a_real_sigint_stops_a_running_show():
    """The process gets SIGINT mid-run (after its first episode line) and ends cleanly with 130."""
    process = subprocess.Popen(
        [sys.executable, "-m", "tutor", "envs", "show", "cartpole", "--episodes", "100000", "--no-animate"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stdout.readline().startswith("episode 1: return ")
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=30)
    finally:
        process.kill()
    assert process.returncode == 130
    assert "stopped in episode" in out and err == "tutor: error: interrupted by Ctrl-C\n"


def test_show_takes_an_id_or_a_short_name_in_any_case():
    by_id = runner.invoke(app, ["envs", "show", "mini_envs/Reacher-v0", "--no-animate"])
    by_name = runner.invoke(app, ["envs", "show", "Reacher", "--no-animate"])
    assert by_id.exit_code == by_name.exit_code == 0, by_id.output + by_name.output
    assert by_id.output == by_name.output and "final distance" in by_id.output


def test_a_short_name_resolves_and_a_near_miss_finds_our_id():
    from mini_envs.catalog import CARTPOLE_CONTINUOUS, PENDULUM, REACHER, closest, resolve

    assert resolve("reacher") == resolve(" Reacher ") == REACHER
    assert resolve("Reacher-v0") == "Reacher-v0"  # not a short name: taken as an id, as typed
    assert closest("Reacher-v0") == closest("mini_envs/reacher-v1") == REACHER
    assert closest("cartpole-continous") == CARTPOLE_CONTINUOUS
    assert closest("Pendulum-v0") == PENDULUM
    assert closest("Hopper-v4") is None and closest("") is None


@settings(max_examples=200, deadline=None)
@given(text=st.text(max_size=30))
def test_fuzz_resolve_and_closest_take_any_text(text):
    from mini_envs.catalog import ENVS, closest, resolve

    assert isinstance(resolve(text), str)
    near = closest(text)
    assert near is None or (near in ENVS and ENVS[near].listed)
