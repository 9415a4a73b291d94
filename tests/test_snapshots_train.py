"""Snapshots of the Train screen at 80x24, drawn from recorded metric events (no live run)."""

from pathlib import Path

import pytest

from tutor.tui.app import TutorApp

RECORDED = Path(__file__).parent / "data" / "recorded_ppo"
SIZE = (80, 24)


@pytest.fixture
def app(tmp_path):
    return TutorApp(progress_path=tmp_path / "progress.json")


def open_runs(*paths):
    async def run_before(pilot):
        pilot.app.open_recorded(list(paths))
        await pilot.pause()

    return run_before


def test_train_charts(snap_compare, app):
    assert snap_compare(app, terminal_size=SIZE, run_before=open_runs(RECORDED))


def test_train_next_metric_panel(snap_compare, app):
    assert snap_compare(app, terminal_size=SIZE, run_before=open_runs(RECORDED), press=["m"])


def test_train_compare_two_runs(snap_compare, app):
    assert snap_compare(app, terminal_size=SIZE, run_before=open_runs(RECORDED, RECORDED))


def test_train_form(snap_compare, app):
    assert snap_compare(app, terminal_size=SIZE, press=["t"])
