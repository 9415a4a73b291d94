"""`tutor train`, `tutor runs`, `tutor eval`, `tutor inspect`: train headless, list runs, replay a
policy, and read an update's probe as the chapter's table.

Only typer and click are imported here; jax, gymnasium and the algorithms load inside the
commands, so `tutor calc ...` (which imports tutor.cli.main) stays fast.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Any

import typer

from tutor.cli.errors import InputError
from tutor.cli.options import ascii_float, ascii_int


def _config_error(exc, steps: int | None = None, seed: int | None = None) -> InputError:
    """A ConfigError as the option the user typed: --steps, --seed, ALGO, or --set KEY."""
    if exc.field == "total_steps" and steps is not None:
        return InputError("--steps", exc.rule)
    if exc.field == "seed" and seed is not None:
        return InputError("--seed", exc.rule)
    if exc.field in ("ALGO", "--set"):
        return InputError(exc.field, exc.rule)
    return InputError(f"--set {exc.field}", exc.rule)


def _run_error(exc) -> InputError:
    """A RunDirError: RUN, --root, --out or --params when it is about one, else the file."""
    if exc.where in ("RUN", "--root", "--out", "--params"):
        return InputError(exc.where, exc.problem)
    return InputError("RUN", str(exc))


def _why_not(root: Path, exc: OSError) -> str:
    """Why a run directory cannot be made under ``root``, in words."""
    if root.exists() and not root.is_dir():
        return "it is a file, not a directory"
    return exc.strerror or str(exc)


def _root_option(value: str | None) -> Path | None:
    """``--root`` as a path; ``--root ''`` (which a Path option reads as the working directory)
    is refused, as ``--out ''`` is."""
    if value is None:
        return None
    if not value.strip():
        raise InputError("--root", "is empty; give a directory")
    return Path(value).expanduser()


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.{digits}g}" if abs(value) < 1e4 else f"{value:,.0f}"
    return str(value)


def _summary_table(summary: dict[str, Any]):
    from rich.table import Table

    title = f"{summary.get('label') or summary.get('algo')} on {summary.get('env_id')}"
    table = Table(title=title, show_header=False)
    table.add_column("", style="bold")
    table.add_column("")
    ev = summary.get("eval") if isinstance(summary.get("eval"), dict) else {}
    best = summary.get("best_eval") if isinstance(summary.get("best_eval"), dict) else {}
    rows = [
        ("run", summary.get("run_dir", "")),
        ("status", str(summary.get("status", "")) + (f" ({summary['message']})" if summary.get("message") else "")),
        ("env steps", f"{summary.get('steps', 0):,}"),
        ("updates", summary.get("updates", 0)),
        ("episodes", summary.get("episodes", 0)),
        ("wall time", f"{summary.get('wall_time', 0.0):.1f} s"),
        ("return (last 10 training episodes)", _fmt(summary.get("recent_return"), 4)),
        ("best return (10-episode mean)", _fmt(summary.get("best_recent_return"), 4)),
    ]
    if best:
        rows.append(("best periodic eval (best.npz)",
                     f"{_fmt(best.get('mean_return'), 4)} at step {_fmt(best.get('step'))}"))
    try:
        returns = [float(r) for r in ev.get("returns", [])]
        if returns:
            rows.append((f"eval return ({len(returns)} deterministic episodes)",
                         f"{sum(returns) / len(returns):.1f}  (min {min(returns):.1f}, "
                         f"max {max(returns):.1f})"))
        if "success_rate" in ev:
            rows.append(("eval success rate", f"{float(ev['success_rate']):.0%}"))
    except (TypeError, ValueError):
        rows.append(("eval", "unreadable in summary.json"))
    last = summary.get("last_metrics") if isinstance(summary.get("last_metrics"), dict) else {}
    for key in ("policy_loss", "actor_loss", "value_loss", "critic_loss", "approx_kl", "kl",
                "entropy", "alpha", "clip_fraction", "explained_variance", "backtracks"):
        if key in last:
            rows.append((f"last {key}", _fmt(last[key])))
    for name, value in rows:
        table.add_row(name, str(value))
    return table


def return_curve(run_dir: Path, width: int = 72, height: int = 9):
    """The run's episode returns (and their 10-episode mean) as a small chart Frame."""
    from tutor.render.charts import line_chart
    from tutor.runs.session import RunData

    data = RunData.from_run_dir(run_dir)
    return line_chart([data.returns], width, height, title="episode return", xlabel="env steps",
                      smooth=10, points=True)


def _print_curve(console, run_dir: Path) -> None:
    frame = return_curve(run_dir)
    if os.environ.get("NO_COLOR") or not console.is_terminal:
        console.print(frame.to_plain(), highlight=False, markup=False)
    else:
        console.print(frame.to_rich())


def _print_knobs(algo: str) -> None:
    from algorithms.config import config_class, describe_fields

    for f in describe_fields(config_class(algo)):
        symbol = f" ({f.knob.symbol})" if f.knob.symbol else ""
        rule = "" if f.type_name == "bool" else f"; {f.knob.rule()}"
        chapter = f"; chapter {f.knob.chapter}" if f.knob.chapter is not None else ""
        print(f"{f.name}{symbol} = {f.default_text()}  [{f.type_name}{rule}{chapter}]")
        print(f"    {f.knob.doc}")


def train(
    algo: str = typer.Argument(..., help="reinforce, npg, trpo, ppo, ddpg, td3 or sac."),
    env: str | None = typer.Option(None, "--env", help="A Gymnasium env id (`tutor envs` lists ours; default: the cart-pole the algorithm's actions fit, discrete for reinforce, npg, trpo and ppo, continuous for ddpg, td3 and sac)."),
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
    from mini_envs.catalog import default_env

    try:
        if knobs:
            _print_knobs(algo)
            return
        config_class(algo)  # an unknown ALGO is named before anything else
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
            run_dir = Path(out).expanduser()
            rundir.check_new_run_dir(run_dir)
        else:
            run_dir = rundir.new_run_dir(algo, env)
    except rundir.RunDirError as exc:
        raise InputError("--out", exc.problem if exc.where == "--out" else str(exc)) from None
    except OSError as exc:  # the runs folder cannot be made
        where = "--out" if out is not None else rundir.runs_root_name()
        raise InputError(where, f"cannot make a run directory under {rundir.runs_root()}: "
                         f"{_why_not(rundir.runs_root(), exc)}") from None
    if not headless and sys.stdout.isatty() and sys.stdin.isatty():
        from tutor.runs.worker import RunSpec
        from tutor.tui.app import run_training_app

        run_training_app([RunSpec(algo, env, config, out=str(run_dir))])
        return
    _train_headless(algo, env, config, run_dir, eval_episodes)


def _train_seeds(algo: str, env: str, config: Any, seeds: list[int], headless: bool,
                 eval_episodes: int) -> None:
    """One run per seed, side by side in worker processes (at most one per CPU at a time), with
    a progress bar each; Ctrl-C stops them all after their current updates (a second Ctrl-C
    ends them at once). Then the group's summary: how many seeds reached the goal, and when."""
    import contextlib
    import dataclasses
    import time

    from rich.console import Console
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn

    from algorithms import rundir
    from tutor.runs.session import TrainingSession, parallel_runs, reward_threshold
    from tutor.runs.worker import RunSpec

    root = rundir.runs_root()
    try:
        run_dirs = [rundir.new_run_dir(algo, root=root) for _ in seeds]
    except OSError as exc:
        raise InputError(rundir.runs_root_name(), f"cannot make the run directories under {root}: "
                         f"{_why_not(root, exc)}") from None
    group = f"{run_dirs[0].name}-seeds"
    specs = [RunSpec(algo, env, dataclasses.replace(config, seed=s), out=str(d), group=group,
                     frame_every=0.0 if headless or not sys.stdout.isatty() else 0.5,
                     eval_episodes=eval_episodes)
             for s, d in zip(seeds, run_dirs, strict=True)]
    if not headless and sys.stdout.isatty() and sys.stdin.isatty():
        from tutor.tui.app import run_training_app

        run_training_app(specs)
        return
    console = Console()
    threshold = reward_threshold(env)
    parallel = parallel_runs()
    console.print(f"[bold]{algo}[/] on {env}, seeds {', '.join(map(str, seeds))} → {root} "
                  f"(group {group}); at most {parallel} train at once")
    sessions = [TrainingSession(spec) for spec in specs]
    waiting = list(sessions)
    running: list = []
    progress = Progress(TextColumn("{task.description:<14}"), BarColumn(bar_width=20),
                        TaskProgressColumn(), TextColumn("{task.fields[stats]}"),
                        console=console, refresh_per_second=2)
    tasks = {id(s): progress.add_task(s.data.title, total=config.total_steps, stats="waiting")
             for s in sessions}
    interrupted = 0
    with progress:
        while waiting or running:
            try:
                while waiting and len(running) < parallel and not interrupted:
                    session = waiting.pop(0)
                    session.start()
                    running.append(session)
                for session in list(running):
                    session.poll()
                    d = session.data
                    recent = d.recent_return()
                    stats = d.status if recent is None else f"{d.status}  return {recent:.1f}"
                    if d.goal_step is not None:
                        stats += f"  goal at {d.goal_step:,}"
                    progress.update(tasks[id(session)], completed=min(d.steps, config.total_steps),
                                    stats=stats)
                    if not session.running:
                        running.remove(session)
                if interrupted and not running:
                    break
                time.sleep(0.3)
            except KeyboardInterrupt:
                interrupted += 1
                if interrupted == 1:
                    console.print("[yellow]stopping every seed after its current update "
                                  "(Ctrl-C again ends them now)[/]")
                    waiting.clear()
                    for session in running:
                        session.stop()
                else:
                    for session in running:
                        session.kill()
                    running.clear()
    started = [Path(s.run_dir) for s in sessions if s.process is not None]
    for session in sessions:
        if session.process is None:  # a seed Ctrl-C kept from starting leaves nothing behind
            with contextlib.suppress(OSError):
                Path(session.run_dir).rmdir()
    summary = rundir.write_group_summary(root, group, started, threshold)
    from rich.table import Table

    table = Table("run", "label", "status", "final eval", "goal reached at", title_justify="left")
    for run in summary["runs"]:
        table.add_row(run["run"], str(run["label"]), str(run["status"]),
                      "-" if run["eval"] is None else f"{run['eval']:.1f}",
                      "-" if run["goal_step"] is None else f"{run['goal_step']:,} steps")
    console.print(table)
    if threshold is not None:
        median = summary["median_goal_step"]
        when = f"; the median seed at {median:,} steps" if median is not None else ""
        console.print(f"[bold]{summary['reached']} of {summary['of']} seeds reached "
                      f"{threshold:g}{when}[/] (summary: {root / (group + '.group.json')})")
    if interrupted > 1:
        raise typer.Exit(130)


def _train_headless(algo: str, env: str, config: Any, run_dir: Path, eval_episodes: int) -> None:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

    from algorithms import trainer

    console = Console(stderr=False)
    console.print(f"[bold]{algo}[/] on {env} → {run_dir}   (R: mean return of the last 10 "
                  "episodes, len: their length, Lπ/LV: policy/value loss, st/s: env steps per second)")
    progress = Progress(
        BarColumn(bar_width=16),
        TaskProgressColumn(),
        TextColumn("{task.completed:,.0f} st"),
        TextColumn("{task.fields[stats]}"),
        TimeElapsedColumn(),
        console=console,
        transient=False,
        refresh_per_second=4,
    )
    task = progress.add_task("train", total=config.total_steps, stats="compiling...")
    last_wall = [0.0, 0]

    def on_event(event, state) -> None:
        if event.kind == "finished":
            progress.update(task, total=max(state.steps, 1), completed=state.steps)
            return
        if event.kind != "update":
            return
        rate = (state.steps - last_wall[1]) / max(event.wall_time - last_wall[0], 1e-9)
        last_wall[0], last_wall[1] = event.wall_time, state.steps
        m = event.metrics
        kl = m.get("approx_kl", m.get("kl"))
        loss = m.get("policy_loss", m.get("actor_loss"))
        value_loss = m.get("value_loss", m.get("critic_loss"))
        stats = (
            f"R {_fmt(state.recent_return, 4)} len {_fmt(state.recent_length, 4)} "
            f"KL {_fmt(kl, 2)} Lπ {_fmt(loss, 2)} LV {_fmt(value_loss, 2)} "
            f"{rate:,.0f} st/s"
        )
        progress.update(task, completed=min(state.steps, config.total_steps), stats=stats)

    try:
        with progress:
            state = trainer.train_run(algo, env, config, run_dir, on_event=on_event,
                                      eval_episodes=eval_episodes)
    except trainer.TrainingFailed as exc:
        sys.stderr.write(f"tutor: error: {exc} (the run directory {run_dir} keeps what was "
                         "written)\n")
        raise typer.Exit(1) from None
    console.print(_summary_table(vars(state)))
    _print_curve(console, run_dir)
    if state.status == "nan":
        console.print(f"[bold red]stopped:[/] {state.message}")
        raise typer.Exit(1)
    if state.status == "stopped":
        console.print("[yellow]stopped by Ctrl-C after the current update; everything so far is saved[/]")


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
            _fmt(s.get("recent_return"), 4),
            _fmt(ev.get("mean_return"), 4) if isinstance(ev, dict) else "-",
        )
    console.print(table)
    for s in listed:
        if s.get("status") == "broken":
            console.print(f"broken: {s['message']}", highlight=False, markup=False)


@runs_app.command("show")
def runs_show(ctx: typer.Context, run: str = typer.Argument(..., help="A run name (or unique prefix) or directory.")) -> None:
    """Print a run's summary and its return curve."""
    from rich.console import Console

    from algorithms import rundir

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
    console.print(_summary_table(summary))
    _print_curve(console, loaded.run_dir)


def _finite_fps(value: float) -> float:
    if not math.isfinite(value) or value < 0:
        raise InputError("--fps", f"must be a finite number ≥ 0 (got {value})")
    return value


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
    best = loaded.summary.get("best_eval") if which == "best" else None
    source = (f"best.npz, from the evaluation at step {best['step']:,}" if isinstance(best, dict)
              and isinstance(best.get("step"), int) else f"{which} parameters")
    returns = ", ".join(f"{r:.1f}" for r in result["returns"])
    console.print(f"{loaded.algo} on {loaded.env_id}, playing the {source}", soft_wrap=True)
    console.print(f"mean return {result['mean_return']:.2f} over {episodes} episodes  [{returns}]",
                  soft_wrap=True)
    if "success_rate" in result:
        console.print(f"success rate {result['success_rate']:.0%}")


def inspect(
    run: str = typer.Argument(..., help="A run name (or unique prefix or label) or directory."),
    update: int | None = typer.Option(None, "--update", click_type=ascii_int(), help="The probe of this update (default: the latest; `--update 0` lists them)."),
    row: int | None = typer.Option(None, "--row", click_type=ascii_int(), help="Work this row's sample through the calculator, line by line (1 is the first row)."),
    as_json: bool = typer.Option(False, "--json", help="The probe, its table and the row derivations as JSON."),
    root: str | None = typer.Option(None, "--root", callback=_root_option, help="Where runs live (default: the user data dir)."),
) -> None:
    """The chapter's table filled with one update's own samples (its probe), worked by the
    calculators; works on a finished run and on one still training."""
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

    probe = make_env(loaded.env_id)
    modes = probe.metadata.get("render_modes", [])
    probe.close()
    mode = "ansi" if "ansi" in modes else ("rgb_array" if "rgb_array" in modes else None)
    if mode is None:
        raise InputError("--render", f"{loaded.env_id} has neither 'ansi' nor 'rgb_array' rendering")
    try:
        env = make_env(loaded.env_id, render_mode=mode)
        policy = loaded.policy(which)
        obs, _ = env.reset(seed=loaded.config.seed + EVAL_SEED_OFFSET)
        frame = env.render()
    except (ImportError, gym.error.DependencyNotInstalled) as exc:
        raise InputError("--render", f"{loaded.env_id} cannot render here ({exc})") from None
    total, done, t = 0.0, False, 0
    while not done:
        text = frame if mode == "ansi" else _half_blocks(np.asarray(frame))
        console.clear()
        console.print(text, highlight=False, markup=False)
        console.print(f"t={t}  return {total:.1f}")
        action = policy(np.asarray(obs, np.float32).reshape(-1))
        obs, reward, terminated, truncated, _ = env.step(action)
        total += float(reward)
        done = terminated or truncated
        t += 1
        frame = env.render()
        if fps > 0:
            time.sleep(1 / fps)
    env.close()


def _half_blocks(rgb, width: int = 80):
    """An RGB frame as rows of '▀' with foreground = upper pixel, background = lower pixel."""
    from rich.text import Text

    h, w, _ = rgb.shape
    step = max(1, w // width)
    small = rgb[::step, ::step]
    if small.shape[0] % 2:
        small = small[:-1]
    text = Text()
    for y in range(0, small.shape[0], 2):
        for x in range(small.shape[1]):
            top, bottom = small[y, x], small[y + 1, x]
            text.append("▀", style=f"rgb({top[0]},{top[1]},{top[2]}) on rgb({bottom[0]},{bottom[1]},{bottom[2]})")
        text.append("\n")
    return text


def register(app: typer.Typer) -> None:
    """Add `train`, `runs` (with `runs show`), `eval` and `inspect` to the root app."""
    app.command("train")(train)
    app.add_typer(runs_app, name="runs")
    app.command("eval")(evaluate)
    app.command("inspect")(inspect)
