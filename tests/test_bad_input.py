"""Bad paths, broken run directories and odd state files: one `tutor: error:` line, exit code 2,
never a traceback, and nothing the learner saved is touched. Plus a seeded property-based fuzz
of the train, runs, eval, envs and progress commands."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from tutor.cli.main import app

RECORDED = Path(__file__).parent / "data" / "recorded_ppo"


def invoke(args: list[str], **env: str):
    result = CliRunner().invoke(app, args, env=env or None)
    return result


def assert_one_line_error(result, *names: str) -> str:
    assert result.exit_code == 2, (result.exit_code, result.output, result.stderr)
    assert "Traceback" not in result.output + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tutor: error: "), result.stderr
    for name in names:
        assert name in lines[0], (name, lines[0])
    return lines[0]


@pytest.fixture
def runs(tmp_path, monkeypatch):
    """A runs folder holding one good run (recorded PPO) and nothing else yet."""
    root = tmp_path / "runs"
    shutil.copytree(RECORDED, root / "good")
    monkeypatch.setenv("RL_TUTOR_RUNS", str(root))
    return root


def broken_copy(root: Path, name: str) -> Path:
    path = root / name
    shutil.copytree(RECORDED, path)
    return path


# --- paths that are not runs ----------------------------------------------------------------------
@pytest.mark.parametrize("command", [["eval"], ["runs", "show"]])
def test_an_absolute_path_that_is_not_a_run(command, runs, tmp_path):
    (tmp_path / "plain").mkdir()
    for target in (str(tmp_path / "plain"), str(tmp_path / "missing"), "/dev/null", "/"):
        assert_one_line_error(invoke([*command, target]), "RUN")


def test_runs_root_that_is_a_file(runs, tmp_path):
    (tmp_path / "file").write_text("x")
    assert_one_line_error(invoke(["runs", "--root", str(tmp_path / "file")]), "--root")
    for args in (["runs", "--root", ""], ["eval", "x", "--root", " "], ["inspect", "x", "--root", ""]):
        assert_one_line_error(invoke(args), "--root", "empty")  # not the working directory
    # set by the variable, the error names the variable, not an option nobody typed
    for args in (["runs"], ["train", "ppo", "--steps", "64", "--headless"],
                 ["train", "ppo", "--steps", "64", "--headless", "--seeds", "0-1"]):
        line = assert_one_line_error(invoke(args, RL_TUTOR_RUNS=str(tmp_path / "file")),
                                     "RL_TUTOR_RUNS")
        assert "--root" not in line and "--out" not in line


# --- broken run directories -----------------------------------------------------------------------
PARAMS_DAMAGE = {
    "truncated": lambda p: p.write_bytes((RECORDED / "summary.json").read_bytes()[:7]),
    "empty": lambda p: p.write_bytes(b""),
}


@pytest.mark.parametrize("damage", ["truncated", "empty", "foreign"])
def test_eval_of_broken_params_names_the_run_and_the_file(damage, runs):
    import numpy as np

    run = broken_copy(runs, "broken")
    params = run / "params.npz"
    if damage == "foreign":
        np.savez(params, something=np.zeros(3))
    else:
        import zipfile

        with zipfile.ZipFile(params, "w") as z:  # a real params.npz first, then damaged
            z.writestr("x.npy", b"")
        PARAMS_DAMAGE[damage](params)
    line = assert_one_line_error(invoke(["eval", str(run), "--params", "final"]), "params.npz")
    assert "broken" in line


@pytest.mark.parametrize("config", ["{}", "[]", '{"algo": "ppo", "env_id": "mini_envs/CartPole-v0",'
                                    ' "config": null}', "not json", b"\xff\xfe",
                                    '{"algo": "ppo", "env_id": "mini_envs/CartPole-v0", '
                                    '"config": {"clip_eps": -1}}',
                                    '{"algo": "nosuch", "env_id": "x", "config": {}}'])
def test_a_broken_config_json_is_named_and_the_listing_goes_on(config, runs):
    run = broken_copy(runs, "broken")
    path = run / "config.json"
    path.write_bytes(config if isinstance(config, bytes) else config.encode())
    line = assert_one_line_error(invoke(["eval", str(run)]), "config.json")
    assert "--set" not in line and "ALGO" not in line  # options eval doesn't have
    listed = invoke(["runs"])
    assert listed.exit_code == 0 and "good" in listed.output and "broken" in listed.output


def test_an_unknown_env_in_a_stored_config(runs):
    run = broken_copy(runs, "broken")
    data = json.loads((run / "config.json").read_text())
    data["env_id"] = "NoSuchEnv-v9"
    (run / "config.json").write_text(json.dumps(data))
    assert_one_line_error(invoke(["eval", str(run)]), "NoSuchEnv-v9")


@pytest.mark.parametrize("summary", ["garbage", "[1, 2]", '{"steps": "abc"}', "null"])
def test_a_broken_summary_marks_its_run_broken_and_lists_the_rest(summary, runs):
    run = broken_copy(runs, "broken")
    (run / "summary.json").write_text(summary)
    listed = invoke(["runs"], COLUMNS="120")
    assert listed.exit_code == 0 and "good" in listed.output
    row = next(line for line in listed.output.splitlines() if "broken" in line and "│" in line)
    cells = [cell.strip() for cell in row.strip("│ ").split("│")]
    assert cells[2] == "broken" and cells[3] == "-"  # no steps to show, not 0
    assert_one_line_error(invoke(["runs", "show", str(run)]), "summary.json")


def test_a_non_utf8_byte_in_metrics_is_skipped(runs):
    run = broken_copy(runs, "broken")
    with open(run / "metrics.jsonl", "ab") as f:
        f.write(b'{"kind": "episode", "step": 1, \xff\n')
    shown = invoke(["runs", "show", str(run)])
    assert shown.exit_code == 0, shown.output


# --- --out and state paths ------------------------------------------------------------------------
def test_out_paths_that_cannot_hold_a_run(tmp_path):
    (tmp_path / "file").write_text("x")
    # /proc and /sys look writable to root, yet no directory can be made there
    for out in (str(tmp_path / "file"), str(tmp_path / "file" / "sub"), "/dev/null/run", "",
                "/proc/rl-tutor-run", "/sys/kernel/rl-tutor-run", "/proc/self/run"):
        assert_one_line_error(invoke(["train", "ppo", "--steps", "64", "--headless",
                                      "--out", out]), "--out")
    shutil.copytree(RECORDED, tmp_path / "taken")
    assert_one_line_error(invoke(["train", "ppo", "--headless", "--out", str(tmp_path / "taken")]),
                          "--out", "already holds a run")


def test_progress_with_a_state_home_that_is_a_file(tmp_path):
    (tmp_path / "state").write_text("x")
    for args in (["progress"], ["progress", "--reset"]):
        assert_one_line_error(invoke(args, XDG_STATE_HOME=str(tmp_path / "state")), "progress")


def test_a_progress_json_that_is_a_directory_is_refused_and_left_alone(tmp_path):
    state = tmp_path / "state"
    (state / "rl-tutor" / "progress.json").mkdir(parents=True)
    for args in (["progress"], ["progress", "--reset"]):
        assert_one_line_error(invoke(args, XDG_STATE_HOME=str(state)), "progress.json")
    assert (state / "rl-tutor" / "progress.json").is_dir()


# --- seeds and envs -------------------------------------------------------------------------------
@pytest.mark.parametrize("args, names", [
    (["train", "ppo", "--seed", "-1", "--headless"], ["--seed", "≥ 0"]),
    (["train", "ppo", "--set", "seed=-5", "--headless"], ["seed", "≥ 0"]),
    (["envs", "show", "cartpole", "--seed", "-1"], ["--seed"]),
    (["train", "ppo", "--env", "CarRacing-v3", "--headless"], ["--env", "CarRacing-v3"]),
    # a mistyped id of ours is answered with ours, not with Gymnasium's MuJoCo Reacher-v5
    (["train", "sac", "--env", "Reacher-v0", "--headless"],
     ["--env", "'Reacher-v0'", "did you mean mini_envs/Reacher-v0?"]),
    # a short name is our env's id: here one SAC cannot take
    (["train", "sac", "--env", "cartpole", "--headless"],
     ["--env", "sac cannot train on mini_envs/CartPole-v0"]),
    (["train", "ppo", "--env", "LunarLander-v3", "--headless"], ["--env", "LunarLander-v3"]),
    (["eval", "good", "--fps", "nan", "--render"], ["--fps"]),
    (["eval", "good", "--params", "middle"], ["--params"]),
])
def test_seeds_envs_and_options(args, names, runs, tmp_path):
    if args[0] == "train":
        args = [*args, "--out", str(tmp_path / "run")]
    assert_one_line_error(invoke(args), *names)
    assert not (tmp_path / "run" / "config.json").exists()


# --- the fuzz -------------------------------------------------------------------------------------
numbers = st.one_of(
    st.integers(-10**30, 10**30).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["nan", "inf", "-inf", "1e308", "1e-320", "-0", "１", "𝟙", "", " ", "0x10",
                     "1_000", "3/4", "none", "true", "[1]", "(2,)", "1,2", "--", "é"]),
)
words = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
                max_size=12)
knob_names = st.sampled_from(["clip_eps", "gamma", "learning_rate", "hidden_sizes", "seed",
                              "target_kl", "anneal_lr", "num_minibatches", "total_steps", "tau",
                              "alpha", "policy_delay", "optimizer", "delta", "nosuch", ""])
algos = st.sampled_from(["ppo", "sac", "td3", "ddpg", "npg", "trpo", "reinforce", "PPO", "nosuch"])


@st.composite
def commands(draw):
    kind = draw(st.sampled_from(["train", "eval", "runs", "runs-show", "envs", "progress"]))
    if kind == "train":
        args = ["train", draw(algos), "--headless", "--knobs"] if draw(st.booleans()) else [
            "train", draw(algos), "--headless", "--steps", "0"]
        for _ in range(draw(st.integers(0, 3))):
            args += ["--set", f"{draw(knob_names)}={draw(numbers)}"]
        if draw(st.booleans()):
            args += ["--seed", draw(numbers)]
        if draw(st.booleans()):
            args += ["--env", draw(st.sampled_from(["mini_envs/CartPole-v0", "NoSuch-v0", "",
                                                    "mini_envs/Reacher-v0", "../x", "reacher",
                                                    "Reacher-v0", " CARTPOLE "]))]
        return args
    if kind == "eval":
        return ["eval", draw(st.one_of(words, st.sampled_from(["good", "/", "/dev/null", ".."]))),
                "--episodes", draw(numbers), "--fps", draw(numbers)]
    if kind == "runs":
        return ["runs", "--root", draw(st.one_of(words, st.sampled_from(["/dev/null", "/"])))]
    if kind == "runs-show":
        return ["runs", "show", draw(words)]
    if kind == "envs":
        # a valid episode count plays that many episodes: keep the valid ones to a few
        episodes = draw(st.one_of(st.sampled_from(["1", "2"]), numbers.filter(
            lambda t: not t.strip().isdigit() or int(t) > 10**6 or int(t) == 0)))
        return ["envs", "show", draw(st.sampled_from(["cartpole", "reacher", "nosuch",
                                                      "mini_envs/Reacher-v0", "Pendulum-v1"])),
                "--episodes", episodes, "--seed", draw(numbers), "--fps", draw(numbers),
                "--no-animate"]
    return ["progress"]


@settings(max_examples=400, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(args=commands())
def test_fuzz_exits_0_or_2_with_one_line_and_no_traceback(args, runs, tmp_path_factory):
    # a run never starts: train's budget is 0 or --knobs exits early, so every case is input
    # checking only; eval/runs read the runs folder, which holds one good run
    state = tmp_path_factory.mktemp("state")
    result = CliRunner().invoke(app, args, env={"XDG_STATE_HOME": str(state),
                                                "RL_TUTOR_RUNS": os.environ["RL_TUTOR_RUNS"]})
    assert result.exit_code in (0, 2), (args, result.exit_code, result.output, result.stderr)
    assert "Traceback" not in result.output + result.stderr, args
    if result.exit_code == 2:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("tutor: error: "), (args, result.stderr)


def _number_options():
    import typer
    from typer._click import Context, types

    def walk(command, path):
        for param in command.params:
            if isinstance(param.type, types.IntParamType | types.FloatParamType):
                yield " ".join(path), param
        if hasattr(command, "list_commands"):  # a group, maybe loading its commands lazily
            ctx = Context(command)
            for name in command.list_commands(ctx):
                yield from walk(command.get_command(ctx, name), [*path, name])

    return list(walk(typer.main.get_command(app), []))


def test_every_number_option_refuses_digits_that_are_not_ascii():
    # int() and float() read '１' and '𝟙' as 1: each number option of every command refuses them
    from tutor.cli.options import AsciiFloat, AsciiInt

    options = _number_options()
    assert {"train", "eval", "inspect", "envs show", "lab train"} <= {path for path, _ in options}
    for path, param in options:
        assert isinstance(param.type, AsciiInt | AsciiFloat), (path, param.opts)
        with pytest.raises(Exception, match="ASCII digits"):
            param.type.convert("１", param, None)
        assert param.type.convert(" 5 ", param, None) == 5 or param.type.max is not None
    for words in (["train", "ppo", "--steps", "１００", "--headless"],
                  ["envs", "show", "cartpole", "--episodes", "𝟙"],
                  ["train", "ppo", "--seed", "１", "--knobs"]):
        result = CliRunner().invoke(app, words)
        assert result.exit_code == 2, (words, result.output)
        lines = [line for line in result.output.splitlines() if line.strip()]
        assert len(lines) == 1 and "ASCII digits" in lines[0] and "Traceback" not in result.output


# --- broken run directories, fuzzed ---------------------------------------------------------------
RUN_FILES = ("config.json", "summary.json", "metrics.jsonl", "probes.jsonl", "params.npz")
json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(
        st.sampled_from(["algo", "env_id", "config", "steps", "status", "pid", "kind", "update",
                         "label", "x"]), inner, max_size=4),
    max_leaves=8)


@st.composite
def damages(draw):
    """One way a file of a run directory can be broken: random bytes, a truncation, a JSON value
    of the wrong shape, a directory in its place, or gone."""
    kind = draw(st.sampled_from(["bytes", "truncate", "json", "directory", "missing"]))
    if kind == "bytes":
        return kind, draw(st.binary(max_size=64))
    if kind == "truncate":
        return kind, draw(st.floats(0.0, 0.99))
    if kind == "json":
        return kind, draw(json_values)
    return kind, None


def _break(path: Path, damage) -> None:
    kind, arg = damage
    original = path.read_bytes() if path.is_file() else b""
    if path.is_dir():
        shutil.rmtree(path)
    elif path.exists():
        path.unlink()
    if kind == "bytes":
        path.write_bytes(arg)
    elif kind == "truncate":
        path.write_bytes(original[:int(len(original) * arg)])
    elif kind == "json":
        path.write_text(json.dumps(arg))
    elif kind == "directory":
        path.mkdir()


@settings(max_examples=300, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(broken=st.lists(st.tuples(st.sampled_from(RUN_FILES), damages()), min_size=1, max_size=3,
                       unique_by=lambda fd: fd[0]),
       command=st.sampled_from([["runs"], ["runs", "show", "broken"], ["inspect", "broken"],
                                ["inspect", "broken", "--row", "1"],
                                ["eval", "broken", "--episodes", "1"]]))
def test_fuzz_broken_run_directories_never_crash_a_command(broken, command, tmp_path_factory):
    # every command that reads a run meets it broken in one to three files at once: it answers
    # with its listing (the run marked broken) or one error line, exit 0 or 2, never a traceback;
    # and it leaves the files as they were (a reader never writes)
    import numpy as np

    root = tmp_path_factory.mktemp("runs")
    run = broken_copy(root, "broken")
    np.savez(run / "params.npz", x=np.zeros(2))  # a foreign archive unless a damage replaces it
    (run / "probes.jsonl").write_text('{"update": 1, "step": 10}\n')
    for name, damage in broken:
        _break(run / name, damage)
    before = {p.name: (p.read_bytes() if p.is_file() else None) for p in run.iterdir()}
    result = CliRunner().invoke(app, command, env={"RL_TUTOR_RUNS": str(root)})
    assert result.exit_code in (0, 2), (broken, command, result.exit_code, result.output,
                                        result.stderr)
    assert "Traceback" not in result.output + result.stderr, (broken, command)
    if result.exit_code == 2:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("tutor: error: "), (broken, result.stderr)
    after = {p.name: (p.read_bytes() if p.is_file() else None) for p in run.iterdir()}
    assert after == before, command
