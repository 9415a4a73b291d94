"""The code labs, in-process: every reference solution passes every check (and runs under
jax.numpy), every typical wrong solution fails with the hint written for its mistake, no template
carries its solution's answer, the hint ladder climbs from words to the formula to a worked case,
and each lab placed in a chapter is in its own."""

import ast
import io
import re
import tokenize

import pytest
from lab_mistakes import WRONG

from calculators.registry import calculator, parse_line
from chapters.loader import load_chapters
from tutor.labs import judge, runner
from tutor.labs.catalog import LAB_KINDS, ORDER, labs
from tutor.labs.checks import cases_for
from tutor.labs.hints import rung, rungs
from tutor.labs.report import report_lines

LABS = labs()
WRITE = [name for name in ORDER if not LABS[name].debug]
DEBUG = [name for name in ORDER if LABS[name].debug]


def check_text(lab, tmp_path, text, jax="never"):
    path = tmp_path / lab.file_name
    path.write_text(text, encoding="utf-8")
    return runner.run(lab, path, jax=jax, in_process=True)


def test_fourteen_write_labs_and_three_debug_labs():
    assert len(WRITE) >= 14 and len(DEBUG) >= 3
    assert {lab.kind for lab in LABS.values()} == set(LAB_KINDS)
    # the nine labs of issue 15 stay where the chapters placed them; a lab placed in a chapter
    # is placed in its own (the chapters' owner places the new ones, see chapters/labs/README.md)
    placed = {b.text: ch.id for ch in load_chapters() for b in ch.directives("code")}
    assert {"npg-step", "ratio-kl", "cg", "gae", "clip", "action-grad", "td3-target",
            "soft-target", "squashed-logp"} <= set(placed)
    assert all(LABS[name].chapter == chapter for name, chapter in placed.items())
    # the number fill-ins stay, as warm-ups before the code of the same chapter
    for ch in load_chapters():
        kinds = [b.kind for b in ch.blocks if b.kind in ("lab", "code")]
        if "lab" in kinds and "code" in kinds:
            assert kinds.index("lab") < kinds.index("code"), ch.slug
    assert [lab.chapter for lab in LABS.values()] == sorted(lab.chapter for lab in LABS.values())


@pytest.mark.parametrize("name", ORDER)
def test_lab_files_agree_with_the_lab(name):
    lab = LABS[name]
    for text in (lab.template(), lab.solution()):
        tree = ast.parse(text)
        defined = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
        for f in lab.functions:
            args = [a.arg for a in defined[f.name].args.args]
            expected = [p for p, _ in f.params]
            assert args == (expected if lab.debug else ["xp", *expected]), (name, f.name)
    # the template documents what to write; the chapter's names are its parameters
    assert all(ast.get_docstring(n) for n in ast.parse(lab.template()).body
               if isinstance(n, ast.FunctionDef))
    used = {key for case in cases_for(name) for key in case.mistakes} | {
        case.hint for case in cases_for(name) if case.hint}
    assert used <= set(lab.mistakes), used - set(lab.mistakes)
    if lab.debug:
        assert all(k == "object" for f in lab.functions for _, k in f.params)
        assert lab.trains and "planted" in lab.mistakes
    else:
        assert {"shape", "non_finite"} <= set(lab.mistakes)


@pytest.mark.parametrize("name", ORDER)
def test_the_hint_ladder_climbs_from_words_to_a_worked_case(name):
    """(1) the idea in words, (2) the chapter's formula in the lecture's notation, (3) a case
    worked by the calculator; the solution is the fourth, asked for twice (test_code_labs_cli)."""
    lab = LABS[name]
    assert len(lab.hints) == 2 and rungs(lab) == 3
    idea, formula = lab.hints
    assert re.match(r"Chapter \d", formula)  # the chapter that derives it
    assert ("=" in formula or "≈" in formula) and "=" not in idea
    worked = rung(lab, 3)
    calc_name, args = parse_line(lab.worked)
    derivation = calculator(calc_name).run(args)
    assert derivation.to_plain() in worked
    assert f"tutor calc {calc_name}" in worked
    with pytest.raises(IndexError):
        rung(lab, 4)


# --- the template states the contract, never the answer ------------------------------------------

#: What the chapters write for what Python spells out: symbols, operators, functions.
UNICODE = {"−": "-", "·": "*", "×": "*", "÷": "/", "√": " sqrt ", "Σ": " sum ", "∑": " sum ",
           "²": "**2", "′": "", "ᵀ": "", "⁻¹": "", "ln": "log", "γ": "gamma", "λ": "lam",
           "ε": "eps", "σ": "sigma", "α": "alpha", "δ": "delta", "μ": "mu", "π": "pi",
           "θ": "theta", "Â": "A", "ã": "a", "≤": "<=", "≥": ">="}
#: Function names that mean the same operation.
SAME = {"minimum": "min", "maximum": "max", "amin": "min", "amax": "max", "logaddexp": "softplus",
        "mean": "mean", "average": "mean"}
#: The operations a formula is made of: every other name is an operand.
OPS = {"+", "-", "/", "**", "min", "max", "clip", "exp", "log", "sqrt", "sum", "tanh",
       "softplus", "mean", "std", "where", "solve", "abs"}


def math_tokens(text: str) -> list[str]:
    """``text`` (Python or the chapters' notation) as a list of operators, function names and
    operands; ``xp.`` prefixes gone, names unified (SAME), unicode spelled as Python."""
    for symbol, ascii_ in UNICODE.items():
        text = text.replace(symbol, f" {ascii_} " if ascii_.isalpha() else ascii_)
    out = []
    for word in re.findall(r"\*\*|[A-Za-z_][A-Za-z_0-9]*|\d+(?:\.\d*)?|[-+/*()<>=,]", text):
        if word in ("xp", "np", "jnp", "math"):
            continue
        out.append(SAME.get(word, word))
    return out


def operations(tokens: list[str]) -> dict[str, int]:
    """How many times each operation occurs (multiplication does not count: the chapters leave
    it unwritten as often as not)."""
    counts: dict[str, int] = {}
    for token in tokens:
        if token in OPS:
            counts[token] = counts.get(token, 0) + 1
    return counts


def key_expressions(solution: str) -> list[tuple[str, dict[str, int]]]:
    """Each assignment and return of the solution's functions whose value is a formula of three
    operations or more: (its source, its operations)."""
    out = []
    for node in ast.walk(ast.parse(solution)):
        if isinstance(node, ast.Assign | ast.AugAssign | ast.Return) and node.value is not None:
            source = ast.unparse(node.value)
            ops = operations(math_tokens(source))
            if sum(ops.values()) >= 3:
                out.append((source, ops))
    return out


def template_lines(template: str) -> list[str]:
    """Every line of the template's docstrings, comments and code."""
    lines = []
    for node in ast.walk(ast.parse(template)):
        if isinstance(node, ast.Module | ast.FunctionDef) and ast.get_docstring(node):
            lines += ast.get_docstring(node).splitlines()
    for token in tokenize.generate_tokens(io.StringIO(template).readline):
        if token.type == tokenize.COMMENT:
            lines.append(token.string)
    body = [ln for ln in template.splitlines() if ln.strip() and not ln.strip().startswith("#")]
    return lines + body


def contains(line_ops: dict[str, int], ops: dict[str, int]) -> bool:
    return all(line_ops.get(op, 0) >= n for op, n in ops.items())


def answers_in(lab) -> list[str]:
    """The template lines that carry the solution's key expression or the chapter's formula of
    the hint ladder: the same operations, or the formula's own tokens in a row."""
    found = []
    lines = template_lines(lab.template())
    for source, ops in key_expressions(lab.solution()):
        for line in lines:
            if contains(operations(math_tokens(line)), ops):
                found.append(f"{line.strip()!r} holds the operations of {source!r}")
    formula = lab.hints[1]
    for part in re.split(r"[,;:]\s|\band\b|\bwith\b", formula.partition(":")[2]):
        if "=" not in part:
            continue
        rhs = math_tokens(part.rpartition("=")[2].strip(" ."))
        if sum(operations(rhs).values()) < 2:
            continue
        stream = math_tokens(" ".join(lines))
        n = len(rhs)
        if any(stream[i:i + n] == rhs for i in range(len(stream) - n + 1)):
            found.append(f"the template writes the chapter's formula {part.strip()!r}")
    return found


@pytest.mark.parametrize("name", WRITE)
def test_no_template_holds_its_answer(name):
    assert answers_in(LABS[name]) == []


def test_the_answer_check_finds_a_formula_in_a_docstring():
    """The check itself: issue 22's templates (gae's δ and Â lines, td3-target's smoothing and
    target, squashed-logp's log π) stated their formulas; each is found."""
    from dataclasses import replace

    lines = {
        "gae": "      δt = rt + γ(1 − terminatedt)·V(st+1) − V(st)\n"
               "      Ât = δt + γλ(1 − terminatedt)(1 − truncatedt)·Ât+1\n",
        "td3-target": "        ã = clip(μ′(s′) + clip(σ·z, −c, c), low, high)\n"
                      "    y = r + γ(1 − d)·min(Q1′(s′, ã), Q2′(s′, ã)) for every sample.\n",
        "squashed-logp": "        log π(a) = Σᵢ [log N(uᵢ; μᵢ, σᵢ²) − ln(1 − tanh² uᵢ)]\n",
        "clip": "    L = min(r·A, clip(r, 1 − ε, 1 + ε)·A) for every sample.\n",
    }
    for name, text in lines.items():
        lab = LABS[name]
        template = lab.template().replace('    """', '    """' + text.replace("\\", ""), 1)
        stale = replace(lab, name=lab.name)
        object.__setattr__(stale, "template", lambda t=template: t)
        assert answers_in(stale), name


# --- the checks -----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", WRITE)
def test_cases_cover_lecture_edges_and_random(name):
    cases = cases_for(name)
    labels = " ".join(c.label for c in cases)
    assert "random 1" in labels and any(c.jax for c in cases)
    # expected values are plain numbers from the calculators, never typed into the checks
    assert all(judge.finite(c.expected) or name in ("ratio-kl",) for c in cases)
    assert repr(cases) == repr(cases_for(name))  # seeded: the same every run (nan included)


@pytest.mark.parametrize("name", WRITE)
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
    from lab_mistakes import DEBUG_WRONG

    assert all(len(WRONG[name]) >= 3 for name in WRITE)
    assert all(len(DEBUG_WRONG[name]) >= 3 for name in DEBUG)


def test_a_failing_case_prints_inputs_expected_received(tmp_path):
    lab = LABS["clip"]
    report = check_text(lab, tmp_path, WRONG["clip"][0][1])
    lines = [line for _, line in report_lines(report)]
    i = lines.index("✗ clipped_surrogate · chapter 5, A = −2")
    assert lines[i + 1] == "    with r = (1, 0.8, 0.5, 1.5), A = (−2, −2, −2, −2), ε = 0.2"
    assert lines[i + 2] == "    expected (−2, −1.6, −1.6, −3), got (−2, −1.6, −1, −3)"
    assert lines[-1] == "`tutor lab hint clip` gives the next hint."
    assert "Most failures look like one mistake: You clipped the advantage, not the ratio." in lines


def test_values_that_print_alike_show_their_difference(tmp_path):
    """Steepest descent after n steps lands within 4 digits of F⁻¹g on a well-conditioned F: the
    line says how far apart the two vectors are, not only two equal-looking ones."""
    lab = LABS["cg"]
    text = lab.solution().replace("        p = r + (rr_new / (rr + 1e-20)) * p\n",
                                  "        p = r + 0.999 * (rr_new / (rr + 1e-20)) * p\n")
    report = check_text(lab, tmp_path, text)
    alike = [r.problem for r in report.results if r.status == "fail" and "print alike" in r.problem]
    assert alike
    shown, _, gaps = alike[0].partition(", which print alike: got − expected = ")
    got, expected = shown.removeprefix("expected ").split(", got ")
    assert got == expected and gaps.startswith("(") and any(c.isdigit() for c in gaps)


@pytest.mark.parametrize(("name", "text", "named"), [
    ("clip", "def clipped_surrogate(xp, r, A, eps):\n    return min(r * A, xp.clip(r, 1 - eps, "
             "1 + eps) * A)\n\n\ndef zero_gradient(xp, r, A, eps):\n    return A == 0\n", "min"),
    ("clip", "def clipped_surrogate(xp, r, A, eps):\n    return r * A\n\n\n"
             "def zero_gradient(xp, r, A, eps):\n    return (A > 0 and r > 1 + eps) or A == 0\n",
     "and"),
    ("td3-target", "def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):\n"
                   "    if sigma * z > c:\n        return mu_next + c\n    return mu_next\n\n\n"
                   "def td3_target(xp, r, gamma, done, q1, q2):\n    return r\n", "if"),
])
def test_python_and_if_min_on_an_array_get_a_hint_not_numpy_s_error(name, text, named,
                                                                     tmp_path):
    report = check_text(LABS[name], tmp_path, text)
    errors = [r for r in report.results if r.status == "error"]
    assert errors and all("truth value of an array" in r.problem for r in errors)
    assert errors[0].hint == judge.TRUTH_VALUE_ADVICE
    shown = "\n".join(line for _, line in report_lines(report))
    assert f"hint: {judge.TRUTH_VALUE_ADVICE}" in shown
    assert all(word in judge.TRUTH_VALUE_ADVICE for word in (
        "xp.logical_and", "xp.where", "xp.minimum", f"`{named}`"))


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


def test_the_checks_fixed_in_review():
    """gae's cases without an episode end keep next_values[t] = values[t+1], so a values[t+1]
    solution is not told it is wrong there; td3-target has a case where clipping the noise to the
    box gives a third answer, so that mistake can be named."""
    for case in cases_for("gae"):
        a = case.args
        if isinstance(a["rewards"][0], list):
            continue
        for t in range(len(a["rewards"]) - 1):
            if not (a["terminated"][t] or a["truncated"][t]):
                assert a["next_values"][t] == a["values"][t + 1], (case.label, t)
    named = [c for c in cases_for("td3-target") if "clip_noise_to_box" in c.mistakes
             and c.mistakes["clip_noise_to_box"] != c.expected
             and c.mistakes["clip_noise_to_box"] != c.mistakes["noise_not_clipped"]]
    assert named


def test_every_named_mistake_of_a_lab_that_trains_has_a_file_to_train():
    """bench/lab_training.py trains each named mistake beside the library (bench/RESULTS.md):
    each has a learner-style file; a mistake that does not show says why in [quiet]."""
    from lab_mistakes import DEBUG_WRONG

    for name, lab in LABS.items():
        if not lab.trains:
            continue
        files = {m for m, _ in (DEBUG_WRONG if lab.debug else WRONG)[name]}
        assert set(lab.mistakes) - {"shape", "non_finite"} == files, name
        assert set(lab.quiet) <= files, name
        assert all(len(why) > 40 for why in lab.quiet.values()), name


def test_a_difference_past_the_printed_part_is_named_by_position():
    # 32 advantages print as their first 8: a wrong last one must not read "expected X, got X"
    expected = [1.0] * 32
    got = [1.0] * 31 + [2.5]
    text = judge.hidden_difference(expected, got)
    assert text == "; they differ at 1 of 32 positions (counting from 0): [31] expected 1, got 2.5"
    assert judge.hidden_difference(expected, expected) == ""
    assert judge.hidden_difference([1.0, 2.0], [1.0, 3.0]) == ""  # printed whole already


def test_every_lab_has_its_card_in_its_chapter():
    # a lab not placed in a chapter is reachable from the CLI only: the TUI's learner never meets it
    from chapters.loader import load_chapters

    placed = {}
    for chapter in load_chapters():
        for block in chapter.blocks:
            if block.kind == "code":
                assert block.text not in placed, f"{block.text} is placed twice"
                placed[block.text] = chapter.id
    assert placed == {name: lab.chapter for name, lab in labs().items()}
