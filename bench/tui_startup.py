"""Time from process start to the tutor's first painted screen, against `python -c "import textual"`.

Each sample is a new process given its start time (wall clock) in T0. The tutor child runs the
real app headless at 80x24 and reports from Textual's Ready event ("the DOM is ready and the first
frame has been displayed"); the baseline child reports right after `import textual`. Both figures
include interpreter start-up; neither includes shutdown. Goal: ratio < 2.

    python bench/tui_startup.py [--runs 15]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

TUTOR = """
import os, sys, time
from pathlib import Path
from tutor.tui.app import TutorApp

class Probe(TutorApp):
    def on_ready(self) -> None:
        sys.__stdout__.write(f"{time.time() - float(os.environ['T0'])}\\n")
        self.exit()

Probe(progress_path=Path(sys.argv[1])).run(headless=True, size=(80, 24))
"""
IMPORT = "import os, time; import {module}; print(time.time() - float(os.environ['T0']))"
# The floor: a minimal Textual app (a line, a 10-row list, a footer) to its first painted frame.
MINIMAL = """
import os, sys, time
from textual.app import App
from textual.widgets import Footer, OptionList, Static

class Minimal(App):
    def compose(self):
        yield Static("rl-tutor")
        yield OptionList(*[f"row {i}" for i in range(10)])
        yield Footer()

    def on_ready(self) -> None:
        sys.__stdout__.write(f"{time.time() - float(os.environ['T0'])}\\n")
        self.exit()

Minimal().run(headless=True, size=(80, 24))
"""


def sample(cmd: list[str]) -> float:
    env = {**os.environ, "T0": repr(time.time())}
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout
    return float(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cmds = {
            "tutor": [sys.executable, "-c", TUTOR, os.path.join(tmp, "progress.json")],
            "textual": [sys.executable, "-c", IMPORT.format(module="textual")],
            "textual.app": [sys.executable, "-c", IMPORT.format(module="textual.app")],
            "minimal": [sys.executable, "-c", MINIMAL],
        }
        for cmd in cmds.values():
            sample(cmd)
        times: dict[str, list[float]] = {name: [] for name in cmds}
        for _ in range(args.runs):
            for name, cmd in cmds.items():
                times[name].append(sample(cmd))
    med = {name: statistics.median(values) for name, values in times.items()}
    ratio = med["tutor"] / med["textual"]
    print(f"runs: {args.runs} each, interleaved")
    print(f"baseline  python -c 'import textual':      median {med['textual'] * 1000:.0f} ms")
    print(f"(info)    python -c 'import textual.app':  median {med['textual.app'] * 1000:.0f} ms")
    print(f"(info)    a minimal Textual app's first frame: median {med['minimal'] * 1000:.0f} ms "
          f"({med['minimal'] / med['textual']:.2f}x 'import textual')")
    print(f"tutor     first screen painted (headless 80x24): median {med['tutor'] * 1000:.0f} ms")
    print(f"ratio     {ratio:.2f} against 'import textual' (goal < 2.0: "
          f"{'met' if ratio < 2 else 'NOT met'}); {med['tutor'] / med['textual.app']:.2f} against "
          "'import textual.app'")


if __name__ == "__main__":
    main()
