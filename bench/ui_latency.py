"""Key-press-to-repaint latency of the Train screen: idle, while the background compile runs,
while two runs compile, while they train.

Runs the real app headless at 80x24. Each sample sends the key `m` (next metric panel, which
redraws a chart) into the app's event loop and stops the clock at the first frame the app writes
out (``App._display``) after the key's action has run, i.e. the repaint that shows it. Four
phases: idle (a recorded run on screen); warming: the Train form's background compile
(``tutor.runs.warmup``) of a PPO run with an empty JAX cache, until it is done; compiling: two
runs (PPO and SAC) just started with an empty JAX compilation cache, so both import JAX and
compile their updates on the two cores while the keys are pressed, until both have trained an
update; training: both runs training.
Goals: idle and training median under 50 ms; while warming and while compiling, median under
100 ms and 95th percentile under 250 ms.

    python bench/ui_latency.py [--presses 50]
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import tempfile
import time
from pathlib import Path

from mini_envs.catalog import CARTPOLE, CARTPOLE_CONTINUOUS

RECORDED = Path(__file__).resolve().parent.parent / "tests" / "data" / "recorded_ppo"


async def presses(pilot, n: int, gap: float = 0.1) -> list[float]:
    app = pilot.app
    painted = asyncio.Event()
    state = {"want": None}
    display = app._display

    def timed_display(screen, renderable):
        display(screen, renderable)
        if state["want"] is not None and getattr(app.screen, "panel_index", None) == state["want"]:
            state["want"] = None
            painted.set()

    app._display = timed_display
    out = []
    try:
        for _ in range(n):
            painted.clear()
            state["want"] = app.screen.panel_index + 1
            start = time.perf_counter()
            app.simulate_key("m")
            await asyncio.wait_for(painted.wait(), timeout=10)
            out.append(time.perf_counter() - start)
            await asyncio.sleep(gap)
    finally:
        app._display = display
    return out


async def presses_until(pilot, done, limit: int) -> list[float]:
    out: list[float] = []
    while not done() and len(out) < limit:
        out += await presses(pilot, 1, gap=0.05)
    return out


async def run(n: int) -> tuple[list[float], list[float], list[float], dict]:
    from algorithms.config import parse_config
    from algorithms.rundir import new_run_dir
    from tutor.runs.spec import RunSpec
    from tutor.tui.app import TutorApp

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "runs"
        os.environ["RL_TUTOR_RUNS"] = str(root)
        os.environ["RL_TUTOR_JAX_CACHE"] = str(Path(tmp) / "jax-cache")  # empty: a real compile
        app = TutorApp(progress_path=Path(tmp) / "progress.json")
        async with app.run_test(size=(80, 24)) as pilot:
            app.open_recorded([RECORDED])
            await pilot.pause()
            idle = await presses(pilot, n)
            from tutor.runs.warmup import default_spec, spec_key

            warm = default_spec()
            app.warmer.want(warm)  # as the Train form asks for the run it shows
            started = time.monotonic()
            warming = await presses_until(
                pilot, lambda: spec_key(warm) in app.warmer.done, limit=2000)
            warm_seconds = time.monotonic() - started
            specs = [RunSpec("ppo", CARTPOLE, parse_config("ppo", steps=2_000_000),
                             out=str(new_run_dir("ppo", root=root))),
                     RunSpec("sac", CARTPOLE_CONTINUOUS,
                             parse_config("sac", steps=200_000), out=str(new_run_dir("sac", root=root)))]
            sessions = app.start_training(specs)
            await pilot.pause()
            started = time.monotonic()
            compiling = await presses_until(
                pilot, lambda: all(s.data.updates >= 1 for s in sessions), limit=2000)
            info = {"compile_seconds": time.monotonic() - started, "warm_seconds": warm_seconds,
                    "warming": warming}
            start = time.monotonic()
            while any(s.data.updates < 3 for s in sessions) and time.monotonic() - start < 300:
                await pilot.pause(0.2)
            busy = await presses(pilot, n)
            info.update(steps=[s.data.steps for s in sessions],
                        steps_per_second=[s.data.steps_per_second() for s in sessions])
            for session in sessions:
                session.stop()
            while any(s.running for s in sessions) and time.monotonic() - start < 400:
                await pilot.pause(0.3)
    return idle, compiling, busy, info


def p95(xs: list[float]) -> float:
    return sorted(xs)[min(len(xs) - 1, round(0.95 * (len(xs) - 1)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presses", type=int, default=50)
    args = parser.parse_args()
    idle, compiling, busy, info = asyncio.run(run(args.presses))
    warming = info["warming"]
    print(f"presses: {args.presses} idle, {len(warming)} while the background compile ran "
          f"({info['warm_seconds']:.1f} s), {len(compiling)} while compiling "
          f"({info['compile_seconds']:.1f} s until both runs had updated), {args.presses} training")
    for name, xs in (("idle", idle), ("warming", warming), ("compiling", compiling),
                     ("training", busy)):
        print(f"{name:<10} median {statistics.median(xs) * 1000:6.1f} ms   p95 "
              f"{p95(xs) * 1000:6.1f} ms   worst {max(xs) * 1000:6.1f} ms")
    rates = ", ".join(f"{r:,.0f}" for r in info["steps_per_second"])
    print(f"(PPO and SAC at {rates} steps/s while training)")
    for name, xs in (("the background compile", warming), ("compiling", compiling)):
        ok = statistics.median(xs) < 0.1 and p95(xs) < 0.25
        print(f"goal while {name}: median < 100 ms and p95 < 250 ms: "
              f"{'met' if ok else 'NOT met'}")
    ok = statistics.median(idle) < 0.05 and statistics.median(busy) < 0.05
    print(f"goal idle and training: median < 50 ms: {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
