"""The chapter content: it loads, every number is computed, every directive is known."""

import math
import re

import pytest

import calculators as calc
from chapters.loader import ChapterError, Option, load_chapters, parse_chapter, render_text
from tutor.experiments import EXPERIMENTS
from tutor.widgets.registry import LABS, SIMULATIONS

CHAPTERS = load_chapters()


def test_ten_chapters_in_order():
    assert [c.id for c in CHAPTERS] == list(range(10))
    assert [c.slug for c in CHAPTERS][:3] == ["cliff", "taxonomy", "natural-gradient"]
    assert all(c.title and c.summary for c in CHAPTERS)


def test_every_directive_is_known():
    for ch in CHAPTERS:
        for block in ch.blocks:
            if block.kind == "sim":
                assert block.text in SIMULATIONS, (ch.slug, block.text)
            elif block.kind == "lab":
                assert block.text in LABS, (ch.slug, block.text)
            elif block.kind == "try":
                assert block.text in EXPERIMENTS, (ch.slug, block.text)


def test_every_simulation_and_lab_is_placed_somewhere():
    placed = {(b.kind, b.text) for ch in CHAPTERS for b in ch.blocks}
    assert {("sim", s) for s in SIMULATIONS} <= placed
    assert {("lab", s) for s in LABS} <= placed


def test_quizzes_have_at_least_two_questions_with_explanations():
    for ch in CHAPTERS:
        assert len(ch.quiz) >= 2, ch.slug
        for q in ch.quiz:
            assert 3 <= len(q.options) <= 4
            assert all(isinstance(o, Option) and o.text and o.why for o in q.options)
            assert 0 <= q.correct < len(q.options)


def test_no_reference_is_left_unresolved():
    for ch in CHAPTERS:
        for block in ch.blocks:
            assert "{{" not in block.text and "}}" not in block.text
        for q in ch.quiz:
            assert "{{" not in q.prompt
            assert all("{{" not in o.text + o.why for o in q.options)


def test_chapter_five_tables_are_the_calculators_tables():
    tables = CHAPTERS[5].directives("table")
    assert len(tables) == 2
    good, bad = (t.derivation().tables[0] for t in tables)
    assert good.rows == calc.clip_table([0.9, 1.0, 1.1, 1.2, 1.5, 2.0], 2).tables[0].rows
    assert bad.rows == calc.clip_table([1.0, 0.8, 0.5, 1.5], -2).tables[0].rows
    assert bad.rows[-1][-1] == "yes — punished!"


def test_references_render_the_calculator_value():
    assert render_text("{{ ratio new=0.99 old=0.05 }}") == "19.8"
    assert render_text("L = {{ clip r=1.5 adv=2 }}") == "L = 2.4"
    assert render_text("{{ clip r=1.5 adv=-2 @picked }}") == "unclipped"
    assert render_text("{{ entropy p=0.9,0.05,0.05 :.3f }}") == "0.394"
    assert render_text("{{ clip r=1.5 adv=-2 :.2f }}") == "−3.00"


def test_bad_reference_or_directive_fails_at_load():
    with pytest.raises(ChapterError):
        render_text("{{ clip r=1.5 }}")
    with pytest.raises(ChapterError):
        render_text("{{ nosuch x=1 }}")
    with pytest.raises(ChapterError):
        parse_chapter('+++\nid = 0\nslug = "x"\ntitle = "x"\n+++\n::: dance now\n')


def test_references_take_every_input_the_command_line_takes():
    # flags alone or as true/false, a quoted pair of Gaussians, smoothing inputs by their names
    assert render_text("{{ td3-target r=1 q1=10 q2=9 done }}") == "1"
    assert render_text("{{ td3-target r=1 q1=10 q2=9 done=false }}") == "9.91"
    assert render_text("{{ td3-target r=1 q1=10 q2=9 mu_next=0.9 z=3 @target_action }}") == "1"
    # KL(N(0,1) ‖ N(1,2)) = ln 2 + (1 + 1)/8 − ½ nats
    expected = math.log(2) + 2 / 8 - 0.5
    assert render_text('{{ kl gaussian="0,1 1,2" :.4f }}') == f"{expected:.4f}"
    assert render_text('{{ kl gaussian="0,1 1,2" bits :.4f }}') == f"{expected / math.log(2):.4f}"
    assert render_text("{{ entropy p=2,1,1 normalize bits }}") == "1.5"


def test_a_reference_with_an_unknown_input_or_a_table_without_a_sweep_fails_at_load():
    with pytest.raises(ChapterError, match="epsilon"):
        render_text("{{ clip r=1.5 adv=2 epsilon=0.1 }}")
    with pytest.raises(ChapterError, match="no table"):
        parse_chapter('+++\nid = 0\nslug = "x"\ntitle = "x"\n+++\n::: table clip r=1.5 adv=2\n')


# Values the lecture computes; if one appears typed into a chapter's raw text, it was not computed.
COMPUTED = ["19.8", "1.8", "2.4", "2.40", "0.394", "1.098", "0.079", "0.22", "1.60", "3.00"]


def test_computed_numbers_are_never_typed_into_the_text():
    from importlib import resources

    root = resources.files("chapters")
    for entry in root.iterdir():
        if not entry.name.endswith(".md"):
            continue
        raw = re.sub(r"\{\{.*?\}\}", "", entry.read_text(encoding="utf-8"), flags=re.S)
        raw = "\n".join(line for line in raw.splitlines() if not line.startswith("::: "))
        for number in COMPUTED:
            pattern = rf"(?<![\d.]){re.escape(number)}(?![\d])"
            assert not re.search(pattern, raw), f"{entry.name} types {number}"


def test_fast_index_agrees_with_the_full_load():
    from chapters.loader import chapter_index

    index = chapter_index()
    assert [(i.id, i.slug, i.title) for i in index] == [(c.id, c.slug, c.title) for c in CHAPTERS]
    assert [i.questions for i in index] == [len(c.quiz) for c in CHAPTERS]
    assert [i.parts for i in index] == [len(c.directives("sim")) + len(c.directives("lab"))
                                        for c in CHAPTERS]


def test_every_experiment_builds_a_valid_config_and_shows_its_command():
    # the chapter prints run.command(); pressing t trains run.config(): they must be one run
    import shlex

    from algorithms.config import parse_config

    for name, experiment in EXPERIMENTS.items():
        for run in experiment.runs:
            words = shlex.split(run.command())
            settings = [words[i + 1] for i, w in enumerate(words) if w == "--set"]
            steps = int(words[words.index("--steps") + 1]) if "--steps" in words else None
            assert words[2] == run.algo and words[words.index("--env") + 1] == run.env, name
            assert parse_config(run.algo, settings, steps=steps) == run.config(), name
