"""Seeds side by side: `tutor train ALGO --seeds 0-2` trains one run per seed in parallel, writes
one group summary, stops every seed cleanly on Ctrl-C, and the TUI draws their spread."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from algorithms import rundir

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("text, seeds", [("0-2", [0, 1, 2]), ("0,2,5", [0, 2, 5]),
                                         ("1-2,7", [1, 2, 7]), ("4", [4])])
def test_seed_lists(text, seeds):
    assert rundir.parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["-1", "2-1", "0-99", "a", "1,1", "", "１", "0-"])
def test_bad_seed_lists_name_the_option(text):
    with pytest.raises(rundir.RunDirError) as err:
        rundir.parse_seeds(text)
    assert err.value.where == "--seeds"


def test_ctrl_c_stops_every_seed_cleanly_and_one_summary_says_how_they_did(tmp_path):
    root = tmp_path / "runs"
    env = dict(os.environ, RL_TUTOR_RUNS=str(root), PYTHONPATH=str(REPO), RL_TUTOR_PARALLEL="2")
    proc = subprocess.Popen(
        [sys.executable, "-m", "tutor", "train", "ppo", "--seeds", "0-1", "--steps", "2000000",
         "--headless"], env=env, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        start_new_session=True)
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline:
            runs = [p for p in root.glob("ppo-*") if (p / "metrics.jsonl").exists()]
            if len(runs) == 2 and all('"kind": "update"' in (p / "metrics.jsonl").read_text()
                                      for p in runs):
                break
            time.sleep(0.5)
        else:
            pytest.fail("two seeds did not all update within 180 s")
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C at the terminal reaches the whole group
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 0, err.decode()
    runs = sorted(p for p in root.iterdir() if p.is_dir())
    assert len(runs) == 2
    for run in runs:
        summary = rundir.read_summary(run)
        assert summary["status"] == "stopped" and summary["steps"] < 2_000_000
        assert (run / "params.npz").exists()
        assert summary["group"] and summary["label"].startswith("ppo s")
    (group_file,) = root.glob("*.group.json")
    group = json.loads(group_file.read_text())
    assert group["of"] == 2 and [r["run"] for r in group["runs"]] == [r.name for r in runs]
    assert b"seeds reached 475" in out


async def test_a_seed_group_opens_as_its_spread(tmp_path):
    import shutil

    from tutor.tui.app import TutorApp

    recorded = Path(__file__).parent / "data" / "recorded_ppo"
    dirs = []
    for seed in range(3):
        run = tmp_path / f"ppo-s{seed}"
        shutil.copytree(recorded, run)
        summary = json.loads((run / "summary.json").read_text())
        summary.update(group="ppo-group", label=f"ppo s{seed}")
        (run / "summary.json").write_text(json.dumps(summary))
        dirs.append(run)
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_recorded(dirs)
        await pilot.pause()
        screen = app.screen
        assert screen.view == "seeds"
        legend = screen._return_chart(78, 12).to_plain().splitlines()[0]
        assert "median of 3" in legend and "middle half" in legend and "min–max" in legend
        assert "3 seeds" in str(screen.status_text())
        await pilot.press("s")  # each seed's own line on demand
        assert screen.show_seed_lines
