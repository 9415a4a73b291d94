"""The code lab screen at 80x24, driven with keys: type, check, hint, $EDITOR (a fake editor
script), re-check when the file changes, each failure mode with the screen still answering,
and the way in from the chapter."""

import importlib.util
import sys
import time

import pytest
from lab_mistakes import WRONG

from tutor.labs import files
from tutor.labs.catalog import lab
from tutor.tui.app import TutorApp
from tutor.tui.screens.chapter import ChapterScreen
from tutor.tui.screens.lab import LabScreen

SIZE = (80, 24)


@pytest.fixture
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_LABS", str(tmp_path / "labs"))
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("RL_TUTOR_LAB_LIMIT", "1")
    monkeypatch.delenv("VISUAL", raising=False)
    monkeypatch.delenv("EDITOR", raising=False)
    return tmp_path


def make(home, name="clip"):
    return TutorApp(progress_path=home / "progress.json", start_lab=name)


async def settle(pilot, screen, timeout=30.0):
    """Wait for the running check (in its worker thread) to end."""
    start = time.monotonic()
    await pilot.pause(0.1)
    while screen.checking and time.monotonic() - start < timeout:
        await pilot.pause(0.1)
    await pilot.pause(0.1)
    assert not screen.checking


async def wait_for(pilot, condition, timeout=15.0):
    start = time.monotonic()
    while not condition() and time.monotonic() - start < timeout:
        await pilot.pause(0.1)
    return condition()


async def test_type_check_and_hint(home):
    app = make(home)
    wrong = lab("clip").solution().replace("xp.minimum(r * A", "xp.maximum(r * A")
    files.write(lab("clip"), wrong)
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        assert isinstance(screen, LabScreen) and screen.editor.has_focus
        if importlib.util.find_spec("tree_sitter_python"):
            assert screen.highlighted  # textual[syntax] installed: Python is highlighted
        await pilot.press("f5")
        await settle(pilot, screen)
        assert screen.status == "✗ 11 of 16 checks pass · F6 hint"
        assert f"hint: {lab('clip').mistakes['max_not_min']}" in screen.panel_text()
        # fix it by typing: over "maximum", write "minimum"
        row = screen.editor.text.splitlines().index("    return xp.maximum(r * A, clipped * A)")
        screen.editor.cursor_location = (row, len("    return xp."))
        await pilot.press(*["delete"] * 7, *"minimum")
        assert "xp.minimum(r * A" in screen.editor.text
        await pilot.press("f5")
        await settle(pilot, screen)
        assert screen.status.startswith("✓ all 16 checks pass, under jax.numpy too: solved")
        assert files.path_of(lab("clip")).read_text() == lab("clip").solution()
        assert app.progress.code_labs["clip"].solved
        await pilot.press("f6")
        assert screen.panel_text().startswith(f"Hint 1 of 3: {lab('clip').hints[0]}")
        await pilot.press("f6")
        assert f"Hint 2 of 3: {lab('clip').hints[1]}" in screen.panel_text()
        assert app.progress.code_labs["clip"].hints == 2
        await pilot.press("f7")
        assert "Press F7 once more" in screen.panel_text()
        await pilot.press("f7")
        assert "xp.clip(r, 1.0 - eps, 1.0 + eps)" in screen.panel_text()


async def test_external_editor_and_recheck_on_change(home, monkeypatch):
    edited = home / "edited.py"
    edited.write_text(WRONG["gae"][0][1])
    fake = home / "fake_editor.py"
    # an "editor" that writes a whole attempt into the file it is given
    fake.write_text("import shutil, sys\nshutil.copyfile(sys.argv[1], sys.argv[2])\n")
    monkeypatch.setenv("EDITOR", f"{sys.executable} {fake} {edited}")
    app = make(home, "gae")
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        await pilot.press("escape")  # out of the editor, so the letter keys work
        assert not screen.editor.has_focus
        await pilot.press("e")
        assert await wait_for(pilot, lambda: screen.editor.text == WRONG["gae"][0][1])
        await settle(pilot, screen)
        assert "leaked across a termination" in screen.panel_text()
        # another program changes the file: the screen loads it and checks again
        files.write(lab("gae"), WRONG["gae"][3][1])
        assert await wait_for(pilot, lambda: screen.editor.text == WRONG["gae"][3][1])
        await settle(pilot, screen)
        assert screen.status.startswith("✗") and "λ is missing from the recursion" in \
            screen.panel_text()


async def test_failure_modes_each_one_message_and_the_screen_answers(home):
    app = make(home, "clip")
    loop = ("def clipped_surrogate(xp, r, A, eps):\n    while True:\n        pass\n\n\n"
            "def zero_gradient(xp, r, A, eps):\n    return A == 0\n")
    files.write(lab("clip"), loop)
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        await pilot.press("f5")
        assert await wait_for(pilot, lambda: screen.checking)  # (the loop runs for 1 s)
        # the loop runs in the sandbox; here keys still work: type at the end of the file
        screen.editor.cursor_location = (screen.editor.document.line_count - 1, 0)
        await pilot.press(*"# still typing")
        assert screen.editor.text.endswith("# still typing")
        await settle(pilot, screen)
        assert ("an endless loop? Stopped after 1 s at line 2 in clipped_surrogate: while True:"
                in screen.panel_text())
        # what was typed reaches the file (saved shortly after the last key)
        assert await wait_for(pilot, lambda: files.path_of(lab("clip")).read_text()
                              == loop + "# still typing")

        screen.editor.load_text("def clipped_surrogate(xp, r, A, eps):\n    return (r * A\n")
        await pilot.press("f5")
        await settle(pilot, screen)
        assert screen.status == "SyntaxError at line 2, column 12: '(' was never closed"
        assert screen.editor.cursor_location == (1, 11)

        screen.editor.load_text("def clipped_surrogate(xp, r, A, eps):\n    return r.nope()\n\n\n"
                                "def zero_gradient(xp, r, A, eps):\n    return A == 0\n")
        await pilot.press("f5")
        await settle(pilot, screen)
        assert ("AttributeError: 'numpy.ndarray' object has no attribute 'nope' at line 2 in "
                "clipped_surrogate: return r.nope()") in screen.panel_text()
        assert "Traceback" not in screen.panel_text()

        # numpy-correct, but a boolean index has no size while jax traces it
        masked = lab("clip").solution().replace(
            "    return xp.minimum(r * A, clipped * A)",
            "    out = r * A\n    out[clipped * A < out] = (clipped * A)[clipped * A < out]\n"
            "    return out")
        screen.editor.load_text(masked)
        await pilot.press("f5")
        await settle(pilot, screen)
        line = masked.splitlines().index("    out[clipped * A < out] = (clipped * A)"
                                         "[clipped * A < out]") + 1
        assert screen.status.startswith(f"✗ numpy passes, jax.numpy fails: line {line}")
        assert "indexing with a boolean array" in screen.status and "xp.where" in screen.status
        assert screen.editor.cursor_location == (line - 1, 0)
        assert files.path_of(lab("clip")).read_text() == masked


async def test_from_the_chapter_and_back_and_train_refused(home):
    app = TutorApp(progress_path=home / "progress.json", start_chapter=5)
    async with app.run_test(size=SIZE) as pilot:
        chapter = app.screen
        assert isinstance(chapter, ChapterScreen)
        app._focus_part(chapter, "code:clip")
        await pilot.press("enter")
        await pilot.pause()
        screen = app.screen
        assert isinstance(screen, LabScreen) and screen.lab.name == "clip"
        await pilot.press("f8")  # the template passes no check: training is refused
        await settle(pilot, screen)
        assert screen.status.startswith("Refused: your code passes none of the 16 checks")
        assert "The report on this screen says why" in screen.status
        assert "tutor lab" not in screen.status  # the screen's own words, not the command line's
        assert app.screen is screen and not app.running_sessions()
        await pilot.press("escape", "escape")
        await pilot.pause()
        assert isinstance(app.screen, ChapterScreen) and app.screen.chapter.id == 5


async def test_f8_with_the_reference_trains_both_runs_and_says_the_curves_match(home, monkeypatch):
    # the reward of a lab: the learner's clip inside a real PPO run beside the library's, same seed
    from functools import partial

    from tutor.labs import training
    from tutor.tui.screens.train import TrainScreen

    monkeypatch.setattr(training, "specs", partial(training.specs, steps=2048))  # a short budget
    files.write(lab("clip"), lab("clip").solution())
    app = make(home)
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        await pilot.press("f8")
        assert await wait_for(pilot, lambda: isinstance(app.screen, TrainScreen), timeout=60)
        train = app.screen
        library, yours = train.entries
        assert "library" in library.data.title and "your clip" in yours.data.title
        try:
            assert await wait_for(pilot, lambda: not library.running and not yours.running,
                                  timeout=240)
            assert library.data.status == yours.data.status == "budget", yours.data.message
            said = train.verdict([library.data, yours.data])
            assert said.startswith("The curves match: all ") and "equal to the library's" in said
        finally:
            library.kill()
            yours.kill()
    assert screen.lab.name == "clip"
