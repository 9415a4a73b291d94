"""What a lab remembers and offers, at 80x24: a code lab solved once and broken since says
"solved before, now N/M" (on its screen and on its chapter card, from an old progress file
too); F8 is offered only by a lab that trains; the chapter 5 hand lab takes keys sent in one
burst into the right cells, and shows the same rows and score when the chapter is reopened."""

import json

import pytest
from snapshot_apps.sim_app import SimHost
from textual import events
from textual.app import App
from textual.widgets import Input
from textual.widgets._footer import FooterKey

from tutor.labs import files
from tutor.labs.catalog import lab
from tutor.progress import CodeLabProgress, Progress
from tutor.tui.app import TutorApp
from tutor.tui.screens.help import screen_keys
from tutor.tui.widgets.code_lab import CodeLabCard
from tutor.tui.widgets.labs import clip_by_hand

SIZE = (80, 24)


@pytest.fixture
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_LABS", str(tmp_path / "labs"))
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("RL_TUTOR_LAB_LIMIT", "1")
    monkeypatch.delenv("VISUAL", raising=False)
    monkeypatch.delenv("EDITOR", raising=False)
    return tmp_path


def burst(app, keys):
    """Keys as a terminal delivers a fast typist or an SSH burst: all queued before any is
    handled (Pilot.press waits for the app between keys)."""
    for key in keys:
        char = key if len(key) == 1 else {"enter": "\r", "tab": "\t"}.get(key)
        app.post_message(events.Key(key, char))


def typed(x: float) -> str:
    return f"{x:.4f}".rstrip("0").rstrip(".")


def answers(d) -> list[str]:
    """The four cells of a row as a learner types them."""
    return [typed(d.value("unclipped")), typed(d.value("clipped_ratio")), typed(d.value("loss")),
            clip_by_hand.expected_gradient(d)[0]]


class CardHost(App):
    """A chapter's code lab card alone, with the app's progress (no chapter to load)."""

    def __init__(self, progress: Progress, name: str) -> None:
        super().__init__()
        self.progress = progress
        self.lab_name = name

    def compose(self):
        yield CodeLabCard(self.lab_name)


async def card_status(progress_path, name="clip") -> str:
    app = CardHost(Progress.load(progress_path), name)
    async with app.run_test(size=SIZE):
        return app.query_one(CodeLabCard).status()


# --- solved before, now N/M ----------------------------------------------------------------------

async def test_a_lab_solved_once_and_broken_since_says_so(home):
    # a progress file from before the latest check was kept: solved, and nothing else
    progress = home / "progress.json"
    progress.write_text(json.dumps({"version": 1, "code_labs": {
        "clip": {"solved": True, "hints": 1, "solution_asks": 0}}}))
    wrong = lab("clip").solution().replace("xp.minimum(r * A", "xp.maximum(r * A")
    files.write(lab("clip"), wrong)
    assert await card_status(progress) == "solved ✓"  # nothing says otherwise yet

    app = TutorApp(progress_path=progress, start_lab="clip")
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        assert "You solved this lab ✓" in screen.status
        await pilot.press("f5")
        while screen.checking or screen.status.endswith("F5 checks it again."):
            await pilot.pause(0.1)
        assert screen.status == "✗ solved before, now 11/16 · F6 hint"
    saved = json.loads(progress.read_text())["code_labs"]["clip"]
    assert saved["solved"] and saved["hints"] == 1
    assert saved["last"]["passed"] == 11 and saved["last"]["total"] == 16
    assert await card_status(progress) == "solved before, now 11/16"

    app = TutorApp(progress_path=progress, start_lab="clip")  # opened again later
    async with app.run_test(size=SIZE):
        assert "Solved before, now 11/16: F5 checks it again." in app.screen.status

    files.write(lab("clip"), lab("clip").solution())  # fixed elsewhere, not checked yet
    assert await card_status(progress) == "solved before, changed since the last check"


def test_the_standing_of_a_code_lab_from_its_record():
    mine = CodeLabProgress()
    assert mine.status(None) == "not started" and mine.status("x", started=True) == "started"
    mine.record_check(3, 16, False, "v1")
    assert mine.status("v1", started=True) == "3/16 checks pass"
    mine.record_check(16, 16, True, "v2")
    assert mine.status("v2") == "solved ✓"
    mine.record_check(16, 16, False, "v3")  # numpy passes, jax.numpy does not
    assert mine.status("v3") == "solved before, now 16/16 (jax.numpy fails)"
    mine.record_check(0, 0, False, "v4")  # a syntax error: nothing ran
    assert mine.status("v4") == "solved before, now it does not run"
    assert mine.solved  # solved once stays solved


# --- F8 only where the lab trains ----------------------------------------------------------------

async def test_a_lab_that_does_not_train_offers_no_f8(home):
    assert lab("action-grad").trains == "" and lab("clip").trains
    app = TutorApp(progress_path=home / "progress.json", start_lab="action-grad")
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        await pilot.pause()
        shown = {k.key for k in screen.query(FooterKey)}
        assert "f5" in shown and "f8" not in shown
        assert "F8" not in screen.panel_text() and "F5 check" in screen.panel_text()
        assert not any("train" in what for _, what in screen_keys(screen))
        status = screen.status
        await pilot.press("f8", "escape", "t")  # neither the key nor its letter does anything
        await pilot.pause()
        assert not screen.checking and screen.status == status and app.screen is screen


# --- the chapter 5 hand lab ----------------------------------------------------------------------

async def test_hand_lab_tab_between_cells_when_keys_come_fast():
    app = SimHost("lab", "clip-by-hand", seed=5)
    async with app.run_test(size=SIZE) as pilot:
        lab_ = app.widget
        cells = [lab_.query_one(f"#cell-{c}", Input) for c in clip_by_hand.CELLS]
        assert app.focused is cells[0]
        values = ["1.5", "0.75", "1.25", "y"]
        burst(app, [*values[0], "tab", *values[1], "tab", *values[2], "tab", *values[3]])
        await pilot.pause(0.3)
        assert [c.value for c in cells] == values and app.focused is cells[3]
        # back one cell (its text selected), to its end, fix the last digit: bound editing
        # keys act in typing order, not after the characters behind them
        burst(app, ["shift+tab", "end", "backspace", "2"])
        await pilot.pause(0.3)
        assert cells[2].value == "1.22" and app.focused is cells[2]
        # Pilot's own press of many keys, with no pauses between them, gives the same
        for c in cells:
            c.value = ""
        cells[0].focus()
        await pilot.pause()
        await pilot.press(*values[0], "tab", *values[1], "tab", *values[2], "tab", *values[3])
        assert [c.value for c in cells] == values


async def test_hand_lab_enter_checks_and_moves_on_when_keys_come_fast():
    app = SimHost("lab", "clip-by-hand", seed=5)
    async with app.run_test(size=SIZE) as pilot:
        lab_ = app.widget
        first, second = lab_.row, lab_.rows[1][1]
        burst(app, [k for v in answers(first) for k in (*v, "enter")])
        await pilot.pause(0.3)
        assert lab_.row_solved(0), lab_.readout()
        burst(app, ["ctrl+n", *answers(second)[0], "enter", *answers(second)[1], "enter"])
        await pilot.pause(0.3)
        assert lab_.index == 1
        assert sorted(lab_.state()["right"]) == ["clipped_ratio", "unclipped"]


async def test_hand_lab_offers_new_rows_once_every_row_is_solved():
    app = SimHost("lab", "clip-by-hand", seed=5)
    async with app.run_test(size=SIZE) as pilot:
        lab_ = app.widget
        assert "New rows" not in {k.description for k in app.query(FooterKey)}
        for i, (_, d) in enumerate(lab_.rows):
            burst(app, [k for v in answers(d) for k in (*v, "enter")] + ["ctrl+n"] * (i < 9))
        await pilot.pause(0.5)
        assert all(lab_.row_solved(i) for i in range(10)), lab_.readout()
        assert "ctrl+r draws new rows" in lab_.readout()
        await pilot.pause()
        assert {k.description: k.key for k in app.query(FooterKey)}["New rows"] == "ctrl+r"
        old = lab_.tables
        await pilot.press("ctrl+r")
        assert lab_.tables != old and not lab_.right and lab_.index == 0
        assert "solved 0/10" in str(lab_.query_one("#prompt").render())


class LabHost(App):
    """The hand lab alone with the app's progress and stylesheet, as a chapter mounts it (no
    seed given)."""

    CSS_PATH = TutorApp.CSS_PATH

    def __init__(self, path) -> None:
        super().__init__()
        self.progress = Progress.load(path)

    def compose(self):
        yield clip_by_hand.ClipByHandLab()

    def on_mount(self) -> None:
        self.query_one(clip_by_hand.ClipByHandLab).focus()

    def save_progress(self) -> None:
        self.progress.save()


async def test_hand_lab_keeps_its_rows_and_score_when_the_chapter_is_reopened(home):
    progress = home / "progress.json"
    app = LabHost(progress)  # a first session: one row solved, one cell of the next
    async with app.run_test(size=SIZE) as pilot:
        lab_ = app.query_one(clip_by_hand.ClipByHandLab)
        drawn = (lab_.eps, lab_.tables)
        burst(app, [k for v in answers(lab_.row) for k in (*v, "enter")])
        await pilot.pause(0.3)
        burst(app, ["ctrl+n", *answers(lab_.rows[1][1])[0], "enter"])
        await pilot.pause(0.3)
        assert "solved 1/10" in str(lab_.query_one("#prompt").render())
    saved = json.loads(progress.read_text())["hand_labs"]["clip-by-hand"]
    assert saved["row"] == 1 and [1, "unclipped"] in saved["right"]

    app = TutorApp(progress_path=progress)  # the tutor started again, the chapter reopened
    async with app.run_test(size=SIZE) as pilot:
        app.open_chapter(5, focus="clip-by-hand")
        await pilot.pause()
        await pilot.pause()
        lab_ = app.screen.query_one(clip_by_hand.ClipByHandLab)
        assert (lab_.eps, lab_.tables) == drawn
        assert lab_.row_solved(0) and lab_.index == 1 and lab_.state()["right"] == ["unclipped"]
        prompt = str(lab_.query_one("#prompt").render())
        assert prompt.startswith("Row 2 of 10") and "solved 1/10" in prompt
        assert lab_.query_one("#cell-unclipped", Input).has_class("-right")


async def test_hand_lab_without_colour_shows_the_box_with_the_focus_in_reverse(home, monkeypatch):
    monkeypatch.setenv("NO_COLOR", "1")
    app = LabHost(home / "progress.json")
    async with app.run_test(size=SIZE) as pilot:
        box = app.focused
        assert isinstance(box, Input) and app.no_color
        await pilot.press(*"1.5")
        # one row, the text on it, reverse video: no frame eats the row
        assert box.region.height == 1 and box.content_region.height == 1
        assert box.styles.text_style.reverse and box.value == "1.5"
        drawn = "".join(seg.text for seg in box.render_line(0))
        assert "1.5" in drawn
