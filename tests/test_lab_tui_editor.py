"""The lab screen's editor and checks pane at 80x24, driven with keys as a learner types them:
indentation kept on Enter, Tab and shift+tab, long lines wrapped inside the scrollbar, esc to
the checks and back, the checks pane's keys in the footer, and keys sent in one burst."""

import time

import pytest
from textual import events
from textual.widgets._footer import FooterKey

from tutor.labs import files
from tutor.labs.catalog import lab
from tutor.tui.app import TutorApp
from tutor.tui.screens.lab import LabResults
from tutor.tui.widgets.code_editor import code_part, next_indent

SIZE = (80, 24)


@pytest.fixture
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_LABS", str(tmp_path / "labs"))
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("RL_TUTOR_LAB_LIMIT", "1")
    monkeypatch.delenv("VISUAL", raising=False)
    monkeypatch.delenv("EDITOR", raising=False)
    return tmp_path


def footer(app) -> dict[str, str]:
    """What the footer shows now: description -> the key as drawn."""
    return {k.description: k.key_display or k.key for k in app.screen.query(FooterKey)}


def burst(app, keys):
    """Keys as a terminal delivers a fast typist or an SSH burst: all queued before any is
    handled (Pilot.press waits between keys and never sees the races this catches)."""
    for key in keys:
        char = key if len(key) == 1 else {"enter": "\r", "tab": "\t"}.get(key)
        app.post_message(events.Key(key, char))


def test_next_indent_follows_python():
    assert next_indent("def f(x):") == "    "
    assert next_indent("    if x > 0:  # a comment") == "        "
    assert next_indent("    total = f(a,") == "    "  # a comma: a continuation stays
    assert next_indent("    out = xp.where(") == "        "
    assert next_indent("        return x") == "    "
    assert next_indent("    raise ValueError('no')") == ""
    assert next_indent("    returned = 1") == "    "  # a name that starts like return
    assert next_indent("    s = 'a # b:'") == "    "  # the colon is inside a string
    assert code_part("x = 1  # y:") == "x = 1"


async def test_enter_keeps_the_indentation_and_tab_indents_by_four(home):
    files.write(lab("clip"), "")
    app = TutorApp(progress_path=home / "progress.json", start_lab="clip")
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        editor = screen.editor
        assert editor.has_focus
        await pilot.press(*"def f(x):", "enter", *"if x > 0:", "enter", *"return x", "enter",
                          *"y = x", "enter")
        assert editor.text == "def f(x):\n    if x > 0:\n        return x\n    y = x\n    "
        await pilot.press("tab")  # four more spaces, and the focus stays in the editor
        assert editor.text.endswith("\n        ") and editor.has_focus
        await pilot.press("backspace")  # back one indentation step, not one space
        assert editor.text.endswith("\n    ")
        await pilot.press(*"z = 1", "shift+tab")  # dedents the line; the focus stays
        assert editor.text.endswith("\nz = 1") and editor.has_focus
        # Tab on a selection of lines indents each of them
        editor.select_all()
        await pilot.press("tab")
        assert editor.text.splitlines()[:2] == ["    def f(x):", "        if x > 0:"]
        await pilot.press("shift+tab")
        assert editor.text.startswith("def f(x):\n    if x > 0:")
        # the documented way out still works: esc leaves the editor for the checks
        await pilot.press("escape")
        assert isinstance(app.focused, LabResults)


async def test_long_lines_wrap_inside_the_scrollbar_and_keep_their_indentation(home):
    long = "        x = " + " + ".join(f"value_{i}" for i in range(14))  # 150 columns
    files.write(lab("clip"), "def f():\n    if True:\n" + "\n".join([long] * 20) + "\n")
    app = TutorApp(progress_path=home / "progress.json", start_lab="clip")
    async with app.run_test(size=SIZE) as pilot:
        editor = app.screen.editor
        editor.move_cursor((2, len(long) - 1))  # to the end of the line, as typing there does
        await pilot.press("right")
        await pilot.pause()
        assert editor.cursor_location == (2, len(long))
        assert editor.scroll_x == 0  # nothing scrolled sideways: every line's start is on screen
        assert editor.show_vertical_scrollbar
        # every wrapped row, with the line numbers, ends left of the scrollbar's column
        widest = max(len(section) for line in editor.wrapped_document.lines for section in line)
        code_right = editor.scrollable_content_region.x + editor.gutter_width + widest
        assert code_right < editor.region.right - editor.scrollbar_size_vertical + 1


async def test_checks_pane_keys_are_in_its_footer(home):
    wrong = lab("clip").solution().replace("xp.minimum(r * A", "xp.maximum(r * A")
    files.write(lab("clip"), wrong)
    app = TutorApp(progress_path=home / "progress.json", start_lab="clip")
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        keys = footer(app)
        assert keys["Leave editor"] == "esc" and keys["Train"] == "f8" and "Scroll" not in keys
        await pilot.press("f5")
        deadline = time.monotonic() + 60
        while (screen.checking or not screen.status.startswith("✗")) and time.monotonic() < deadline:
            await pilot.pause(0.1)  # (the check may start and end before or after this line)
        assert screen.status.startswith("✗ 11 of 16"), screen.status
        await pilot.press("escape")
        await pilot.pause()
        side = screen.query_one(LabResults)
        assert app.focused is side
        keys = footer(app)
        assert keys["Scroll"] == "↑↓/pgdn"
        assert keys["Editor"] == "⏎" and keys["Chapter"] == "esc"
        assert keys["Check"] == "f5" and keys["Hint"] == "f6"
        assert side.max_scroll_y > 0  # sixteen cases and their hints: more than the pane holds
        await pilot.press("down", "down")
        assert side.scroll_y == 2
        await pilot.press("pagedown")
        assert side.scroll_y > 2
        await pilot.press("enter")  # back into the editor
        assert screen.editor.has_focus
        await pilot.press("escape", "i")  # i, too, goes back (and is not typed)
        assert screen.editor.has_focus and screen.editor.text == wrong
        # esc twice goes on to the chapter: test_code_labs_tui's way in from the chapter and back


async def test_keys_in_one_burst_after_esc_and_enter_go_where_the_focus_went(home):
    files.write(lab("clip"), "x = 1\n")
    app = TutorApp(progress_path=home / "progress.json", start_lab="clip")
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        screen.editor.cursor_location = (1, 0)
        # esc then h (the hint's letter key) in one burst: h asks for a hint, never types "h"
        burst(app, ["y", "escape", "h", "enter", "z"])
        await pilot.pause(0.3)
        assert screen.editor.text == "x = 1\nyz"
        assert screen.panel_text().startswith("Hint 1 of 3")
        assert screen.editor.has_focus
        # bound editing keys (backspace, the arrows) act in typing order among the characters
        burst(app, [*" = 12", "backspace", "3", "left", "left", "9"])
        await pilot.pause(0.3)
        assert screen.editor.text == "x = 1\nyz = 913"


async def test_f5_right_after_typing_checks_what_was_typed(home):
    files.write(lab("clip"), "")
    app = TutorApp(progress_path=home / "progress.json", start_lab="clip")
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        burst(app, [*"def clipped_surrogate(xp, r, A, eps):", "enter", *"return (r", "f5"])
        await pilot.pause(0.3)
        while screen.checking:
            await pilot.pause(0.1)
        assert screen.status == "SyntaxError at line 2, column 12: '(' was never closed"
        assert files.path_of(lab("clip")).read_text().endswith("    return (r")


async def test_no_color_cursor_and_selection_are_reverse_video(home, monkeypatch):
    monkeypatch.setenv("NO_COLOR", "1")
    files.write(lab("clip"), "x = 1\n")
    app = TutorApp(progress_path=home / "progress.json", start_lab="clip")
    async with app.run_test(size=SIZE) as pilot:
        editor = app.screen.editor
        await pilot.pause()
        assert app.no_color and editor.theme == "rl-tutor-no-color"
        editor.cursor_blink = False
        editor.selection = ((0, 0), (0, 3))  # "x =" selected, the cursor after it
        await pilot.pause()
        drawn = [(seg.text, seg.style) for seg in editor.render_line(0)]
        reversed_text = "".join(text for text, style in drawn if style and style.reverse)
        assert reversed_text.startswith("x =")  # the selection, then the cursor cell
        # the pane with the focus has the heavy rule: a glyph, not a colour
        assert editor.styles.border_top[0] == "heavy"
        await pilot.press("escape")
        await pilot.pause()
        assert isinstance(app.focused, LabResults)
        side = app.screen.query_one("#lab-side")  # the pane around the checks
        assert side.styles.border_top[0] == "heavy" and editor.styles.border_top[0] == "solid"

