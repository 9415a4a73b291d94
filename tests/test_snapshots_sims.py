"""Snapshots of each simulation at 80x24 (pytest-textual-snapshot); refresh with --snapshot-update."""

import pytest
from snapshot_apps.sim_app import SimHost

from tutor.tui.widgets.registry import SIMULATIONS

#: A few keys per simulation so the snapshot shows a moved state, not only the start.
PRESSES = {
    "cliff": ["right", "right"],
    "fisher-ellipse": ["right"],
    "trust-region": ["s", "s", "s", "b"],
    "gae-lambda": ["right"],
    "ratio": ["x"],
    "clip-curve": ["a"],
    "action-gradient": ["s"],
    "temperature": ["left"],
    "map": ["down", "enter"],
}


@pytest.mark.parametrize("slug", sorted(SIMULATIONS))
def test_sim_snapshot(slug, snap_compare, monkeypatch):
    monkeypatch.delenv("TUTOR_ASCII", raising=False)
    assert snap_compare(SimHost("sim", slug), terminal_size=(80, 24), press=PRESSES[slug])


def test_sim_snapshot_ascii(snap_compare, monkeypatch):
    monkeypatch.setenv("TUTOR_ASCII", "1")
    assert snap_compare(SimHost("sim", "trust-region"), terminal_size=(80, 24), press=["s", "s"])
