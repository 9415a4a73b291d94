"""Key-press-to-repaint latency of the Train screen while PPO trains, against the same screen idle.

Runs the real app headless at 80x24. Each sample sends the key `m` (next metric panel, which
redraws a chart) into the app's event loop and stops the clock at the first frame the app writes
out (``App._display``) after the key's action has run, i.e. the repaint that shows it. 50 presses
idle (a recorded run on screen), then 50 while a PPO run trains in its own process.
Goal: median under 50 ms and under 2x the idle median.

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


async def run(n: int) -> tuple[list[float], list[float], dict]:
    from tutor.app import TutorApp
    from tutor.training.worker import RunSpec

    with tempfile.TemporaryDirectory() as tmp:
        os.environ["RL_TUTOR_RUNS"] = str(Path(tmp) / "runs")
        app = TutorApp(progress_path=Path(tmp) / "progress.json")
        async with app.run_test(size=(80, 24)) as pilot:
            app.open_recorded([RECORDED])
            await pilot.pause()
            idle = await presses(pilot, n)
            (session,) = app.start_training([RunSpec("ppo", "mini_envs/CartPole-v0", steps=2_000_000)])
            await pilot.pause()
            start = time.monotonic()
            while session.data.updates < 3 and time.monotonic() - start < 300:
                await pilot.pause(0.2)
            busy = await presses(pilot, n)
            info = {"updates": session.data.updates, "steps": session.data.steps,
                    "steps_per_second": session.data.steps_per_second()}
            session.stop()
    return idle, busy, info


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presses", type=int, default=50)
    args = parser.parse_args()
    idle, busy, info = asyncio.run(run(args.presses))
    idle_med, busy_med = statistics.median(idle), statistics.median(busy)
    print(f"presses: {args.presses} each")
    print(f"idle      median {idle_med * 1000:.1f} ms, worst {max(idle) * 1000:.1f} ms")
    print(f"training  median {busy_med * 1000:.1f} ms, worst {max(busy) * 1000:.1f} ms "
          f"(PPO at {info['steps_per_second']:,.0f} steps/s, {info['steps']:,} steps by the end)")
    ratio = busy_med / idle_med
    ok = busy_med < 0.05 and ratio < 2
    print(f"ratio     {ratio:.2f} (goal: median < 50 ms and < 2x idle: {'met' if ok else 'NOT met'})")


if __name__ == "__main__":
    main()
