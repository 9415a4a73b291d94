"""Start-up cost of `tutor calc clip --r 1.5 --adv 2` against the bare import of typer and rich.

Both are timed as new processes, interleaved, in the same run; the figure that matters is the ratio
of medians (goal ≤ 1.3: the calculator adds under 30% to the cost of its two libraries).

    python bench/calc_startup.py [--runs 30]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time


def timed(cmd: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30)
    args = parser.parse_args()
    tutor = shutil.which("tutor")
    calc_cmd = ([tutor] if tutor else [sys.executable, "-m", "tutor"]) + [
        "calc", "clip", "--r", "1.5", "--adv", "2"]
    base_cmd = [sys.executable, "-c", "import typer, rich.console"]
    for _ in range(3):  # warm the file cache
        timed(calc_cmd)
        timed(base_cmd)
    calc_times, base_times = [], []
    for _ in range(args.runs):
        calc_times.append(timed(calc_cmd))
        base_times.append(timed(base_cmd))
    calc_med, base_med = statistics.median(calc_times), statistics.median(base_times)
    ratio = calc_med / base_med
    print(f"runs: {args.runs} each, interleaved")
    print(f"baseline  python -c 'import typer, rich.console': median {base_med * 1000:.1f} ms")
    print(f"calc      {' '.join(calc_cmd[-6:])}: median {calc_med * 1000:.1f} ms")
    print(f"ratio     {ratio:.2f}  (goal ≤ 1.30: {'met' if ratio <= 1.3 else 'NOT met'})")


if __name__ == "__main__":
    main()
