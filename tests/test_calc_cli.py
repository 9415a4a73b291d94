"""`tutor calc ...` as a user runs it: every command in every output mode, and every error."""

import json
import os
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from tutor.cli.main import app

runner = CliRunner()

COMMANDS = {
    "ratio": ["--new", "0.99", "--old", "0.05"],
    "clip": ["--r", "1.5", "--adv", "2"],
    "kl": ["--p", "0.5,0.5", "--q", "0.9,0.1"],
    "entropy": ["--p", "0.9,0.05,0.05", "--alpha", "0.2"],
    "returns": ["--rewards", "1,0,1", "--values", "0.5,0.4,0.3", "--gamma", "0.99", "--lam", "0.95"],
    "npg": ["--fisher", "4,0;0,0.5", "--grad", "1,1", "--delta", "0.01"],
    "td3-target": ["--r", "1", "--gamma", "0.99", "--q1", "10", "--q2", "9"],
    "sac-target": ["--r", "1", "--gamma", "0.99", "--q1", "10", "--q2", "9", "--alpha", "0.2",
                   "--logp", "-1.2"],
    "action-grad": ["--action", "0.2,-0.1", "--target", "0.5,0.3", "--curvature", "1,2"],
}
RESULTS = {"ratio": 19.8, "clip": 2.4, "kl": 0.5108, "entropy": 0.3944, "npg": [0.25, 2.0],
           "td3-target": 9.91, "sac-target": 10.1476, "action-grad": [0.3, 0.8]}


def run(*args, env=None):
    return runner.invoke(app, ["calc", *args], env=env)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_in_json_mode(command):
    result = run(command, *COMMANDS[command], "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["schema"] == "rl-tutor.derivation/1"
    assert data["kind"] == command
    if command in RESULTS:
        assert data["result"]["value"] == pytest.approx(RESULTS[command], abs=1e-4)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_in_plain_and_rich_mode(command):
    plain = run(command, *COMMANDS[command], "--plain")
    assert plain.exit_code == 0, plain.output
    assert "result:" in plain.stdout and "\x1b[" not in plain.stdout
    rich = run(command, *COMMANDS[command])  # not a tty under the runner -> plain too
    assert rich.exit_code == 0 and "result:" in rich.stdout


def test_rich_mode_colours_on_a_terminal():
    from rich.console import Console

    import calculators as calc

    console = Console(force_terminal=True, color_system="standard", width=100)
    with console.capture() as cap:
        console.print(calc.clip(1.5, 2))
    out = cap.get()
    assert "\x1b[" in out and "2.4" in out


def test_a_pipe_gets_plain_text_and_no_color_on_a_terminal_keeps_the_columns(monkeypatch):
    result = run("clip", "--r", "1.5", "--adv", "2", env={"NO_COLOR": "1"})
    assert result.exit_code == 0 and "\x1b[" not in result.stdout  # a pipe: plain text
    from tutor.cli import calc as calc_cli

    monkeypatch.setenv("NO_COLOR", "1")
    monkeypatch.setattr(calc_cli.sys.stdout, "isatty", lambda: True, raising=False)
    assert calc_cli._mode(False, False) == "rich"  # Rich leaves the colour out, keeps the layout
    assert calc_cli._mode(True, False) == "plain" and calc_cli._mode(False, True) == "json"


def test_clip_sweep_prints_the_lecture_table():
    result = run("clip", "--r", "1.0,0.8,0.5,1.5", "--adv", "-2", "--plain")
    assert result.exit_code == 0
    lines = result.stdout.splitlines()
    assert any("−3.00 (unclipped)" in line and "yes — punished!" in line for line in lines)
    assert any(line.strip().startswith("0.80") and line.rstrip().endswith("edge") for line in lines)


@pytest.mark.parametrize(("command", "args"), [
    ("clip", ["--r", "1.5", "--adv", "2"]),
    ("ratio", ["--new", "0.9", "--old", "0.5"]),
    ("entropy", ["--logits", "1,2,3", "--temperature", "2"]),
])
def test_plot_unicode_and_ascii(command, args):
    uni = run(command, *args, "--plot", "--plain")
    assert uni.exit_code == 0
    assert any(ch in uni.stdout for ch in "⠁⠂⠄⡀●█")
    asc = run(command, *args, "--plot", "--ascii", "--plain")
    assert asc.exit_code == 0
    picture = asc.stdout.split("\n\n")[-1]
    assert picture.strip() and all(ord(ch) < 128 for ch in picture.replace("−", "-"))


def test_other_calc_forms():
    assert run("ratio", "--logp-new", "-0.01", "--logp-old", "-3", "--json").exit_code == 0
    assert run("kl", "--logits-p", "1,2,3", "--logits-q", "0,0,1", "--temperature", "2",
               "--json").exit_code == 0
    gauss = run("kl", "--gaussian", "0,1", "1,2", "--bits", "--json")
    assert gauss.exit_code == 0 and json.loads(gauss.stdout)["inputs"]["units"] == "bits"
    diag = run("kl", "--gaussian", "0,0;1,1", "1,0;2,1", "--json")
    assert diag.exit_code == 0
    ent = run("entropy", "--gaussian", "0.5,1.0", "--json")
    assert ent.exit_code == 0 and json.loads(ent.stdout)["notes"]
    smooth = run("td3-target", "--r", "1", "--q1", "10", "--q2", "9", "--mu-next", "0.3",
                 "--noise", "0.2", "--z", "1.5", "--json")
    assert json.loads(smooth.stdout)["result"]["value"] == pytest.approx(9.91)
    done = run("sac-target", "--r", "1", "--q1", "10", "--q2", "9", "--alpha", "0.2", "--logp",
               "-1.2", "--done", "--json")
    assert json.loads(done.stdout)["result"]["value"] == 1.0


ERRORS = [
    (["clip", "--r", "-1", "--adv", "2"], "--r", "> 0"),
    (["clip", "--r", "1.5", "--adv", "2", "--eps", "1.5"], "--eps", "(0, 1)"),
    (["clip", "--r", "1.5,abc", "--adv", "2"], "--r", "number"),
    (["clip", "--r", "1.5", "--adv", "two"], "--adv", "'two'"),
    (["ratio", "--new", "0.9"], "--old", "together"),
    (["kl", "--p", "0.5,0.6", "--q", "0.9,0.1"], "--p", "sum to 1"),
    (["kl", "--p", "0.5,0.5", "--q", "0.2,0.3,0.5"], "--p", "equal length"),
    (["entropy", "--p", "-0.5,1.5"], "--p", "≥ 0"),
    (["returns", "--rewards", "1,0,1", "--values", "0.5"], "--rewards", "equal length"),
    (["npg", "--fisher", "1,2;2,1", "--grad", "1,1"], "--fisher", "positive definite"),
    (["npg", "--fisher", "1,0.5;0.2,1", "--grad", "1,1"], "--fisher", "symmetric"),
    (["td3-target", "--r", "1", "--q1", "1", "--q2", "2", "--noise", "0.2"], "--noise", "give --mu-next"),
    (["kl", "--gaussian", "0,1", "1,2", "--p", "0.5,0.5"], "--gaussian", "combined with --p"),
    (["entropy", "--p", "0.5,0.5", "--mu", "0"], "--mu", "give --gaussian"),
    (["action-grad", "--action", "0.1", "--target", "0.2", "--curvature", "0"], "--curvature", "> 0"),
    (["clip", "--adv", "1"], "--r", "Missing"),
]


@pytest.mark.parametrize(("args", "option", "rule"), ERRORS)
def test_bad_input_is_one_line_exit_2(args, option, rule):
    for mode in ([], ["--plain"]):
        result = run(*args, *mode)
        assert result.exit_code == 2
        assert result.stdout == ""
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1, result.stderr
        assert option in lines[0] and rule in lines[0] and "Traceback" not in result.stderr


@pytest.mark.parametrize(("args", "option", "rule"), ERRORS[:6])
def test_bad_input_in_json_mode_is_json_on_stderr(args, option, rule):
    result = run(*args, "--json")
    assert result.exit_code == 2
    err = json.loads(result.stderr)
    assert err["error"]["option"] == option and rule in err["error"]["message"]


def test_help_has_an_example_for_every_command():
    for command in COMMANDS:
        result = run(command, "--help")
        assert result.exit_code == 0
        assert "Example" in result.stdout and f"tutor calc {command}" in result.stdout


def test_real_process_exit_code_and_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "tutor", "calc", "clip", "--r", "0", "--adv", "1"],
                          capture_output=True, text=True, env={**os.environ, "NO_COLOR": "1"})
    assert proc.returncode == 2
    assert proc.stderr.strip() == "tutor: error: --r: must be > 0 (got 0)"
    ok = subprocess.run([sys.executable, "-m", "tutor", "calc", "clip", "--r", "1.5", "--adv", "2"],
                        capture_output=True, text=True)
    assert ok.returncode == 0 and "2.4" in ok.stdout
