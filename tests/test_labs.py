"""The three code labs: right answers accepted, wrong ones rejected with the hint for the slipped step."""

import math

import pytest
from snapshot_apps.sim_app import SimHost
from textual.widgets import Input

import calculators as calc
from calculators.derivation import fmt
from tutor.tui.widgets.derivation_view import DerivationView
from tutor.tui.widgets.labs import clip_by_hand, entropy_lab, finite_difference


def ascii_number(x: float) -> str:
    """What a learner types: plain digits and an ASCII minus."""
    return f"{x:.4f}".rstrip("0").rstrip(".")


def solved(app):
    return [m for m in app.messages if type(m).__name__ == "Solved"]


async def type_into(pilot, box: Input, text: str) -> None:
    box.focus()
    box.value = ""
    await pilot.press(*list(text), "enter")
    await pilot.pause()


# --- the clip by hand: the pure checks over every row --------------------------------------------

def test_lab_rows_are_the_chapters_tables_by_default():
    rows = clip_by_hand.rows()
    assert [(d.inputs["adv"], d.inputs["r"]) for _, d in rows] == [
        (2.0, 0.9), (2.0, 1.0), (2.0, 1.1), (2.0, 1.2), (2.0, 1.5), (2.0, 2.0),
        (-2.0, 1.0), (-2.0, 0.8), (-2.0, 0.5), (-2.0, 1.5)]


@pytest.mark.parametrize("seed", range(40))
def test_the_lab_draws_rows_the_chapter_does_not_print(seed):
    """Each draw: an ε other than the chapter's 0.2, advantages other than ±2, and in each table
    a row inside the band, one on its edge (a kink) and rows beyond it on both sides."""
    import random

    from calculators.policy import kink

    eps, tables = clip_by_hand.draw_tables(random.Random(seed))
    assert eps != clip_by_hand.TEXT_EPS
    (good_adv, good), (bad_adv, bad) = tables
    assert good_adv > 0 > bad_adv and 2.0 not in (good_adv, -bad_adv)
    assert len(good) == 6 and len(bad) == 4
    for adv, rs in tables:
        assert any(kink(r, adv, eps) for r in rs)
        assert any(1 - eps < r < 1 + eps for r in rs)
        assert any(r > 1 + eps + 1e-9 for r in rs) and any(r < 1 - eps - 1e-9 for r in rs)
        assert len(set(rs)) == len(rs) and all(r > 0 for r in rs)
    printed = {(a, r) for a, rs in clip_by_hand.TEXT_TABLES for r in rs}
    assert not printed & {(a, r) for a, rs in tables for r in rs}


@pytest.mark.parametrize("seed", range(6))
def test_every_right_cell_is_accepted(seed):
    import random

    eps, tables = clip_by_hand.draw_tables(random.Random(seed))
    for _, d in clip_by_hand.rows(tables, eps):
        r, adv = d.inputs["r"], d.inputs["adv"]
        clipped_r = min(max(r, 1 - eps), 1 + eps)
        # Independent of the calculator: the lecture's recipe worked in plain Python.
        answers = {"unclipped": r * adv, "clipped_ratio": clipped_r,
                   "loss": min(r * adv, clipped_r * adv)}
        for cell, value in answers.items():
            ok, message = clip_by_hand.check_cell(d, cell, ascii_number(value))
            assert ok, (cell, message)
        table = calc.clip_table([r], adv, eps).tables[0].rows[0][-1]
        grad_answer = {"yes": "y", "yes — punished!": "y", "no — flat": "n", "edge": "edge"}[table]
        assert clip_by_hand.check_cell(d, "gradient", grad_answer)[0]


def test_wrong_cells_name_the_step_that_slipped():
    rows = clip_by_hand.rows()
    good_15 = rows[4][1]   # A = +2, r = 1.5
    bad_15 = rows[9][1]    # A = −2, r = 1.5
    bad_05 = rows[8][1]    # A = −2, r = 0.5
    ok, hint = clip_by_hand.check_cell(good_15, "loss", "3")
    assert not ok and "you multiplied the unclipped ratio — clip r to [0.8, 1.2] first" in hint
    ok, hint = clip_by_hand.check_cell(good_15, "clipped_ratio", "1.5")
    assert not ok and "outside the band" in hint
    ok, hint = clip_by_hand.check_cell(good_15, "gradient", "y")
    assert not ok and "slope in r is 0" in hint
    ok, hint = clip_by_hand.check_cell(bad_15, "loss", "-2.4")
    assert not ok and "never clipped away" in hint
    ok, hint = clip_by_hand.check_cell(bad_15, "gradient", "n")
    assert not ok and "gradient remains" in hint
    ok, hint = clip_by_hand.check_cell(bad_05, "unclipped", "1")
    assert not ok and "sign" in hint
    ok, hint = clip_by_hand.check_cell(bad_05, "clipped_ratio", "1.2")
    assert not ok and "wrong edge" in hint
    ok, hint = clip_by_hand.check_cell(bad_05, "unclipped", "abc")
    assert not ok and "number" in hint


# --- the clip by hand, driven with keys ----------------------------------------------------------

async def test_clip_lab_accepts_a_row_and_shows_the_working():
    app = SimHost("lab", "clip-by-hand", seed=5)
    async with app.run_test(size=(80, 24)) as pilot:
        lab = app.widget
        eps, (good_adv, good) = lab.eps, lab.tables[0]
        index = len(good) - 1  # the last good row lies above the band: flat
        for _ in range(index):
            await pilot.press("ctrl+n")
        r = good[index]
        assert lab.state()["row"] == f"A=+{fmt(good_adv)} r={fmt(r)}"
        d = calc.clip(r, good_adv, eps)
        await type_into(pilot, lab.query_one("#cell-loss", Input), ascii_number(d.value("unclipped")))
        assert f"clip r to [{fmt(1 - eps)}, {fmt(1 + eps)}] first" in lab.readout()
        assert not solved(app)
        answers = {"unclipped": d.value("unclipped"), "clipped_ratio": d.value("clipped_ratio"),
                   "loss": d.value("loss")}
        for cell, value in answers.items():
            await type_into(pilot, lab.query_one(f"#cell-{cell}", Input), ascii_number(value))
            assert cell in lab.state()["right"]
        assert lab.query_one(DerivationView).derivation is None
        await type_into(pilot, lab.query_one("#cell-gradient", Input), "n")
        assert "Row solved" in lab.readout()
        assert [m.task for m in solved(app)] == [f"A=+{fmt(good_adv)} r={fmt(r)}"]
        working = lab.query_one(DerivationView)
        assert working.derivation.to_dict() == d.to_dict()
        assert f"min({fmt(d.value('unclipped'))}, {fmt(d.value('clipped'))})" in working.plain()
        await pilot.press("ctrl+o")
        assert lab.query_one(DerivationView).derivation is None
        await pilot.press("ctrl+o")
        assert lab.query_one(DerivationView).derivation is not None


async def test_clip_lab_working_on_request_before_solving():
    app = SimHost("lab", "clip-by-hand")
    async with app.run_test(size=(80, 24)) as pilot:
        lab = app.widget
        lab.query_one("#cell-unclipped", Input).focus()
        await pilot.press("f2")
        shown = lab.query_one(DerivationView).derivation
        assert shown is not None and shown.inputs["r"] == lab.tables[0][1][0]
        assert not solved(app)


async def test_clip_lab_enter_checks_every_filled_cell_of_the_row():
    app = SimHost("lab", "clip-by-hand")
    async with app.run_test(size=(80, 24)) as pilot:
        lab = app.widget
        d = lab.row
        values = {"unclipped": d.value("unclipped"), "clipped_ratio": d.value("clipped_ratio"),
                  "loss": d.value("loss")}
        for cell, value in values.items():
            lab.query_one(f"#cell-{cell}", Input).value = ascii_number(value)
        lab.query_one("#cell-gradient", Input).value = clip_by_hand.expected_gradient(d)[:3]
        lab.query_one("#cell-unclipped", Input).focus()
        await pilot.press("enter")  # the cursor is in the first cell; all four are checked
        await pilot.pause()
        assert lab.row_solved(), lab.readout()


async def test_esc_in_a_lab_field_leaves_the_field_not_the_chapter(tmp_path):
    from tutor.tui.app import TutorApp

    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.open_chapter(5, focus="clip-by-hand")
        await pilot.pause()
        await pilot.pause()
        assert isinstance(app.focused, Input)
        await pilot.press("escape")
        await pilot.pause()
        assert type(app.screen).__name__ == "ChapterScreen"
        assert not isinstance(app.focused, Input)
        await pilot.press("escape")  # a second esc goes home, as in the rest of the chapter
        await pilot.pause()
        assert type(app.screen).__name__ == "HomeScreen"


# --- finite differences --------------------------------------------------------------------------

async def test_finite_difference_lab_right_and_wrong():
    app = SimHost("lab", "finite-difference")
    async with app.run_test(size=(80, 24)) as pilot:
        lab = app.widget
        action, i = finite_difference.PROBLEMS[0]
        q_up, q_down = finite_difference.critic_values(action, i)
        h = finite_difference.H
        box = lab.query_one(Input)
        await type_into(pilot, box, ascii_number((q_up - q_down) / h))
        assert "divided by h" in lab.readout() and not solved(app)
        await type_into(pilot, box, ascii_number(-(q_up - q_down) / (2 * h)))
        assert "sign is flipped" in lab.readout()
        analytic = calc.action_grad(action, finite_difference.TARGET,
                                    finite_difference.CURVATURE).value("analytic")[i]
        await type_into(pilot, box, ascii_number((q_up - q_down) / (2 * h)))
        assert lab.readout().startswith("Right")
        assert abs((q_up - q_down) / (2 * h) - analytic) <= finite_difference.TOLERANCE
        assert [m.task for m in solved(app)] == [lab.tasks[0].key]
        assert lab.query_one(DerivationView).derivation.value("analytic")[i] == pytest.approx(analytic)
        await pilot.press("ctrl+n")
        assert lab.state()["index"] == 1
        action, i = finite_difference.PROBLEMS[1]
        other = calc.action_grad(action, finite_difference.TARGET,
                                 finite_difference.CURVATURE).value("analytic")[0]
        await type_into(pilot, lab.query_one(Input), ascii_number(other))
        assert "∂Q/∂a1" in lab.readout()


# --- entropy -------------------------------------------------------------------------------------

async def test_entropy_lab_value_and_temperature_tasks():
    app = SimHost("lab", "entropy")
    async with app.run_test(size=(80, 24)) as pilot:
        lab = app.widget
        p = lab.p
        assert p not in entropy_lab.TEXT_DISTRIBUTIONS and sum(p) == pytest.approx(1)
        h = -sum(x * math.log(x) for x in p)  # closed form, independent of the calculator
        assert calc.entropy(list(p)).value("entropy") == pytest.approx(h)
        box = lab.query_one(Input)
        await type_into(pilot, box, ascii_number(h / math.log(2)))
        assert "bits" in lab.readout() and not solved(app)
        await type_into(pilot, box, ascii_number(-h))
        assert "sign" in lab.readout()
        await type_into(pilot, box, ascii_number(h))
        assert lab.readout().startswith("Right")
        await pilot.press("ctrl+n")
        hs = [calc.entropy(logits=list(lab.logits), temperature=t).value("entropy")
              for t in lab.temperatures]
        hotter = str(hs.index(max(hs)) + 1)
        colder = "1" if hotter == "2" else "2"
        await type_into(pilot, lab.query_one(Input), colder)
        assert "sharpens" in lab.readout()
        await type_into(pilot, lab.query_one(Input), hotter)
        assert lab.readout().startswith("Right") and "hotter is flatter" in lab.readout()
        assert [m.task for m in solved(app)] == ["entropy", "hotter"]
        assert any(type(m).__name__ == "Tried" for m in app.messages)


async def test_lab_keys_move_between_rows_both_ways_and_wrap():
    app = SimHost("lab", "clip-by-hand")
    async with app.run_test(size=(80, 24)) as pilot:
        lab = app.widget
        assert isinstance(app.focused, Input)  # focusing the lab puts the cursor in a box
        await pilot.press("ctrl+y")
        assert lab.state()["row"] == lab.task_name(len(lab.rows) - 1)
        await pilot.press("f4", "f4")
        assert lab.state()["row"] == lab.task_name(1)
        keys = ",".join(b.key for b in type(lab).BINDINGS).split(",")
        assert "ctrl+b" not in keys and "ctrl+p" not in keys


@pytest.mark.parametrize("seed", range(40))
def test_the_entropy_lab_draws_a_case_the_chapter_does_not_work(seed):
    import random

    p, logits, temps = entropy_lab.draw_case(random.Random(seed))
    assert p not in entropy_lab.TEXT_DISTRIBUTIONS and sum(p) == pytest.approx(1)
    assert all(x > 0 for x in p) and len(set(logits)) == 3 and temps[0] != temps[1]
    assert (logits, temps) != (entropy_lab.TEXT_LOGITS, entropy_lab.TEXT_TEMPERATURES)
    lab = entropy_lab.EntropyLab(seed=seed)
    assert fmt(p) in lab.tasks[0].prompt and fmt(logits) in lab.tasks[1].prompt
    h = -sum(x * math.log(x) for x in p)
    assert lab.tasks[0].check(ascii_number(h))[0]
