"""The Learn mode driven the way a learner drives it: Pilot key presses at 80x24."""

import json
import subprocess
import sys

import pytest

from chapters.loader import load_chapters
from tutor.tui.app import TutorApp
from tutor.tui.screens.chapter import ChapterScreen
from tutor.tui.screens.home import HomeScreen
from tutor.tui.widgets.quiz import Quiz, QuizQuestion


@pytest.fixture
def progress_path(tmp_path):
    return tmp_path / "state" / "progress.json"


async def test_home_lists_ten_chapters_and_opens_one(progress_path):
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        assert isinstance(app.screen, HomeScreen)
        options = app.screen.query_one("#chapters")
        assert options.option_count == 10
        await pilot.press("down", "enter")
        await pilot.pause()
        assert isinstance(app.screen, ChapterScreen) and app.screen.chapter.id == 1
        await pilot.press("n")
        await pilot.pause()
        assert app.screen.chapter.id == 2
        await pilot.press("p", "p")
        await pilot.pause()
        assert app.screen.chapter.id == 0
        await pilot.press("q")
        await pilot.pause()
        assert isinstance(app.screen, HomeScreen)
        # "continue where I left off" is now the first row
        assert app.screen.query_one("#chapters").get_option_at_index(0).id == "continue"


async def test_quiz_records_score_and_retry(progress_path):
    app = TutorApp(start_chapter=1, progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        chapter = load_chapters()[1]
        await pilot.press("g")
        await pilot.pause()
        question = app.focused
        assert isinstance(question, QuizQuestion)
        q = chapter.quiz[0]
        wrong = (q.correct + 1) % len(q.options)
        await pilot.press(str(wrong + 1))
        await pilot.pause()
        saved = app.progress.chapter(1)
        assert saved.quiz[q.id] == wrong and saved.quiz_correct[q.id] is False
        assert "Score: 0/" in str(app.screen.query_one(Quiz).query_one("#score").render())
        await pilot.press("r")
        await pilot.pause()
        assert q.id not in app.progress.chapter(1).quiz
        await pilot.press(str(q.correct + 1))
        await pilot.pause()
        assert app.progress.chapter(1).quiz_correct[q.id] is True
        assert app.screen.query_one(Quiz).score()[0] == 1
    data = json.loads(progress_path.read_text())
    assert data["chapters"]["1"]["quiz"][q.id] == q.correct


async def test_progress_survives_restart(progress_path):
    app = TutorApp(start_chapter=9, progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.press("end")
        await pilot.pause()
    assert app.progress.chapter(9).read
    again = TutorApp(progress_path=progress_path)
    async with again.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        assert again.progress.last_chapter == 9 and again.progress.chapter(9).read
        options = again.screen.query_one("#chapters")
        assert options.get_option_at_index(0).id == "continue"
        await pilot.press("enter")
        await pilot.pause()
        assert again.screen.chapter.id == 9


async def test_corrupt_progress_is_moved_aside(progress_path):
    progress_path.parent.mkdir(parents=True)
    progress_path.write_text("{not json")
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        assert isinstance(app.screen, HomeScreen)
        assert (progress_path.parent / "progress.json.corrupt-1").read_text() == "{not json"
    assert json.loads(progress_path.read_text())["version"] == 1


async def test_too_small_terminal_shows_a_notice():
    app = TutorApp(progress_path=None)
    async with app.run_test(size=(60, 20)) as pilot:
        await pilot.pause()
        text = str(app.screen.query_one("#too-small").render())
        assert "too small" in text and "80x24" in text
        await pilot.resize_terminal(80, 24)
        await pilot.pause()
        assert isinstance(app.screen, HomeScreen)


async def test_shrinking_inside_a_chapter_and_growing_back(progress_path):
    app = TutorApp(start_chapter=1, progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.resize_terminal(70, 20)
        await pilot.pause()
        assert "too small" in str(app.screen.query_one("#too-small").render())
        await pilot.resize_terminal(100, 30)
        await pilot.pause()
        assert isinstance(app.screen, ChapterScreen) and app.screen.chapter.id == 1


async def test_palette_jumps_to_a_chapter(progress_path):
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.press("ctrl+p")
        await pilot.pause()
        await pilot.press(*"chapter 9")
        await pilot.pause(0.5)
        await pilot.press("enter")
        await pilot.pause(0.3)
        assert isinstance(app.screen, ChapterScreen) and app.screen.chapter.id == 9


async def test_calculator_screen_shows_a_derivation(progress_path):
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.press("c")
        await pilot.pause()
        field = app.screen.query_one("#calc-input")
        field.value = "ratio new=0.9 old=0.5"
        await pilot.press("enter")
        await pilot.pause()
        shown = "\n".join(strip.text for strip in app.screen._compositor.render_strips())
        assert "result: probability ratio = 1.8" in shown
        field.value = "clip r=-1 adv=2"
        await pilot.press("enter")
        await pilot.pause()
        assert "Can't compute" in str(app.screen.query_one("#calc-result").render())


async def test_walk_every_chapter_first_to_last_line(progress_path):
    app = TutorApp(start_chapter=0, progress_path=progress_path)
    app.animation_level = "none"  # each pagedown scrolls at once: the test is about reaching the end
    async with app.run_test(size=(80, 24)) as pilot:
        for chapter in load_chapters():
            await pilot.pause()
            screen = app.screen
            assert isinstance(screen, ChapterScreen) and screen.chapter.id == chapter.id
            body = screen.query_one("#chapter-body")
            steps = 0
            while body.scroll_y < body.max_scroll_y and steps < 200:
                await pilot.press("pagedown")
                steps += 1
                if chapter.id > 0 and steps == 2:  # paging works (chapter 0 shows it to the end)
                    await pilot.press("end")
            await pilot.pause()
            assert body.scroll_y >= body.max_scroll_y
            assert app.progress.chapter(chapter.id).read, chapter.slug
            await pilot.press("n")
    assert all(app.progress.chapter(c.id).read for c in load_chapters())


def test_learn_cli_rejects_unknown_chapter():
    from typer.testing import CliRunner

    from tutor.cli.main import app

    result = CliRunner().invoke(app, ["learn", "nosuch"])
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and "CHAPTER" in result.stderr


def test_progress_reset_cli(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from tutor.cli.main import app

    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path))
    target = tmp_path / "rl-tutor" / "progress.json"
    target.parent.mkdir(parents=True)
    target.write_text(json.dumps({"version": 1, "last_chapter": 3, "chapters": {}}))
    shown = CliRunner().invoke(app, ["progress"])
    assert shown.exit_code == 0 and "Continue at chapter 3" in shown.stdout
    saved = target.read_text()
    result = CliRunner().invoke(app, ["progress", "--reset"])
    assert result.exit_code == 0 and not target.exists()
    kept = target.with_name("progress.json.before-reset-1")  # a mistaken reset can be undone
    assert kept.read_text() == saved and str(kept) in result.stdout
    assert "No saved progress" in CliRunner().invoke(app, ["progress", "--reset"]).stdout
    kept.rename(target)
    assert "Continue at chapter 3" in CliRunner().invoke(app, ["progress"]).stdout


def test_tui_start_does_not_import_jax_or_pymunk(tmp_path):
    code = f"""
import asyncio, sys, json
from tutor.tui.app import TutorApp
async def main():
    app = TutorApp(start_chapter=4, progress_path=__import__('pathlib').Path({str(tmp_path / 'p.json')!r}))
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
asyncio.run(main())
print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}})))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(json.loads(out.stdout.strip().splitlines()[-1]))
    assert not loaded & {"jax", "pymunk", "optax", "gymnasium"}


async def test_no_color_runs_monochrome(progress_path, monkeypatch):
    monkeypatch.setenv("NO_COLOR", "1")
    app = TutorApp(start_chapter=4, progress_path=progress_path)
    assert app.no_color
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        assert isinstance(app.screen, ChapterScreen)
        await pilot.press("tab", "right")
        await pilot.pause()
        assert app.progress.chapter(4).sims  # the clip sim still works without colour
