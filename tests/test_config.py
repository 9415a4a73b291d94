"""One Config from the command line to the loss: every knob of every algorithm parses from its
``--set`` text and back, survives config.json, documents itself, and refuses a bad value in one
line naming the knob and its rule."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from algorithms.config import (
    ConfigError,
    config_class,
    config_from_dict,
    config_to_dict,
    describe_fields,
    parse_config,
    value_to_text,
)
from algorithms.config.fields import Domain
from algorithms.interface import ALGORITHMS
from tutor.cli.main import app

REPO = Path(__file__).resolve().parents[1]


def another_value(field) -> object:
    """A valid value of the field that is not its default."""
    domain: Domain = field.knob.domain
    default = field.default
    if field.type_name == "bool":
        return not default
    if field.type_name == "str":
        return next(c for c in domain.choices if c != default)
    if field.type_name.startswith("tuple"):
        return (7, 5)
    if default is None:  # float | None
        return 0.5 if domain.contains(0.5) else -0.5
    if field.type_name == "int":
        return default + 1 if domain.contains(default + 1) else default - 1
    for candidate in (default * 0.5, default + 0.25, 0.3):
        if candidate != default and domain.contains(candidate):
            return candidate
    raise AssertionError(f"no other value for {field.name}")


@pytest.mark.parametrize("algo", list(ALGORITHMS))
def test_every_knob_round_trips_through_the_parser_and_config_json(algo):
    fields = describe_fields(config_class(algo))
    assert fields and all(f.knob.doc for f in fields), "every knob documents itself"
    for field in fields:
        if field.name in ("num_minibatches", "update_epochs", "num_envs", "num_steps"):
            value = {"num_minibatches": 8, "update_epochs": 3, "num_envs": 4, "num_steps": 64}[
                field.name]
        else:
            value = another_value(field)
        text = value_to_text(value)
        config = parse_config(algo, [f"{field.name}={text}"])
        assert getattr(config, field.name) == value, (field.name, text)
        # config.json keeps it, and the run's Config comes back equal
        saved = json.loads(json.dumps(config_to_dict(config)))
        assert config_from_dict(algo, saved) == config, field.name


@pytest.mark.parametrize("algo", list(ALGORITHMS))
def test_defaults_are_valid_and_hashable(algo):
    config = config_class(algo)()
    assert hash(config) == hash(config_class(algo)())
    assert parse_config(algo) == config


@pytest.mark.parametrize(
    ("algo", "setting", "field", "rule"),
    [
        ("ppo", "clip_eps=-1", "clip_eps", "in (0, 1)"),
        ("ppo", "clip_eps=nan", "clip_eps", "finite"),
        ("ppo", "gamma=2", "gamma", "in [0, 1]"),
        ("ppo", "learning_rate=-1", "learning_rate", "> 0"),
        ("ppo", "learning_rate=inf", "learning_rate", "finite"),
        ("ppo", "hidden_sizes=0", "hidden_sizes", "≥ 1"),
        ("ppo", "anneal_lr=perhaps", "anneal_lr", "true or false"),
        ("ppo", "num_envs=many", "num_envs", "whole number"),
        ("ppo", "num_envs=１", "num_envs", "ASCII"),
        ("ppo", "num_minibatches=7", "num_minibatches", "divide"),
        ("ppo", "seed=-5", "seed", "≥ 0"),
        ("ppo", "total_steps=1e23", "total_steps", "in [1, 100,000,000]"),
        ("ppo", "nosuch=1", "nosuch", "ppo has no knob"),
        ("sac", "batch_size=0", "batch_size", "≥ 1"),
        ("npg", "cg_iters=0", "cg_iters", "≥ 1"),
        ("trpo", "delta=-0.01", "delta", "> 0"),
        ("ppo", "init_log_std=1000", "init_log_std", "in [-20, 2]"),
        ("ppo", "log_std_floor=3", "log_std_floor", "in [-20, 2]"),
        ("trpo", "normalize_rewards=sometimes", "normalize_rewards", "true or false"),
        ("reinforce", "optimizer=rmsprop", "optimizer", "one of sgd, adam"),
        ("td3", "policy_delay=0", "policy_delay", "≥ 1"),
    ],
)
def test_a_bad_value_names_the_knob_and_its_rule(algo, setting, field, rule):
    with pytest.raises(ConfigError) as err:
        parse_config(algo, [setting])
    assert err.value.field == field and rule in err.value.rule, str(err.value)


def test_a_python_config_is_checked_too():
    with pytest.raises(ConfigError, match="clip_eps"):
        config_class("ppo")(clip_eps=1.5)
    with pytest.raises(ConfigError, match="gamma"):
        dataclasses.replace(config_class("sac")(), gamma=-0.1)


def test_a_renamed_knob_in_an_old_config_json_still_loads():
    old = {"hidden": [32, 32], "normalize_observations": True, "no_longer_a_knob": 3}
    config = config_from_dict("ppo", old)
    assert config.hidden_sizes == (32, 32) and config.normalize_obs is True


@pytest.mark.parametrize("args", [["--set", "clip_eps=2"], ["--set", "bogus=1"],
                                  ["--steps", "0"], ["--seed", "-3"]])
def test_cli_errors_are_one_line_with_exit_2(args, tmp_path):
    result = CliRunner().invoke(app, ["train", "ppo", *args, "--headless", "--out",
                                      str(tmp_path / "run")])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tutor: error: "), result.stderr
    assert args[0] in lines[0]
    assert not (tmp_path / "run").exists()


def test_knobs_lists_every_field_with_its_symbol_rule_and_chapter():
    result = CliRunner().invoke(app, ["train", "ppo", "--knobs"])
    assert result.exit_code == 0, result.output
    assert "clip_eps (ε) = 0.2  [float; in (0, 1); chapter 4]" in result.output
    for field in describe_fields(config_class("ppo")):
        assert f"\n{field.name}" in "\n" + result.output


def test_knobs_for_an_env_show_the_defaults_a_run_there_starts_from():
    from algorithms.config import parse_config, value_to_text
    from mini_envs.catalog import REACHER

    result = CliRunner().invoke(app, ["train", "ppo", "--env", "reacher", "--knobs"])
    assert result.exit_code == 0, result.output
    tuned = parse_config("ppo", env_id=REACHER)  # what `tutor train ppo --env reacher` trains with
    general = config_class("ppo")()
    lines = result.output.splitlines()
    assert lines[0].startswith(f"# ppo on {REACHER}: ")
    for field in describe_fields(config_class("ppo")):
        line = next(line for line in lines if line.split(" ", 1)[0] == field.name)
        value = value_to_text(getattr(tuned, field.name))
        if getattr(tuned, field.name) != getattr(general, field.name):
            assert f"= {value} *  (default {field.default_text()})" in line, line
        else:
            assert f"= {value}  [" in line, line
    plain = CliRunner().invoke(app, ["train", "ppo", "--knobs"]).output
    assert "*" not in plain and "learning_rate (α) = 0.001  [" in plain


def test_configs_import_without_jax_or_numpy():
    code = ("import sys; from algorithms.config import parse_config, config_class; "
            "[config_class(a)() for a in ('reinforce','npg','trpo','ppo','ddpg','td3','sac')]; "
            "parse_config('ppo', ['clip_eps=0.1']); "
            "print(sorted(m for m in ('jax', 'numpy', 'optax', 'gymnasium') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO,
                         check=True, timeout=60)
    assert out.stdout.strip() == "[]"


def test_the_tuned_settings_parse_apply_for_their_env_only_and_yield_to_a_set():
    from algorithms.config.fields import STEPS
    from algorithms.config.tuned import TUNED
    from mini_envs.catalog import ENVS, envs_for

    assert {("ppo", "mini_envs/Reacher-v0"), ("trpo", "mini_envs/Reacher-v0"),
            ("npg", "mini_envs/Reacher-v0"), ("reinforce", "mini_envs/Reacher-v0")} <= set(TUNED)
    for (algo, env_id), tuned in TUNED.items():
        assert algo in ALGORITHMS and env_id in ENVS, (algo, env_id)
        assert env_id in envs_for("on-policy" if algo in ("reinforce", "npg", "trpo", "ppo") else "off-policy")
        config, default = parse_config(algo, env_id=env_id), parse_config(algo)
        hints = {f.name: f for f in describe_fields(config_class(algo))}
        for key, text in tuned.items():
            assert key in hints, (algo, key)
            assert value_to_text(getattr(config, key)) == value_to_text(
                parse_config(algo, [f"{key}={text}"]).__getattribute__(key)), (algo, key)
            assert getattr(config, key) != getattr(default, key), f"{algo} {key}: tuned = default"
        assert STEPS.contains(config.total_steps)
        # without the env, or for another env, the defaults; a --set wins over the tuned value
        assert parse_config(algo, env_id="mini_envs/CartPole-v0") == default
        key = next(iter(tuned))
        other = another_value(hints[key])
        if other == getattr(config, key):
            other = getattr(default, key)
        overridden = parse_config(algo, [f"{key}={value_to_text(other)}"], env_id=env_id)
        assert getattr(overridden, key) == other
        assert dataclasses.replace(overridden, **{key: getattr(config, key)}) == config



def test_a_runs_label_names_what_differs_from_the_defaults_on_its_env():
    from algorithms.rundir.layout import run_label
    from mini_envs.catalog import CARTPOLE, REACHER

    # the reacher's tuned settings are its defaults: a label of eight knobs named none of them
    assert run_label("ppo", REACHER, parse_config("ppo", env_id=REACHER)) == "ppo Reacher s0"
    assert run_label("td3", REACHER, parse_config("td3", env_id=REACHER, seed=2)) == "td3 Reacher s2"
    changed = parse_config("ppo", ["learning_rate=0.001"], env_id=REACHER)  # PPO's usual α
    assert run_label("ppo", REACHER, changed) == "ppo Reacher α=0.001 s0"
    assert run_label("ppo", CARTPOLE, parse_config("ppo", ["clip_eps=0.1"])) == "ppo ε=0.1 s0"
