"""`tutor runs` (and `runs show`), `tutor eval` and `tutor inspect`: list the runs, print one,
play its policy, and read an update's probe as the chapter's table.

Only typer is imported here; the run directories are read through ``algorithms.rundir``, the
tables and charts drawn by ``tutor.render``.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import typer

from tutor.cli.errors import InputError
from tutor.cli.options import ascii_float, ascii_int


def _run_error(exc) -> InputError:
    """A RunDirError: RUN, --root, --out or --params when it is about one, else the file."""
    if exc.where in ("RUN", "--root", "--out", "--params"):
        return InputError(exc.where, exc.problem)
    return InputError("RUN", str(exc))


def _root_option(value: str | None) -> Path | None:
    """``--root`` as a path; ``--root ''`` (which a Path option reads as the working directory)
    is refused, as ``--out ''`` is."""
    if value is None:
        return None
    if not value.strip():
        raise InputError("--root", "is empty; give a directory")
    return Path(value).expanduser()


runs_app = typer.Typer(help="List and inspect training runs.", invoke_without_command=True)


@runs_app.callback()
def runs(
    ctx: typer.Context,
    root: str | None = typer.Option(None, "--root", callback=_root_option, help="Where to look (default: the user data dir)."),
) -> None:
    """List the runs, newest first."""
    ctx.obj = {"root": root}
    if ctx.invoked_subcommand is not None:
        return
    from rich.console import Console
    from rich.table import Table

    from algorithms import rundir
    from tutor.render.summary import fmt_value

    try:
        listed = rundir.list_runs(root)
    except rundir.RunDirError as exc:
        raise InputError("--root" if root is not None else rundir.runs_root_name(), str(exc)) from None
    console = Console()
    if not listed:
        console.print(f"no runs under {root or rundir.runs_root()}")
        return
    table = Table(title=f"runs under {root or rundir.runs_root()}", title_justify="left")
    table.add_column("run (for eval, runs show)", no_wrap=True)
    table.add_column("label", overflow="fold")
    table.add_column("status", no_wrap=True)
    table.add_column("steps", justify="right", no_wrap=True)
    table.add_column("return", justify="right", no_wrap=True)
    table.add_column("eval", justify="right", no_wrap=True)
    for s in listed:
        ev = s.get("eval") or {}
        table.add_row(
            s["name"], str(s.get("label") or s.get("algo", "")), str(s.get("status", "?")),
            "-" if s.get("status") == "broken" else f"{s.get('steps', 0):,}",
            fmt_value(s.get("recent_return"), 4), _eval_cell(ev, s.get("env_id", "")),
        )
    console.print(table)
    for s in listed:
        if s.get("status") == "broken":
            console.print(f"broken: {s['message']}", highlight=False, markup=False)


def _eval_cell(ev, env_id: str) -> str:
    """The final evaluation in the env's goal's terms: its success rate (80%) on a success-goal
    env, else its mean return."""
    from mini_envs.catalog import goal_success
    from tutor.render.summary import fmt_value

    if not isinstance(ev, dict):
        return "-"
    rate = goal_success(ev, env_id)
    return f"{rate:.0%}" if rate is not None else fmt_value(ev.get("mean_return"), 4)


@runs_app.command("show")
def runs_show(ctx: typer.Context, run: str = typer.Argument(..., help="A run name (or unique prefix) or directory.")) -> None:
    """Print a run's summary and its return curve."""
    from rich.console import Console

    from algorithms import rundir
    from tutor.render.summary import print_frame, return_curve, summary_table

    root = (ctx.obj or {}).get("root")
    try:
        loaded = rundir.load_run(run, root)
    except rundir.RunDirError as exc:
        raise _run_error(exc) from None
    console = Console()
    summary = dict(loaded.summary)
    summary.setdefault("algo", loaded.algo)
    summary.setdefault("env_id", loaded.env_id)
    summary.setdefault("run_dir", str(loaded.run_dir))
    console.print(summary_table(summary))
    print_frame(console, return_curve(rundir.read_history(loaded.run_dir).returns))


def _finite_fps(value: float) -> float:
    if not math.isfinite(value) or value < 0:
        raise InputError("--fps", f"must be a finite number ≥ 0 (got {value})")
    return value


eval_app = typer.Typer()


@eval_app.command("eval")
def evaluate(
    run: str = typer.Argument(..., help="A run name (or unique prefix) or directory."),
    episodes: int = typer.Option(10, "--episodes", click_type=ascii_int(1, 1000), help="Deterministic episodes to run (1 to 1000; they run side by side)."),
    render: bool = typer.Option(False, "--render", help="Draw the first episode's frames in the terminal."),
    fps: float = typer.Option(30.0, "--fps", click_type=ascii_float(), callback=_finite_fps, help="Frames per second with --render (0: as fast as possible)."),
    params: str = typer.Option("auto", "--params", help="Which parameters: best (the best periodic evaluation's, best.npz), final (params.npz), or auto: best if the run kept them, else final."),
    root: str | None = typer.Option(None, "--root", callback=_root_option, help="Where runs live (default: the user data dir)."),
) -> None:
    """Run a saved policy deterministically (the same seeds as the trainer's final evaluation)."""
    from rich.console import Console

    from algorithms import rundir, trainer

    if params not in ("auto", "best", "final"):
        raise InputError("--params", f"must be auto, best or final, not {params!r}")
    from algorithms.common.envs import EnvError, check_env

    try:
        loaded = rundir.load_run(run, root)
        try:
            check_env(loaded.algo, loaded.env_id)
        except EnvError as exc:
            raise rundir.RunDirError(f"{loaded.run_dir}/{rundir.CONFIG}", exc.rule) from None
        which = params if params != "auto" else ("best" if loaded.has_params("best") else "final")
        console = Console()
        if render:
            _render_episode(loaded, console, fps, which)
        result = trainer.evaluate_run(loaded, episodes, which)
    except rundir.RunDirError as exc:
        raise _run_error(exc) from None
    from tutor.render.words import best_eval_words

    best = best_eval_words(loaded.summary.get("best_eval")) if which == "best" else ""
    source = f"best.npz, {best}" if best else f"{which} parameters"
    returns = ", ".join(f"{r:.1f}" for r in result["returns"])
    piped = not console.is_terminal  # piped: one line each, for grep; a terminal wraps words
    console.print(f"{loaded.algo} on {loaded.env_id}, playing the {source}", soft_wrap=piped)
    console.print(f"mean return {result['mean_return']:.2f} over {episodes} "
                  f"episode{'s' if episodes != 1 else ''}  [{returns}]", soft_wrap=piped)
    if "success_rate" in result:
        console.print(f"success rate {result['success_rate']:.0%}")


inspect_app = typer.Typer()


@inspect_app.command("inspect")
def inspect(
    run: str = typer.Argument(..., help="A run name (or unique prefix or label) or directory."),
    update: int | None = typer.Option(None, "--update", click_type=ascii_int(), help="The probe of this update (default: the latest; `--update 0` lists them)."),
    row: int | None = typer.Option(None, "--row", click_type=ascii_int(), help="Work this row's sample through the calculator, line by line (1 is the first row)."),
    as_json: bool = typer.Option(False, "--json", help="The probe, its table and the row derivations as JSON."),
    root: str | None = typer.Option(None, "--root", callback=_root_option, help="Where runs live (default: the user data dir)."),
) -> None:
    """One update's own samples (its probe) as the chapter's table, worked by the calculators.

    Works on a finished run and on one still training."""
    import json as json_module

    from rich.console import Console

    from algorithms import rundir
    from tutor.render.inspect import ProbeError, action_box, view

    try:
        loaded = rundir.load_run(run, root)
    except rundir.RunDirError as exc:
        raise _run_error(exc) from None
    probes = rundir.read_probes(loaded.run_dir)
    if not probes:
        raise InputError("RUN", f"{loaded.run_dir} has no probes yet (probes.jsonl; the run keeps "
                         f"one every {loaded.config.probe_every} updates, from its first)")
    updates = [p["update"] for p in probes]
    console = Console(highlight=False)
    if update == 0:
        console.print(f"{loaded.summary.get('label') or loaded.name}: probes of updates "
                      + ", ".join(f"{u:,}" for u in updates))
        return
    if update is None:
        probe = probes[-1]
    else:
        matches = [p for p in probes if p["update"] == update]
        if not matches:
            near = min(updates, key=lambda u: abs(u - update))
            raise InputError("--update", f"no probe of update {update:,} (the nearest is {near:,}; "
                             "--update 0 lists them)")
        probe = matches[0]
    try:
        shown = view(loaded.algo, loaded.config, probe, action_box(loaded.env_id))
    except ProbeError as exc:
        raise InputError("RUN", f"{loaded.run_dir / rundir.PROBES}: {exc}") from None
    if row is not None and not 1 <= row <= len(shown.derivations):
        raise InputError("--row", f"must be in [1, {len(shown.derivations)}] (got {row})")
    derivation = shown.row_derivation(row - 1) if row is not None else None
    if row is not None and derivation is None:
        raise InputError("--row", f"{loaded.algo}'s probe rows have no per-sample derivation")
    if as_json:
        data = {"run": str(loaded.run_dir), "algo": loaded.algo, "probe": probe,
                "table": shown.table.to_dict(), "extra": [t.to_dict() for t in shown.extra],
                "notes": list(shown.notes)}
        if derivation is not None:
            data["derivation"] = derivation.to_dict()
        sys.stdout.write(json_module.dumps(data, ensure_ascii=False) + "\n")
        return
    plain = bool(os.environ.get("NO_COLOR")) or not console.is_terminal
    def show(table) -> None:
        if plain:
            console.print("\n".join(table.plain_lines()), markup=False)
        else:
            console.print(table)
    console.print(f"{loaded.summary.get('label') or loaded.name} · {shown.title}", markup=False)
    if derivation is not None:
        console.print(derivation.to_plain() if plain else derivation)
        return
    show(shown.table)
    for table in shown.extra:
        console.print()
        show(table)
    for note in shown.notes:
        console.print(note, markup=False)
    if shown.derivations and shown.derivations[0] is not None:
        console.print(f"--row N works row N through the calculator; --update K another update "
                      f"(probes: {updates[0]:,} … {updates[-1]:,}, {len(updates)} in all)",
                      markup=False)


def _render_episode(loaded, console, fps: float = 30.0, which: str = "final") -> None:
    """One episode drawn frame by frame: the env's own terminal ('ansi') rendering if it has one,
    else its rgb_array frames as half-block characters."""
    import time

    import gymnasium as gym
    import numpy as np

    from algorithms.common.envs import make_env
    from algorithms.common.evaluation import EVAL_SEED_OFFSET
    from tutor.render.summary import half_blocks

    probe = make_env(loaded.env_id)
    modes = probe.metadata.get("render_modes", [])
    probe.close()
    mode = "ansi" if "ansi" in modes else ("rgb_array" if "rgb_array" in modes else None)
    if mode is None:
        raise InputError("--render", f"{loaded.env_id} has neither 'ansi' nor 'rgb_array' rendering")
    try:
        env = make_env(loaded.env_id, render_mode=mode)
        policy = loaded.policy(which)
        env.reset(seed=loaded.config.seed + EVAL_SEED_OFFSET)
        frame = env.render()
    except (ImportError, gym.error.DependencyNotInstalled) as exc:
        raise InputError("--render", f"{loaded.env_id} cannot render here ({exc})") from None
    from algorithms.common.episodes import play_episode

    def draw(t: int, total: float) -> None:
        text = frame if mode == "ansi" else half_blocks(np.asarray(frame))
        console.clear()
        console.print(text, highlight=False, markup=False)
        console.print(f"t={t}  return {total:.1f}")

    draw(0, 0.0)
    for step in play_episode(env, policy, loaded.config.seed + EVAL_SEED_OFFSET):
        frame = env.render()
        if fps > 0:
            time.sleep(1 / fps)
        draw(step.t, step.episode_return)
    env.close()
