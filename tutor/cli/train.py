"""`tutor train`: parse the algorithm, the env, the budget, the seed(s) and the knobs into a
validated Config, then train headless (``tutor.runs.headless``) or open the TUI's Train screen.

Only typer is imported here; jax, gymnasium and the algorithms load inside the command, so
`tutor calc ...` stays fast.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from tutor.cli.errors import InputError
from tutor.cli.options import ascii_int

app = typer.Typer()


def _config_error(exc, steps: int | None = None, seed: int | None = None) -> InputError:
    """A ConfigError as the option the user typed: --steps, --seed, ALGO, or --set KEY."""
    if exc.field == "total_steps" and steps is not None:
        return InputError("--steps", exc.rule)
    if exc.field == "seed" and seed is not None:
        return InputError("--seed", exc.rule)
    if exc.field in ("ALGO", "--set"):
        return InputError(exc.field, exc.rule)
    return InputError(f"--set {exc.field}", exc.rule)


def _why_not(root: Path, exc: OSError) -> str:
    """Why a run directory cannot be made under ``root``, in words."""
    if root.exists() and not root.is_dir():
        return "it is a file, not a directory"
    return exc.strerror or str(exc)


def _print_knobs(algo: str, env: str | None = None) -> None:
    """ALGO's knobs with their defaults; with ``env``, the defaults a run there starts from (the
    settings tuned for it, ``config.tuned``, each marked with the general default it replaces)."""
    from algorithms.config import config_class, describe_fields, parse_config, value_to_text
    from algorithms.config.tuned import tuned_settings

    tuned = {pair.split("=", 1)[0] for pair in tuned_settings(algo, env)}
    if tuned:
        print(f"# {algo} on {env}: {len(tuned)} knobs tuned for it (bench/RESULTS.md), marked *")
        on_env = parse_config(algo, env_id=env)  # what a run there starts from
    for f in describe_fields(config_class(algo)):
        symbol = f" ({f.knob.symbol})" if f.knob.symbol else ""
        rule = "" if f.type_name == "bool" else f"; {f.knob.rule()}"
        chapter = f"; chapter {f.knob.chapter}" if f.knob.chapter is not None else ""
        value = f.default_text()
        if f.name in tuned:
            value = f"{value_to_text(getattr(on_env, f.name))} *  (default {value})"
        print(f"{f.name}{symbol} = {value}  [{f.type_name}{rule}{chapter}]")
        print(f"    {f.knob.doc}")


@app.command("train")
def train(
    algo: str = typer.Argument(..., help="reinforce, npg, trpo, ppo, ddpg, td3 or sac."),
    env: str | None = typer.Option(None, "--env", help="A Gymnasium env id, or one of our short names: cartpole, cartpole-continuous, reacher (`tutor envs` lists them; default: the cart-pole the algorithm's actions fit, discrete for reinforce, npg, trpo and ppo, continuous for ddpg, td3 and sac)."),
    steps: int | None = typer.Option(None, "--steps", click_type=ascii_int(), help="Env steps to train for (default: the config's total_steps)."),
    seed: int | None = typer.Option(None, "--seed", click_type=ascii_int(), help="Seed of the networks, sampling and envs (≥ 0)."),
    seeds: str | None = typer.Option(None, "--seeds", help="Several seeds side by side, e.g. 0-4 or 0,2,5: one run each, in parallel processes (at most one per CPU at a time, or RL_TUTOR_PARALLEL), and a summary of how many reached the goal."),
    settings: list[str] = typer.Option([], "--set", help="A knob, key=value (repeatable); --knobs lists them."),
    out: str | None = typer.Option(None, "--out", help="Run directory, new or empty (default: a new one under the user data dir)."),
    headless: bool = typer.Option(False, "--headless", help="Print a progress bar instead of opening the TUI's live charts (also when stdout is not a terminal)."),
    eval_episodes: int = typer.Option(10, "--eval-episodes", click_type=ascii_int(1, 1000), help="Deterministic episodes evaluated at the end (1 to 1000)."),
    knobs: bool = typer.Option(False, "--knobs", help="List ALGO's knobs (name, default, rule, what it does) and exit."),
) -> None:
    """Train ALGO on ENV, writing config.json, metrics.jsonl, summary.json, params.npz and best.npz.

    Ctrl-C stops after the current update and keeps everything written.

    Without --headless, on a terminal, the run opens in the TUI's Train screen with live charts.
    """
    from algorithms import rundir
    from algorithms.common.envs import EnvError, check_env
    from algorithms.config import ConfigError, config_class, parse_config
    from algorithms.interface import family_of
    from mini_envs.catalog import default_env, resolve
    from tutor.runs.spec import RunSpec

    env = resolve(env) if env is not None else None  # `reacher` and the other short names
    try:
        config_class(algo)  # an unknown ALGO is named before anything else
        if knobs:
            _print_knobs(algo, env)
            return
        if env is None:
            env = default_env(family_of(algo))
        config = parse_config(algo, settings, steps=steps, seed=seed, env_id=env)
    except ConfigError as exc:
        raise _config_error(exc, steps, seed) from None
    seed_list = None
    if seeds is not None:
        if seed is not None:
            raise InputError("--seeds", "give --seed or --seeds, not both")
        if out is not None:
            raise InputError("--out", "with --seeds each seed gets its own run directory under "
                             "the runs folder; --out takes one run")
        try:
            seed_list = rundir.parse_seeds(seeds)
        except rundir.RunDirError as exc:
            raise InputError("--seeds", exc.problem) from None
    try:
        check_env(algo, env)
    except EnvError as exc:
        raise InputError("--env", exc.rule) from None
    if seed_list is not None:
        _train_seeds(algo, env, config, seed_list, headless, eval_episodes)
        return
    try:
        if out is not None:
            if not out.strip():
                raise rundir.RunDirError("--out", "is empty; give a directory")
            run_dir = rundir.make_run_dir(Path(out).expanduser())
        else:
            run_dir = rundir.new_run_dir(algo, env)
    except rundir.RunDirError as exc:
        raise InputError("--out", exc.problem if exc.where == "--out" else str(exc)) from None
    except OSError as exc:  # the runs folder cannot be made
        where = "--out" if out is not None else rundir.runs_root_name()
        raise InputError(where, f"cannot make a run directory under {rundir.runs_root()}: "
                         f"{_why_not(rundir.runs_root(), exc)}") from None
    spec = RunSpec(algo, env, config, out=str(run_dir), eval_episodes=eval_episodes)
    if not headless and sys.stdout.isatty() and sys.stdin.isatty():
        from tutor.tui.app import run_training_app

        run_training_app([spec])
        return
    from tutor.runs.headless import train_one

    code = train_one(spec)
    if code:
        raise typer.Exit(code)


def _train_seeds(algo: str, env: str, config: Any, seeds: list[int], headless: bool,
                 eval_episodes: int) -> None:
    """One run per seed (``tutor.runs.seeds``), side by side through the run queue."""
    from algorithms import rundir
    from tutor.runs.seeds import seed_group
    from tutor.runs.spec import RunSpec

    root = rundir.runs_root()
    live = not headless and sys.stdout.isatty() and sys.stdin.isatty()
    spec = RunSpec(algo, env, config, out="", frame_every=0.5 if live else 0.0,
                   eval_episodes=eval_episodes)
    try:
        specs = seed_group(spec, seeds, root)
    except OSError as exc:
        raise InputError(rundir.runs_root_name(), f"cannot make the run directories under {root}: "
                         f"{_why_not(root, exc)}") from None
    if live:
        from tutor.tui.app import run_training_app

        run_training_app(specs)
        return
    from tutor.runs.headless import train_group

    code = train_group(specs, root, specs[0].group)
    if code:
        raise typer.Exit(code)
