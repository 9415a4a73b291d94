"""A debug lab on the lab screen at 80x24: the symptom leads in, "fix the bug" is the task, the
planted bug fails its check, and the line fixed by typing passes it (the step's cases, then
its short training run: the slowest lab test, some seconds)."""

import time

import pytest

from tutor.labs import files
from tutor.labs.catalog import lab
from tutor.tui.app import TutorApp
from tutor.tui.screens.lab import LabScreen

SIZE = (80, 24)
PLANTED = '    dones = batch["dones"].at[-1].set(1.0)'
FIXED = '    dones = batch["dones"]'


@pytest.fixture
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_LABS", str(tmp_path / "labs"))
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    # the step's file imports jax and the library at its top level, which the sandbox times
    # with the per-call limit (3 s): on two busy cores that can run out before any case
    monkeypatch.setenv("RL_TUTOR_LAB_LIMIT", "30")
    monkeypatch.delenv("VISUAL", raising=False)
    monkeypatch.delenv("EDITOR", raising=False)
    return tmp_path


async def check(pilot, screen: LabScreen, timeout: float = 240.0) -> str:
    await pilot.press("f5")
    start = time.monotonic()
    await pilot.pause(0.1)
    while screen.checking and time.monotonic() - start < timeout:
        await pilot.pause(0.2)
    assert not screen.checking
    return screen.status


async def test_a_debug_lab_from_its_symptom_to_the_fixed_line(home):
    debug = lab("debug-gae")
    assert debug.kind == "debug" and PLANTED in debug.template()
    app = TutorApp(progress_path=home / "progress.json", start_lab="debug-gae")
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        await pilot.pause()
        assert screen.status == "Fix the bug. F5 checks."
        assert screen.panel_text().startswith(f"The symptom: {debug.summary}")
        assert "one line is wrong" in screen.panel_text()
        assert str(screen.query_one("#title-bar").render()).startswith(
            f" debug-gae · {debug.title} (ch. 4)")

        status = await check(pilot, screen)  # the file as handed over: the planted bug
        assert status.startswith("✗ 0 of 3 checks pass")
        assert "still the symptom the lab describes; F6 walks toward the line" in screen.panel_text()
        assert debug.mistakes["planted"] not in screen.panel_text()  # found, not told

        # the hints, as `tutor lab hint` gives them: the words, then a case the calculator works
        await pilot.press("f6", "f6", "f6")
        assert screen.panel_text().startswith(f"Hint 1 of 3: {debug.hints[0]}")
        assert "Hint 3 of 3: one case worked by the calculator" in screen.panel_text()

        # the learner finds the line and retypes it
        row = screen.editor.text.splitlines().index(PLANTED)
        screen.editor.cursor_location = (row, len(FIXED))
        await pilot.press("shift+end", "delete")
        assert screen.editor.text.splitlines()[row] == FIXED
        status = await check(pilot, screen)
        assert status.startswith("✓ the bug is fixed: all 3 checks pass"), screen.panel_text()
        assert app.progress.code_labs["debug-gae"].solved
        assert files.path_of(debug).read_text().splitlines()[row] == FIXED
