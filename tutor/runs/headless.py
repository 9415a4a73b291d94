"""Training without the TUI: one run in this process with a progress bar, or several runs side by
side through the run queue with a bar each (`tutor train --headless`, `tutor train --seeds`,
`tutor lab train --headless`). Ctrl-C stops after the current update and keeps what was written;
a second Ctrl-C ends the runs at once.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tutor.runs.queue import RunQueue
from tutor.runs.session import TrainingSession
from tutor.runs.spec import RunSpec

#: Seconds between looks at the runs while they train.
TICK_SECONDS = 0.3


def follow(queue: RunQueue, sessions: list[TrainingSession],
           on_tick: Callable[[], None] = lambda: None,
           on_interrupt: Callable[[int], None] = lambda n: None) -> int:
    """Tend ``queue`` until every one of ``sessions`` has ended, calling ``on_tick`` after each
    look. The first Ctrl-C keeps the waiting runs from starting and stops the running ones after
    their current update; a second ends them at once. Returns how many Ctrl-Cs there were."""
    interrupted = 0
    while any(s.running for s in sessions):
        try:
            queue.tend()
            on_tick()
            time.sleep(TICK_SECONDS)
        except KeyboardInterrupt:
            interrupted += 1
            on_interrupt(interrupted)
            if interrupted == 1:
                queue.drop_waiting()
                queue.stop(sessions)
            else:
                queue.kill(sessions)
    on_tick()
    return interrupted


def train_group(specs: list[RunSpec], root: Path, group: str, console=None) -> int:
    """The seeds of one group side by side (at most one process per CPU), a progress bar each,
    then the group's summary: how many seeds reached the env's goal, and when. Returns the exit
    code (130 after a second Ctrl-C)."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn
    from rich.table import Table

    from algorithms import rundir

    console = console or Console()
    queue = RunQueue()
    total = specs[0].config.total_steps
    console.print(f"[bold]{specs[0].algo}[/] on {specs[0].env_id}, seeds "
                  f"{', '.join(str(s.config.seed) for s in specs)} → {root} (group {group}); "
                  f"at most {queue.parallel} train at once")
    sessions = queue.submit(specs)
    progress = Progress(TextColumn("{task.description:<14}"), BarColumn(bar_width=20),
                        TaskProgressColumn(), TextColumn("{task.fields[stats]}"),
                        console=console, refresh_per_second=2)
    tasks = {id(s): progress.add_task(s.data.title, total=total, stats="waiting")
             for s in sessions}

    def on_tick() -> None:
        for session in sessions:
            d = session.data
            stats = d.status if d.recent_return is None else \
                f"{d.status}  return {d.recent_return:.1f}"
            if d.goal_step is not None:
                stats += f"  goal at {d.goal_step:,}"
            progress.update(tasks[id(session)], completed=min(d.steps, total), stats=stats)

    def on_interrupt(count: int) -> None:
        if count == 1:
            console.print("[yellow]stopping every seed after its current update "
                          "(Ctrl-C again ends them now)[/]")

    with progress:
        interrupted = follow(queue, sessions, on_tick, on_interrupt)
    started = [s.run_dir for s in sessions if s.process is not None]
    goal = sessions[0].data.goal
    summary = rundir.write_group_summary(root, group, started, goal)
    table = Table(title_justify="left")
    table.add_column("run", no_wrap=True)  # the name `tutor runs show` takes: never cut
    for name in ("label", "status", "final eval", "goal reached at"):
        table.add_column(name)
    by_success = goal is not None and goal.metric == "success"  # the reacher: its rate, not return
    for run in summary["runs"]:
        final = (f"{run['success']:.0%}" if by_success and run.get("success") is not None
                 else "-" if run["eval"] is None else f"{run['eval']:.1f}")
        table.add_row(run["run"], str(run["label"]), str(run["status"]), final,
                      "-" if run["goal_step"] is None else f"{run['goal_step']:,} steps")
    console.print(table)
    if goal is not None:
        median = summary["median_goal_step"]
        when = f"; the median seed at {median:,} steps" if median is not None else ""
        console.print(f"[bold]{summary['reached']} of {summary['of']} seeds reached "
                      f"{goal.short()}{when}[/] (summary: {root / (group + '.group.json')})")
    return 130 if interrupted > 1 else 0


def train_one(spec: RunSpec, console=None) -> int:
    """One run in this process (no worker), with a progress bar; then its summary table and its
    return curve. Returns the exit code: 0, or 1 when the run failed or hit a NaN."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

    from algorithms import rundir, trainer
    from algorithms.metrics import first_of_kind
    from tutor.render.summary import fmt_value, print_frame, return_curve, summary_table

    console = console or Console()
    run_dir, total = Path(spec.out), spec.config.total_steps
    console.print(f"[bold]{spec.algo}[/] on {spec.env_id} → {run_dir}   (R: mean return of the "
                  "last 10 episodes, len: their length, Lπ/LV: policy/value loss, st/s: env "
                  "steps per second)")
    progress = Progress(BarColumn(bar_width=16), TaskProgressColumn(),
                        TextColumn("{task.completed:,.0f} st"), TextColumn("{task.fields[stats]}"),
                        TimeElapsedColumn(), console=console, transient=False,
                        refresh_per_second=4)
    task = progress.add_task("train", total=total, stats="compiling...")
    last_wall = [0.0, 0]

    def value_of(metrics: dict, kind: str) -> Any:
        found = first_of_kind(metrics, kind)
        return None if found is None else found[1]

    def on_event(event, state) -> None:
        if event.kind == "finished":
            progress.update(task, total=max(state.steps, 1), completed=state.steps)
            return
        if event.kind != "update":
            return
        rate = (state.steps - last_wall[1]) / max(event.wall_time - last_wall[0], 1e-9)
        last_wall[0], last_wall[1] = event.wall_time, state.steps
        m = event.metrics
        stats = (f"R {fmt_value(state.recent_return, 4)} len {fmt_value(state.recent_length, 4)} "
                 f"KL {fmt_value(value_of(m, 'KL'), 2)} Lπ {fmt_value(value_of(m, 'policy loss'), 2)} "
                 f"LV {fmt_value(value_of(m, 'value loss'), 2)} {rate:,.0f} st/s")
        progress.update(task, completed=min(state.steps, total), stats=stats)

    try:
        with progress:
            state = trainer.train_run(spec.algo, spec.env_id, spec.config, run_dir,
                                      on_event=on_event, eval_episodes=spec.eval_episodes,
                                      label=spec.label)
    except trainer.TrainingFailed as exc:
        sys.stderr.write(f"tutor: error: {exc} (the run directory {run_dir} keeps what was "
                         "written)\n")
        return 1
    console.print(summary_table(vars(state)))
    print_frame(console, return_curve(rundir.read_history(run_dir).returns))
    if state.status == "nan":
        console.print(f"[bold red]stopped:[/] {state.message}")
        return 1
    if state.status == "stopped":
        console.print("[yellow]stopped by Ctrl-C after the current update; everything so far is "
                      "saved[/]")
    return 0
