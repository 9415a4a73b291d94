"""Terminal craft (issue 21), driven as a learner at 80x24: what has the focus and what is chosen
shows without colour, nothing is cut at 80 columns, derivations wrap under their own indent, the
quiz keeps no empty rows, the clip simulation's sliders are reached by a listed key, `esc q` from
a chapter does not quit, and home's "tried" count is progress.parts_tried."""

from __future__ import annotations

import json
import re

import pytest
from rich.console import Console
from textual import events
from textual.widgets import Footer

from algorithms.config import parse_config
from algorithms.interface import EpisodeEvent, UpdateEvent
from algorithms.rundir import RunWriter
from chapters.index import chapter_index
from tutor.progress import Progress, parts_tried
from tutor.tui.app import TutorApp
from tutor.tui.screens.chapter import ChapterScreen
from tutor.tui.screens.home import HomeScreen, progress_cells
from tutor.tui.widgets.base import Interactive
from tutor.tui.widgets.quiz import QuizQuestion
from tutor.tui.widgets.slider import Slider

CARTPOLE = "mini_envs/CartPole-v0"


@pytest.fixture
def progress_path(tmp_path):
    return tmp_path / "state" / "progress.json"


def screen_lines(app) -> list[str]:
    """The screen as the terminal shows it, one string a row."""
    return [strip.text for strip in app.screen._compositor.render_strips()]


def footer_fits(app) -> bool:
    footer = app.screen.query_one(Footer)
    return footer.virtual_size.width <= footer.size.width


def fake_run(path, label: str, returns=(10.0, 30.0, 50.0), probe: dict | None = None):
    """A finished PPO run on disk: a few episodes and updates (and a probe), no training."""
    writer = RunWriter(path, "ppo", CARTPOLE, parse_config("ppo"), label=label,
                       probe_table="clip" if probe else "")
    for i, ret in enumerate(returns, 1):
        writer.record(EpisodeEvent(i * 100, ret, int(ret), float(i)))
        writer.record(UpdateEvent(i * 128, i, float(i), {"policy_loss": 0.1 / i},
                                  probe=probe if i == 1 else None))
    writer.close("budget")
    return path


# --- without colour: the chosen and the focused by a glyph ---------------------------------------
async def test_no_color_train_form_shows_the_choice_the_cursor_and_the_focused_box(
        progress_path, monkeypatch):
    monkeypatch.setenv("NO_COLOR", "1")
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.press("t")
        await pilot.pause()
        await pilot.press("tab")  # the algorithm's radio set
        await pilot.pause()
        assert app.no_color and app.focused.id == "algo"
        rows = screen_lines(app)

        def row_of(word):
            return next(r for r in rows if re.search(rf"\) {word}\b", r))

        # ppo is chosen: (●); every other algorithm ( ); the two differ by the character itself
        assert "(●) ppo" in row_of("ppo")
        assert all("( ) " + name in row_of(name) for name in ("reinforce", "trpo", "sac"))
        assert "(●) mini_envs/CartPole-v0" in row_of("mini_envs/CartPole-v0")
        # the set's cursor (what enter would choose) is marked ›, and moves with ↓
        assert "›( ) reinforce" in row_of("reinforce")
        await pilot.press("down")
        await pilot.pause()
        rows = screen_lines(app)
        assert "›( ) npg" in row_of("npg") and "›" not in row_of("reinforce")
        # the focused set has a heavy frame (┏━┓), the other set its usual one
        top = rows[1]
        assert top.lstrip().startswith("┏━") and "▔▔▔" in top
        await pilot.press("enter")  # choose npg
        await pilot.pause()
        rows = screen_lines(app)
        assert "(●) npg" in row_of("npg") and "( ) ppo" in row_of("ppo")
        # the focused box: tab past the env set to env steps; its frame is heavy, seed's is not
        await pilot.press("tab", "tab")
        await pilot.pause()
        assert app.focused.id == "steps"
        steps = app.focused.region
        rows = screen_lines(app)
        frame = rows[steps.y][steps.x:steps.right]
        assert frame.startswith("┏") and frame.endswith("┓")
        seed = app.screen.query_one("#seed").region
        assert "┏" not in screen_lines(app)[seed.y][seed.x:seed.right]


async def test_no_color_runs_browser_marks_the_cursor_row(progress_path, tmp_path, monkeypatch):
    monkeypatch.setenv("NO_COLOR", "1")
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    fake_run(tmp_path / "runs" / "ppo-a", "first run")
    fake_run(tmp_path / "runs" / "ppo-b", "second run")
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        # home's chapter list too: the highlighted row starts with ▶, the others with a space
        await pilot.press("down")
        await pilot.pause()
        rows = screen_lines(app)
        assert rows[1].startswith("  0 ") and rows[2].startswith("▶ 1 ") and rows[3].startswith("  2 ")
        await pilot.press("r")
        await pilot.pause()

        def marks():
            rows = screen_lines(app)
            return {name: next(r for r in rows if name in r).split(name)[0].strip("▊ ")
                    for name in ("first run", "second run")}

        first = marks()
        cursor_on = [name for name, mark in first.items() if mark.startswith("▶")]
        assert len(cursor_on) == 1  # one row carries the cursor, by a glyph
        await pilot.press("down")
        await pilot.pause()
        second = marks()
        assert [n for n, m in second.items() if m.startswith("▶")] == [
            n for n in first if n not in cursor_on]
        await pilot.press("space")  # marked for a comparison: ● beside the cursor
        await pilot.pause()
        assert any(m == "▶ ●" for m in marks().values())


def clip_probe() -> dict:
    """A PPO probe of four samples, its objective and gradient worked by the calculator."""
    import calculators as calc

    ratio, adv = [1.5, 0.9, 1.05, 0.7], [2.0, 1.0, -1.0, -0.5]
    worked = [calc.clip(r, a, 0.2) for r, a in zip(ratio, adv, strict=True)]
    objective, gradient = [d.value("loss") for d in worked], [d.value("grad") for d in worked]
    return {"ratio": ratio, "advantage": adv, "objective": objective, "gradient": gradient,
            "hist_edges": [0.5, 1.0, 1.5], "hist_positive": [1, 2], "hist_negative": [1, 0],
            "clip_high": 0.25, "clip_low": 0.25, "approx_kl": 0.01}


async def test_inspect_marks_the_row_enter_works_and_wraps_its_derivation(
        progress_path, tmp_path, monkeypatch):
    from tutor.tui.screens.inspect import InspectScreen

    monkeypatch.setenv("NO_COLOR", "1")
    run = fake_run(tmp_path / "run", "probed", probe=clip_probe())
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        app.push_screen(InspectScreen(run))
        await pilot.pause()
        screen = app.screen
        assert screen.probes, "the fake run's probe is read"

        def cursor_rows():
            return [r for r in screen_lines(app) if r.rstrip(" ▁▂▃▄▅▆▇█").endswith("◀")]

        (row,) = cursor_rows()
        assert "1.5" in row  # the first sample: r = 1.5
        await pilot.press("down")
        await pilot.pause()
        (row,) = cursor_rows()
        assert "0.9" in row and "1.5" not in row
        await pilot.press("up", "enter")
        await pilot.pause()
        shown = screen.query_one("#inspect-derivation").plain()
        assert "PPO clipped objective" in shown
        # each step's working stays on its line with its value (no column squeezed to wrap it)
        rows = screen_lines(app)
        assert any("clip(1.5, 0.8, 1.2) = 1.2" in r for r in rows)


# --- derivations: the working wraps under its own indent, never in a squeezed column ------------
def test_a_derivation_too_wide_for_its_columns_wraps_each_step_under_its_indent():
    from calculators.registry import CALCULATORS, calculator, parse_line
    from tutor.tui.widgets.derivation_view import Worked

    name, args = parse_line(CALCULATORS["npg"].examples[0])  # the lecture's F, g and δ
    d = calculator(name).run(args)
    console = Console(width=74, color_system=None, file=None, record=True, legacy_windows=False)
    with console.capture() as capture:
        console.print(Worked(d))
    rows = capture.get().splitlines()
    steps = d.lines()
    for ln in steps:
        # a step starts its own row with its number and label, the value after its working
        (start,) = [i for i, r in enumerate(rows) if re.match(rf"\s*{ln.number}\. {re.escape(ln.step.label)}:", r)]
        body = rows[start]
        following = rows[start + 1:]
        for r in following:  # its continuation rows hang under the label, none empty
            if not r.startswith("    ") or not r.strip():
                break
            body = body.rstrip() + " " + r.strip()
        assert body.rstrip().endswith(f"= {ln.step.display}")
    # wide enough, the aligned grid stays: one row a step, values in their own column
    console = Console(width=140, color_system=None)
    with console.capture() as capture:
        console.print(Worked(d))
    wide = capture.get().splitlines()
    assert sum(1 for r in wide if re.match(r"\s*\d+\.\s{2,}", r)) == len(steps)


async def test_the_calculator_screen_keeps_each_working_on_one_row(progress_path):
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.press("c")  # the clip example: r = 1.5, A = 2
        await pilot.pause()
        rows = screen_lines(app)
        assert any("clipped ratio: clip(r, 1−ε, 1+ε) = clip(1.5, 0.8, 1.2) = 1.2" in r for r in rows)
        assert any("the objective: L = min(r·A, clip(r)·A) = min(3, 2.4) = 2.4" in r for r in rows)


# --- the quiz after r ----------------------------------------------------------------------------
async def test_the_quiz_has_no_empty_rows_after_a_retry(progress_path):
    app = TutorApp(start_chapter=3, progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.press("g")
        await pilot.pause()
        question = app.focused
        assert isinstance(question, QuizQuestion)
        before = question.size.height
        await pilot.press("2")
        await pilot.pause()
        assert question.size.height > before  # every option now says why
        await pilot.press("r")
        await pilot.pause()
        assert question.size.height == before
        rows = screen_lines(app)
        first = next(i for i, r in enumerate(rows) if "Q1." in r)
        last_option = next(i for i, r in enumerate(rows) if i > first and " 4) " in r)
        following = next(i for i, r in enumerate(rows) if "Q2." in r)
        # an empty row of the quiz: its frame and the scrollbar (block characters), nothing else
        empty = [r for r in rows[last_option + 1:following] if re.fullmatch(r"[\s│\u2580-\u259f]*", r)]
        assert len(empty) == 1  # the margin between two questions, nothing left standing


# --- the clip simulation's sliders -------------------------------------------------------------
async def test_the_clip_simulations_sliders_are_reached_by_tab_which_the_footer_lists(
        progress_path):
    from tutor.tui.screens.help import help_markdown

    app = TutorApp(start_chapter=4, progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        sim = next(w for w in app.screen.query(Interactive) if w.slug == "clip-curve")
        sim.focus()
        await pilot.pause()
        assert "tab Next slider" in screen_lines(app)[-1]
        assert "| `tab` | the next slider" in help_markdown(app.screen)  # and ? lists it
        eps, r = sim.query_one("#eps", Slider), sim.query_one("#r", Slider)
        before = (r.value, eps.value)
        # tab then → in one burst, as a terminal sends them (Pilot.press waits between keys)
        app.post_message(events.Key("tab", "\t"))
        app.post_message(events.Key("right", None))
        await pilot.pause()
        assert app.focused is eps
        assert (r.value, eps.value) == pytest.approx((before[0], before[1] + 0.05))
        assert any(r.lstrip("│ ").startswith(">      ε") for r in screen_lines(app))
        # from the last slider tab goes on to the next part, and the footer stops offering it
        assert "Next slider" not in screen_lines(app)[-1]
        await pilot.press("tab")
        await pilot.pause()
        assert app.focused is not eps and not isinstance(app.focused, Slider)


# --- nothing cut at 80 columns -----------------------------------------------------------------
async def test_every_footer_in_chapters_with_simulations_fits_80_columns(progress_path):
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        cut = []
        # the chapters whose parts have the most keys: the trust region (s, b, r), the two
        # sliders of the clip curve, the actor step, the quadrant map; a slider's footer is its
        # simulation's with the same ← → (one group), and every question's is the same
        for chapter_id in (3, 4, 6, 8):
            app.open_chapter(chapter_id)
            await pilot.pause()
            screen = app.screen
            assert footer_fits(app), chapter_id
            parts = [*screen.query(Interactive), *list(screen.query(Slider))[:1]]
            if chapter_id == 8:
                parts.append(screen.query(QuizQuestion).first())
            for part in parts:
                part.focus()
                await pilot.pause()
                if not footer_fits(app):
                    cut.append((chapter_id, getattr(part, "slug", part.id), screen_lines(app)[-1]))
        assert cut == []
        # the chapter's own keys left the footer there, yet still work
        assert "n Next ch." not in screen_lines(app)[-1]
        await pilot.press("n")
        await pilot.pause()
        assert isinstance(app.screen, ChapterScreen) and app.screen.chapter.id == 9


async def test_a_long_lab_title_and_a_lab_verdict_are_shown_whole(progress_path, tmp_path,
                                                                    monkeypatch):
    from tutor.labs.catalog import labs
    from tutor.tui.screens.train import TrainScreen

    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    lab = max(labs().values(), key=lambda lab: len(lab.title))
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        app.open_lab(lab.name)
        await pilot.pause()
        assert len(f" Lab · {lab.name}: {lab.title} (chapter {lab.chapter})") > 80
        top = " ".join(r.strip() for r in screen_lines(app)[:2])
        assert lab.title in top and top.endswith(f"{lab.chapter})")  # wrapped, not cut
        # the explanation after F8 (the gae lab's, four lines at 80 columns) stands whole
        said = ("The curves match: all 345 episode returns are equal to the library's on the same "
                "seed. Last 10 episodes: the library's mean return 100, yours 100. Final "
                "evaluation: the library's 100, yours 100. Goal 95: the library's at step 5,120, "
                "yours at step 5,120.")
        from algorithms import rundir

        runs = [rundir.read_history(fake_run(tmp_path / f"runs/{who}", f"ppo {who} s0"))
                for who in ("library", "your gae")]
        app.push_screen(TrainScreen(runs, "gae: library vs yours", verdict=lambda _runs: said))
        await pilot.pause()
        await pilot.pause()
        shown = " ".join(r.strip() for r in screen_lines(app))
        assert said.split(". ")[-1] in shown and said[:40] in shown


# --- q in a chapter goes home; on home, q right after coming back asks first -----------------------
async def test_esc_q_from_a_chapter_does_not_quit_and_q_again_does(progress_path):
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.press("down", "down", "down", "down", "enter")
        await pilot.pause()
        assert isinstance(app.screen, ChapterScreen) and app.screen.chapter.id == 4
        await pilot.press("escape", "q")  # home, then the q meant for the chapter
        await pilot.pause()
        assert isinstance(app.screen, HomeScreen) and app.return_code is None
        # back home the cursor is still on chapter 4's row, though "continue" came in above
        chapters = app.screen.query_one("#chapters")
        assert chapters.get_option_at_index(chapters.highlighted).id == "chapter-4"
        await pilot.press("enter", "q", "q")  # into a chapter, q home, q asks
        await pilot.pause()
        assert isinstance(app.screen, HomeScreen) and app.return_code is None
        await pilot.press("q")  # meant: quit
        await pilot.pause()
        assert app.return_code == 0


async def test_q_on_home_quits_at_once_when_home_is_where_one_is(progress_path):
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.press("q")  # first key of the session
        await pilot.pause()
        assert app.return_code == 0
    again = TutorApp(progress_path=progress_path)
    async with again.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        await pilot.press("enter", "escape", "question_mark", "escape")
        await pilot.pause()
        await pilot.press("down", "q")  # a key on home since coming back: q quits
        await pilot.pause()
        assert again.return_code == 0


# --- home's tried count and tutor progress --------------------------------------------------------
def saved_progress(path) -> Progress:
    """Chapter 4 with both simulations moved, chapter 5 with its hand lab touched but unsolved,
    chapter 7 with a lab solved."""
    progress = Progress(path)
    progress.try_sim(4, "clip-curve")
    progress.try_sim(4, "gae-lambda")
    progress.chapter(5).labs["clip-by-hand"] = []
    progress.solve_lab(7, "entropy", "task-1")
    progress.save()
    return Progress.load(path)


async def test_home_counts_tried_parts_with_progress_parts_tried(progress_path):
    saved_progress(progress_path)
    app = TutorApp(progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        index = {ch.id: ch for ch in chapter_index()}
        for chapter_id, tried in ((4, 2), (5, 1), (7, 1), (3, 0)):
            assert parts_tried(app.progress.chapters.get(chapter_id)) == tried
            _, cell, _ = progress_cells(app, index[chapter_id])
            assert cell == f"{tried}/{index[chapter_id].parts} tried"
            row = next(r for r in screen_lines(app) if re.match(rf"\s*{chapter_id} ", r))
            assert f"{tried}/{index[chapter_id].parts} tried" in row


async def test_a_hand_lab_touched_counts_as_tried(progress_path):
    app = TutorApp(start_chapter=5, progress_path=progress_path)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        lab = next(w for w in app.screen.query(Interactive) if w.kind == "lab")
        lab.mark_tried()
        await pilot.pause()
        assert parts_tried(app.progress.chapters[5]) == 1
    assert json.loads(progress_path.read_text())["chapters"]["5"]["labs"] == {lab.slug: []}


def test_tutor_progress_counts_tried_parts_as_home_does(progress_path, monkeypatch):
    from typer.testing import CliRunner

    from tutor.cli.main import app

    monkeypatch.setattr("tutor.progress.default_path", lambda: progress_path)
    saved = saved_progress(progress_path)
    out = CliRunner().invoke(app, ["progress"]).output
    index = {ch.id: ch for ch in chapter_index()}
    for chapter_id in (4, 5, 7):
        line = next(r for r in out.splitlines() if r.strip().startswith(f"{chapter_id} "))
        tried = parts_tried(saved.chapters[chapter_id])
        assert f"{tried}/{index[chapter_id].parts} tried" in line, line
