"""The chapter content: it loads, every number is computed, every directive is known."""

import math
import re
from collections import Counter

import pytest

import calculators as calc
from chapters.loader import ChapterError, Option, load_chapters, parse_chapter, render_text
from tutor.runs.experiments import EXPERIMENTS
from tutor.tui.widgets.registry import LABS, SIMULATIONS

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


# Values the lecture and the chapters compute; if one appears typed into a chapter's or a quiz's
# raw text, it was not computed.
COMPUTED = ["19.8", "1.8", "2.4", "2.40", "0.394", "1.098", "0.079", "0.22", "1.60", "3.00",
            "0.0225", "0.01125", "0.1333", "0.2121", "0.0024", "1.418", "0.55535", "2.366",
            "0.02814", "0.2338", "1.711", "0.1884", "0.7258", "0.4262", "2.6", "1.3"]


def test_computed_numbers_are_never_typed_into_the_text():
    from importlib import resources

    root = resources.files("chapters")
    entries = list(root.iterdir()) + list((root / "quizzes").iterdir())
    for entry in entries:
        if not (entry.name.endswith((".md", ".toml")) and entry.name[:2].isdigit()):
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
    assert [i.questions for i in index] == [c.question_count for c in CHAPTERS]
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
            # the command applies the settings tuned for its env, as `tutor train --env` does
            assert parse_config(run.algo, settings, steps=steps, env_id=run.env) == run.config(), name


# --- fair written questions -----------------------------------------------------------------------

#: No length rank holds the right option in more than this share of the course's written
#: questions, nor in more than this many of one chapter's.
RANK_SHARE = 0.3
RANK_PER_CHAPTER = 2


def test_no_length_or_position_tells_a_written_answer():
    """Neither the length nor the slot of the right option gives it away.

    Length: rank the options of a question by length, 0 the shortest; the right option's rank is
    the number of other options strictly shorter, and a tie counts towards every rank it spans
    (so ties can only hurt). Per chapter the right option is the longest in at most 30% of the
    written questions and the shortest in at most 30%, and no rank holds it in more than two.
    Over the course no rank holds it in more than 30% of the written questions (a fair draw
    gives each of four ranks 25%), nor in less than 0.7x a fair draw's share.

    Slot: no slot holds the answer in more than a third of a chapter's questions (rounded up);
    over the course each slot holds it within 0.75x-1.25x of a fair draw's share."""
    at, ranked, fair = Counter(), Counter(), Counter()  # fair: a fair draw's share per slot or rank
    for ch in CHAPTERS:
        longest = shortest = 0
        slots = Counter(q.correct for q in ch.quiz)
        ranks = Counter()
        for q in ch.quiz:
            lengths = [len(o.text) for o in q.options]
            mine, others = lengths[q.correct], lengths[:q.correct] + lengths[q.correct + 1:]
            longest += mine >= max(others)
            shortest += mine <= min(others)
            below, tied = sum(x < mine for x in others), sum(x == mine for x in others)
            ranks.update(range(below, below + tied + 1))
            at[q.correct] += 1
            for slot in range(len(q.options)):
                fair[slot] += 1 / len(q.options)
        n = len(ch.quiz)
        assert longest <= 0.3 * n and shortest <= 0.3 * n, (ch.slug, longest, shortest, n)
        assert max(ranks.values()) <= RANK_PER_CHAPTER, (ch.slug, "length ranks", ranks, n)
        assert max(slots.values()) <= math.ceil(n / 3), (ch.slug, slots)
        ranked += ranks
    for slot, expected in fair.items():
        assert 0.75 * expected <= at[slot] <= 1.25 * expected, (slot, at, fair)
    written = sum(len(ch.quiz) for ch in CHAPTERS)
    for rank, expected in fair.items():
        assert ranked[rank] <= RANK_SHARE * written, ("length rank", rank, ranked, written)
        assert ranked[rank] >= 0.7 * expected, ("length rank", rank, ranked, fair)


def test_every_chapter_has_a_transfer_question():
    for ch in CHAPTERS:
        assert any(q.transfer for q in ch.quiz), ch.slug


# --- what the issue-16 fixes say, in numbers -----------------------------------------------------

def test_chapter_two_example_shows_two_different_kls():
    (block,) = [b for b in CHAPTERS[2].directives("derivation") if b.text == "npg"]
    d = block.derivation()
    vanilla, natural = d.value("vanilla_kl"), d.value("natural_kl")
    # F = diag(4, 0.5), g = (1, 1), α = 0.1: ½α²·gᵀFg = 0.005 × 4.5, ½α²·gᵀF⁻¹g = 0.005 × 2.25
    assert vanilla == pytest.approx(0.0225) and natural == pytest.approx(0.01125)
    text = " ".join(b.text for b in CHAPTERS[2].blocks if b.kind == "text")
    assert calc.fmt(vanilla) in text and calc.fmt(natural) in text
    assert "α = ε / ‖∇θJ‖" in text and "ε playing the part of α" not in text


def test_chapter_three_says_an_average_kl_bounds_no_single_ratio():
    text = " ".join(b.text for b in CHAPTERS[3].blocks if b.kind == "text")
    assert "keeps such weights near 1" not in text and "highest point **within that circle**" not in text
    kl = calc.kl([0.999, 0.001], [0.995, 0.005]).value("kl_pq")
    weight = calc.ratio(0.005, 0.001).value("ratio")
    assert kl < 0.01 and weight == pytest.approx(5)  # inside δ, and a single ratio of 5
    assert f"{kl:.4f}" in text and "bounds no single ratio" in text
    assert "backtracking line search" in text and "never taken" in text


def test_chapter_four_teaches_gae_and_every_ppo_knob():
    import dataclasses

    from algorithms.config.ppo import Config

    ch = CHAPTERS[4]
    text = " ".join(b.text for b in ch.blocks if b.kind == "text")
    generic = {"total_steps", "seed", "eval_every", "eval_episodes"}
    for f in dataclasses.fields(Config):
        if f.name not in generic:
            assert f"`{f.name}`" in text, f.name
    assert "tutor train ppo --knobs" in text and "RLHF" in text
    (gae,) = [b for b in ch.directives("derivation") if b.text == "returns"]
    d = gae.derivation()
    for key in ("delta_2", "delta_1", "adv_1", "adv_0"):
        assert d.step(key).display in text
    assert ("sim", "gae-lambda") in {(b.kind, b.text) for b in ch.blocks}
    loss = [b for b in ch.directives("derivation") if b.text == "ppo-loss"][0].derivation()
    assert loss.value("total") == pytest.approx(-loss.value("l_clip") + loss.value("weighted_value")
                                                - loss.value("entropy_bonus"))


def test_chapter_six_writes_its_critic_and_defines_target_networks():
    text = " ".join(b.text for b in CHAPTERS[6].blocks if b.kind == "text")
    assert "Q(s, a) = c − ½ Σᵢ kᵢ (aᵢ − a*ᵢ)²" in text and "∇aQ = k ⊙ (a* − a)" in text
    assert "**target networks**" in text and "(1 − done)" in text
    from tutor.tui.widgets.sims import action_gradient as ag

    d = calc.action_grad([0.2, -0.1], [0.5, 0.3], [2, 1])
    assert d.value("analytic") == pytest.approx([2 * 0.3, 1 * 0.4])  # k ⊙ (a* − a)
    assert len(ag.TARGET) == len(ag.CURVATURE) == 2


def test_chapter_seven_teaches_squashing_target_entropy_and_alphas_loss():
    ch = CHAPTERS[7]
    text = " ".join(b.text for b in ch.blocks if b.kind == "text")
    assert "## Soft actor-critic" in "\n".join(b.text for b in ch.blocks if b.kind == "text")
    assert "H̄ = −dim(A)" in text and "ln(1 − tanh² u)" in text
    kinds = {b.text: b for b in ch.directives("derivation")}
    squash = kinds["squash"].derivation()
    u, mu, sigma = 1.5, 0.5, 0.8
    log_n = -0.5 * ((u - mu) / sigma) ** 2 - math.log(sigma) - 0.5 * math.log(2 * math.pi)
    assert squash.value("log_pi") == pytest.approx(log_n - math.log(1 - math.tanh(u) ** 2))
    step = kinds["sac-alpha"].derivation()
    # H = −0.4 > H̄ = −1: α falls, log α ← ln 0.2 − 0.1·(H − H̄)
    assert step.value("new_alpha") == pytest.approx(0.2 * math.exp(-0.1 * 0.6))
    assert step.value("direction") == "falls"
    gaussian = kinds["entropy"].derivation()
    assert gaussian.value("entropy") == pytest.approx(0.5 * math.log(2 * math.pi * math.e * 0.25))
    assert gaussian.value("squashed_entropy") < gaussian.value("entropy")


def test_the_loose_claims_are_gone():
    from calculators.scenes import placement

    sheet = " ".join(b.text for b in CHAPTERS[9].blocks if b.kind == "text")
    assert "all aimed at overestimation" not in sheet
    assert "A hard constraint with an improvement guarantee" not in sheet
    assert "## Where to go next" in "\n".join(b.text for b in CHAPTERS[9].blocks)
    assert "baseline" not in placement("A2C").value("why")
    assert "a fixed α holds it" not in EXPERIMENTS["sac-alpha"].question
    assert "A2C" in " ".join(b.text for b in CHAPTERS[8].blocks if b.kind == "text")


def test_terms_are_defined_where_first_used():
    """nats, the KL divergence, the advantage, target networks and RLHF: each is explained in the
    first chapter whose text uses it."""
    texts = [" ".join(b.text for b in ch.blocks if b.kind == "text") for ch in CHAPTERS]
    definitions = {"nats": "unit is the **nat**", "RLHF": "reinforcement learning from human feedback",
                   "target networks": "**target networks**", "advantage": "The **advantage**"}
    for term, definition in definitions.items():
        first = next(i for i, t in enumerate(texts) if term in t or term.rstrip("s") + " " in t)
        assert definition in texts[first], (term, first)


def test_npg_command_shows_its_multiplier():
    from typer.testing import CliRunner

    from tutor.cli.main import app

    out = CliRunner().invoke(app, ["calc", "npg", "--fisher", "4,0;0,0.5", "--grad", "1,1",
                                   "--plain"]).stdout
    # gᵀFg = 4.5 and gᵀg = 2: the vanilla gain at KL = δ is √(2δ/4.5)·2
    assert "√(2 × 0.01 / 4.5) × 2 = 0.1333" in out


def test_the_coverage_table_counts_the_quizzes_and_places_every_part():
    from pathlib import Path

    table = (Path(__file__).parents[1] / "chapters" / "README.md").read_text(encoding="utf-8")
    rows = {int(line.split("|")[1]): line.split("|") for line in table.splitlines()
            if re.match(r"^\| \d \|", line)}
    assert sorted(rows) == [c.id for c in CHAPTERS]
    for ch in CHAPTERS:
        cells = rows[ch.id]
        written, transfer = len(ch.quiz), sum(q.transfer for q in ch.quiz)
        assert cells[6].strip() == f"{written} ({transfer}) + {len(ch.fresh)}", ch.slug
        for b in ch.blocks:
            if b.kind == "sim":
                assert f"`{b.text}`" in cells[4], (ch.slug, b.text)
            elif b.kind in ("lab", "code"):
                assert f"`{b.text}`" in cells[5], (ch.slug, b.text)


def test_the_code_lab_table_lists_each_placed_lab_with_its_chapter():
    """chapters/README.md has one row per code lab: every row names a lab of chapters/labs with the
    chapter its lab.toml gives, and every lab a chapter places (``::: code NAME``) has its row."""
    import tomllib
    from pathlib import Path

    root = Path(__file__).parents[1] / "chapters"
    text = (root / "README.md").read_text(encoding="utf-8")
    table = text.partition("## Code labs")[2]
    rows = {m.group(1): int(m.group(2))
            for m in re.finditer(r"^\| `([\w-]+)` \| (\d) \| (?:write|debug) \|", table, re.M)}
    assert len(rows) >= 9
    for name, chapter in rows.items():
        lab = tomllib.loads((root / "labs" / name / "lab.toml").read_text(encoding="utf-8"))
        assert lab["chapter"] == chapter, name
    for ch in CHAPTERS:
        for b in ch.directives("code"):
            assert rows.get(b.text) == ch.id, (ch.slug, b.text)
