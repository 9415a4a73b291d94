"""Snapshots of the Learn mode at 80x24: the home screen, one chapter, the quiz, the help."""

from pathlib import Path

import pytest

from tutor.tui.app import TutorApp

SIZE = (80, 24)


@pytest.fixture
def make_app(tmp_path):
    def make(**kw):
        return TutorApp(progress_path=Path(tmp_path) / "progress.json", **kw)

    return make


def test_home(snap_compare, make_app):
    assert snap_compare(make_app(), terminal_size=SIZE)


def test_chapter_opening(snap_compare, make_app):
    assert snap_compare(make_app(start_chapter=4), terminal_size=SIZE)


def test_chapter_quiz_after_an_answer(snap_compare, make_app):
    assert snap_compare(make_app(start_chapter=2), terminal_size=SIZE, press=["g", "1"])


def test_help(snap_compare, make_app):
    assert snap_compare(make_app(), terminal_size=SIZE, press=["question_mark"])


def test_too_small(snap_compare, make_app):
    assert snap_compare(make_app(), terminal_size=(70, 20))
