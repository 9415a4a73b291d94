"""The code labs, in-process: every reference solution passes every check (and runs under
jax.numpy), every typical wrong solution fails with the hint written for its mistake, and each
lab is linked from its chapter."""

import ast

import pytest
from lab_mistakes import WRONG

from chapters.loader import load_chapters
from tutor.labs import runner
from tutor.labs.catalog import ORDER, labs
from tutor.labs.checks import cases_for
from tutor.labs.report import report_lines

LABS = labs()


def check_text(lab, tmp_path, text, jax="never"):
    path = tmp_path / lab.file_name
    path.write_text(text, encoding="utf-8")
    return runner.run(lab, path, jax=jax, in_process=True)


def test_nine_labs_each_placed_in_its_chapter():
    assert len(LABS) == 9
    placed = {b.text: ch.id for ch in load_chapters() for b in ch.directives("code")}
    assert placed == {name: lab.chapter for name, lab in LABS.items()}
    # the number fill-ins stay, as warm-ups before the code of the same chapter
    for ch in load_chapters():
        kinds = [b.kind for b in ch.blocks if b.kind in ("lab", "code")]
        if "lab" in kinds and "code" in kinds:
            assert kinds.index("lab") < kinds.index("code"), ch.slug


@pytest.mark.parametrize("name", ORDER)
def test_lab_files_agree_with_the_lab(name):
    lab = LABS[name]
    for text in (lab.template(), lab.solution()):
        tree = ast.parse(text)
        defined = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
        for f in lab.functions:
            args = [a.arg for a in defined[f.name].args.args]
            assert args == ["xp", *(p for p, _ in f.params)], (name, f.name)
    # the template documents what to write; the chapter's names are its parameters
    assert all(ast.get_docstring(n) for n in ast.parse(lab.template()).body
               if isinstance(n, ast.FunctionDef))
    used = {key for case in cases_for(name) for key in case.mistakes}
    assert used <= set(lab.mistakes), used - set(lab.mistakes)
    assert len(lab.hints) >= 3 and {"shape", "non_finite"} <= set(lab.mistakes)


@pytest.mark.parametrize("name", ORDER)
def test_cases_cover_lecture_edges_and_random(name):
    cases = cases_for(name)
    labels = " ".join(c.label for c in cases)
    assert "random 1" in labels and any(c.jax for c in cases)
    # expected values are plain numbers from the calculators, never typed into the checks
    assert all(runner.finite(c.expected) or name in ("ratio-kl",) for c in cases)
    assert repr(cases) == repr(cases_for(name))  # seeded: the same every run (nan included)


@pytest.mark.parametrize("name", ORDER)
def test_reference_solution_passes_every_check_and_runs_under_jax(name, tmp_path):
    lab = LABS[name]
    report = check_text(lab, tmp_path, lab.solution(), jax="auto")
    failing = [(r.case.label, r.problem) for r in report.results if not r.passed]
    assert not failing
    assert report.jax.status == "pass", report.jax.message
    assert report.solved


@pytest.mark.parametrize(("name", "mistake", "text"),
                         [(n, m, t) for n, items in WRONG.items() for m, t in items],
                         ids=[f"{n}-{m}" for n, items in WRONG.items() for m, _ in items])
def test_typical_mistake_fails_with_its_hint(name, mistake, text, tmp_path):
    lab = LABS[name]
    report = check_text(lab, tmp_path, text)
    assert not report.all_pass
    hint = lab.mistakes[mistake]
    shown = "\n".join(line for _, line in report_lines(report))
    assert f"hint: {hint}" in shown
    if mistake != "non_finite":
        assert report.main_mistake() == mistake
    # a failing case names its inputs, the expected value and the received one
    failing = next(r for r in report.results if r.status == "fail")
    assert "expected" in failing.problem and "got" in failing.problem


def test_every_lab_has_at_least_three_recognised_mistakes():
    assert all(len(WRONG[name]) >= 3 for name in ORDER)


def test_a_failing_case_prints_inputs_expected_received(tmp_path):
    lab = LABS["clip"]
    report = check_text(lab, tmp_path, WRONG["clip"][0][1])
    lines = [line for _, line in report_lines(report)]
    i = lines.index("✗ clipped_surrogate · chapter 5, A = −2")
    assert lines[i + 1] == "    with r = (1, 0.8, 0.5, 1.5), A = (−2, −2, −2, −2), ε = 0.2"
    assert lines[i + 2] == "    expected (−2, −1.6, −1.6, −3), got (−2, −1.6, −1, −3)"
    assert lines[-1] == "`tutor lab hint clip` gives the next hint."
    assert "Most failures look like one mistake: You clipped the advantage, not the ratio." in lines


def test_jax_incompatible_but_numpy_correct_names_the_line(tmp_path):
    lab = LABS["gae"]
    text = LABS["gae"].solution().replace(
        "    advantages = []\n", "    advantages = xp.zeros_like(rewards)\n").replace(
        "        advantages.append(running)\n", "        advantages[t] = running\n").replace(
        "    advantages = xp.stack(advantages[::-1])\n", "")
    report = check_text(lab, tmp_path, text, jax="auto")
    assert report.all_pass and report.jax.status == "fail"
    line = text.splitlines().index("        advantages[t] = running") + 1
    assert report.jax.line == line
    assert report.jax.message.startswith(f"line {line} (advantages[t] = running): an assignment "
                                         "into an array")
    assert "Traceback" not in report.jax.message


def test_python_if_on_an_array_under_jax(tmp_path):
    lab = LABS["td3-target"]
    text = '''
def td3_target(xp, r, gamma, done, q1, q2):
    return r + gamma * (1 - done) * xp.minimum(q1, q2)


def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):
    noise = sigma * z
    if (noise > c).any() or (noise < -c).any():
        noise = xp.clip(noise, -c, c)
    return xp.clip(mu_next + noise, low, high)
'''
    report = check_text(lab, tmp_path, text, jax="auto")
    assert report.all_pass and report.jax.status == "fail"
    assert report.jax.line == 8 and "a Python `if`" in report.jax.message
    assert "xp.where" in report.jax.message


def test_syntax_error_gives_line_and_column(tmp_path):
    lab = LABS["clip"]
    report = check_text(lab, tmp_path, "def clipped_surrogate(xp, r, A, eps):\n    return (r\n")
    assert report.syntax.startswith("SyntaxError at line 2, column 12:")
    assert not report.results and "Nothing ran" in report_lines(report)[-1][1]


def test_an_exception_shows_the_learners_frames_only(tmp_path):
    lab = LABS["clip"]
    text = ("def helper(r):\n    return r.nope()\n\n\n"
            "def clipped_surrogate(xp, r, A, eps):\n    return helper(r) * A\n\n\n"
            "def zero_gradient(xp, r, A, eps):\n    return A == 0\n")
    report = check_text(lab, tmp_path, text)
    first = report.results[0]
    assert first.status == "error"
    assert first.problem == ("AttributeError: 'numpy.ndarray' object has no attribute 'nope' at "
                             "line 6 in clipped_surrogate, line 2 in helper: return r.nope()")
    assert "site-packages" not in "\n".join(line for _, line in report_lines(report))
