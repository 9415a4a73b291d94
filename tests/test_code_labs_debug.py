"""The debug labs: each hands over a whole algorithm step with one planted bug. The planted file
(the template) runs but fails its behavioural checks, and the report says the symptom is still
there without naming the line (the explanation would give the bug away; it comes once the step
is fixed); each typical wrong fix fails with its own hint; the fixed file passes them and its
short training run reaches the env's goal (475 on the cart-pole) on the lab's seed; the CLI says
the same."""

import re

import pytest
from lab_mistakes import DEBUG_WRONG
from typer.testing import CliRunner

from tutor.cli.main import app
from tutor.labs import runner
from tutor.labs.catalog import ORDER, lab
from tutor.labs.report import report_lines

DEBUG = [name for name in ORDER if lab(name).debug]


def check_text(name, tmp_path, text, stage2=True):
    path = tmp_path / lab(name).file_name
    path.write_text(text, encoding="utf-8")
    return runner.run(lab(name), path, in_process=True, stage2=stage2)


def test_three_debug_labs_each_a_whole_step_that_runs():
    assert len(DEBUG) >= 3
    for name in DEBUG:
        the_lab = lab(name)
        assert the_lab.trains and the_lab.kind == "debug"
        template, solution = the_lab.template(), the_lab.solution()
        # one planted line: the fixed file differs from the planted one in a few lines of code
        code = [line for line in template.splitlines() if line.strip()
                and not line.strip().startswith("#")]
        fixed = [line for line in solution.splitlines() if line.strip()
                 and not line.strip().startswith("#")]
        assert len(set(code) ^ set(fixed)) <= 30, name  # docstrings and the bug
        assert "NotImplementedError" not in template


@pytest.mark.parametrize(("name", "mistake", "text"),
                         [(n, m, t) for n, items in DEBUG_WRONG.items() for m, t in items],
                         ids=[f"{n}-{m}" for n, items in DEBUG_WRONG.items() for m, _ in items])
def test_the_planted_bug_and_each_wrong_fix_fail_with_their_own_hint(name, mistake, text,
                                                                      tmp_path):
    report = check_text(name, tmp_path, text, stage2=False)
    assert not report.all_pass and not report.solved
    assert not any(r.status in ("error", "timeout") for r in report.results), [
        r.problem for r in report.results]
    shown = "\n".join(line for _, line in report_lines(report))
    if mistake == "planted":  # the symptom, not the line
        assert lab(name).mistakes["planted"] not in shown
        assert "still the symptom the lab describes" in shown and f"tutor lab hint {name}" in shown
    else:
        assert f"hint: {lab(name).mistakes[mistake]}" in shown
    assert report.main_mistake() == mistake
    # the training stage waits for the small cases
    assert report.results[-1].status == "skipped" and report.results[-1].case.stage == 2


@pytest.mark.parametrize("name", DEBUG)
def test_the_fixed_file_passes_and_trains_to_its_goal(name, tmp_path):
    report = check_text(name, tmp_path, lab(name).solution())
    failing = [(r.case.label, r.problem) for r in report.results if not r.passed]
    assert not failing
    assert report.solved
    training = report.results[-1]
    assert training.case.stage == 2 and training.case.at_least
    assert training.received[0] >= 475.0 == training.case.expected[0]
    assert "the final policy returns" in training.note
    shown = "\n".join(line for _, line in report_lines(report))
    assert f"What was wrong: {lab(name).mistakes['planted']}" in shown  # now it is told


@pytest.mark.parametrize("name", DEBUG)
def test_the_planted_file_through_the_cli(name, tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_LABS", str(tmp_path / "labs"))
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    opened = CliRunner().invoke(app, ["lab", "open", name])  # makes the planted file
    assert opened.exit_code == 0 and opened.stdout.strip().endswith(lab(name).file_name)
    assert f"The symptom: {lab(name).summary}" in opened.stderr  # told the symptom, not the line
    out = CliRunner().invoke(app, ["lab", "check", name, "--quick"])
    assert out.exit_code == 1
    assert lab(name).mistakes["planted"] not in out.output
    assert "the bug is still there" in out.output
    assert "The short training run is left" not in out.output  # the small cases fail first
    listed = CliRunner().invoke(app, ["lab", "list"]).output
    row = next(line for line in listed.splitlines() if line.split()[:1] == [name])
    assert row.split()[1] == "debug" and "checks pass" in row


FIGURE = re.compile(r"\d[\d,.]*\d|\d")


@pytest.mark.parametrize("name", DEBUG)
def test_every_figure_of_a_symptom_is_a_claim_and_its_settings_hold(name):
    """A debug lab's summary tells figures from training runs: each is a [[symptom]] claim that
    bench/lab_training.py checks on the lab's own runs; the claims on its Config hold here."""
    from tutor.labs import symptoms, training

    the_lab = lab(name)
    claims = the_lab.symptom
    assert any(c.run == "yours" and c.measure != "setting" for c in claims)
    for claim in claims:
        assert claim.says in the_lab.summary, claim.says
    told = "".join(c.says for c in claims)
    for figure in FIGURE.findall(the_lab.summary):
        assert figure in told, f"{name}: {figure!r} in the summary has no [[symptom]] claim"
    config = training.library_spec(the_lab, seed=the_lab.seed).config
    for claim in (c for c in claims if c.measure == "setting"):
        value = symptoms.measure(claim, config=config)
        assert claim.holds(value), (claim.says, value)


def test_a_symptom_entry_that_is_wrong_is_refused_with_its_place():
    from tutor.labs.catalog import parse_claims as parse

    with pytest.raises(ValueError, match="symptom.. 2: measure 'best'"):
        parse([{"says": "x", "measure": "last"}, {"says": "y", "measure": "best"}])
    with pytest.raises(ValueError, match="needs at"):
        parse([{"says": "x", "measure": "reached"}])
    with pytest.raises(ValueError, match="unexpected keyword"):
        parse([{"says": "x", "measure": "last", "mx": 3}])
