"""A check's Report as lines, the same for ``tutor lab check`` and the TUI's lab screen.

Each line is (style, text); the styles are ``pass``, ``fail``, ``hint``, ``detail``, ``head``
and ``note``. One line per case; a failing case adds what was expected and what came back, and
the hint for the mistake it looks like (each hint once).

A debug lab's planted bug is the exception: its explanation names the line to fix, and the lab is
to find it from the symptom, so while the file still shows the planted behaviour the report says
so and points to the hint ladder; the explanation comes once the step is fixed ("what was
wrong"). A wrong fix (another named mistake) gets its own hint as in a write lab.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tutor.labs.judge import Report

#: A debug lab's mistake that is the bug it hands over (lab.toml ``[mistakes] planted``).
PLANTED = "planted"

MARK = {"pass": "✓", "fail": "✗", "todo": "·", "error": "✗", "timeout": "✗", "skipped": "-"}


def how_to(lab_name: str, action: str, keys: bool) -> str:
    """How the learner asks for ``action`` ("hint" or "train"): a command, or the lab screen's key."""
    if keys:
        return {"hint": "F6", "train": "F8"}[action]
    return f"`tutor lab {action} {lab_name}`"


def report_lines(report: Report, details: bool = True,
                 keys: bool = False) -> list[tuple[str, str]]:
    """The report as (style, text) lines; ``keys``: name the lab screen's keys, not commands."""
    out: list[tuple[str, str]] = []
    if report.syntax:
        out.append(("fail", f"✗ {report.path.name}: {report.syntax.splitlines()[0]}"))
        out += [("detail", line) for line in report.syntax.splitlines()[1:]]
        out.append(("note", "Nothing ran: fix the line above and check again (your file is "
                    "unchanged)."))
        return out
    if report.load_error:
        out.append(("fail", f"✗ {report.path.name}: {report.load_error}"))
        out.append(("note", "Nothing ran: fix the file and check again (it is unchanged)."))
        return out
    shown_hints: set[str] = set()
    last_problem = ("", "")
    # a function not written yet gets one line, not one per case, all saying the same
    unwritten = {f for f in {r.case.function for r in report.results}
                 if all(r.status == "todo" for r in report.results if r.case.function == f)}
    for result in report.results:
        case = result.case
        if case.function in unwritten:
            cases = sum(r.case.function == case.function for r in report.results)
            if result is next(r for r in report.results if r.case.function == case.function):
                waiting = "its check waits" if cases == 1 else f"its {cases} checks wait"
                out.append(("note", f"{MARK['todo']} {case.function}: {result.problem}; "
                                    f"{waiting} for it"))
            continue
        head = f"{MARK[result.status]} {case.function} · {case.label}"
        if result.passed:
            out.append(("pass", head))
            if result.note and details:
                out.append(("detail", f"    {result.note}"))
            continue
        if result.status in ("todo", "skipped"):
            out.append(("note", f"{head}: {result.problem}"))
            continue
        out.append(("fail", head))
        if not details:
            continue
        if result.status == "fail" and not case.scenario:
            out.append(("detail", f"    with {report.inputs(case)}"))
        if result.status != "fail" and last_problem == (case.function, result.problem):
            out.append(("detail", "    the same error as above"))
        else:
            out.append(("detail", f"    {result.problem}"))
        last_problem = (case.function, result.problem)
        if result.note:
            out.append(("detail", f"    {result.note}"))
        if result.printed:
            printed = " ".join(result.printed.split())
            out.append(("detail", f"    it printed: {printed[:120]}"))
        if result.hint and report.lab.debug and result.mistake == PLANTED:
            if PLANTED not in shown_hints:
                shown_hints.add(PLANTED)
                out.append(("hint", "    hint: still the symptom the lab describes; "
                                    f"{how_to(report.lab.name, 'hint', keys)} walks toward the line"))
        elif result.hint:
            key = result.mistake or result.hint
            if key in shown_hints:
                out.append(("hint", "    hint: the same mistake as above"))
            else:
                shown_hints.add(key)
                out.append(("hint", f"    hint: {result.hint}"))
    out += summary_lines(report, keys)
    return out


def summary_lines(report: Report, keys: bool = False) -> list[tuple[str, str]]:
    lab = report.lab
    passed, total = report.passed, report.total
    todo = sum(r.status == "todo" for r in report.results)
    out: list[tuple[str, str]] = []
    if report.all_pass and lab.debug:
        out.append(("pass", f"All {total} checks pass: the step behaves and trains. Lab solved."))
        if lab.mistakes.get(PLANTED):
            out.append(("note", f"What was wrong: {lab.mistakes[PLANTED]}"))
        if lab.trains:
            out.append(("note", f"Next: {how_to(lab.name, 'train', keys)} trains with your step "
                        f"beside the library's ({lab.trains}, same seed): the symptom is gone."))
        return out
    if report.all_pass:
        if report.jax.status == "pass":
            out.append(("pass", f"All {total} checks pass, and the code runs under jax.numpy "
                        "too. Lab solved."))
            if lab.trains:
                out.append(("note", f"Next: {how_to(lab.name, 'train', keys)} trains with your code "
                            f"beside the library's ({lab.trains}, same seed)."))
        elif report.jax.status == "fail":
            out.append(("fail", f"All {total} checks pass under numpy, but not under "
                        f"jax.numpy: {report.jax.message}"))
        else:
            note = f" ({report.jax.message})" if report.jax.message else ""
            out.append(("pass", f"All {total} checks pass under numpy; the jax.numpy check was "
                        f"skipped{note}."))
        return out
    later = [r for r in report.results if r.status == "skipped" and r.case.stage != 1]
    if todo == total:
        out.append(("note", f"Nothing written yet: open {report.path} and fill in "
                    + ", ".join(f.name for f in lab.functions) + "."))
        return out
    out.append(("head", f"{passed} of {total} checks pass."))
    if later and passed + len(later) == total:
        out.append(("note", "The short training run is left: it runs when you check without "
                    "--quick."))
    mistake = report.main_mistake()
    if mistake == PLANTED and lab.debug:
        out.append(("hint", "The step still does what the lab's symptom says: the bug is still "
                    "there."))
    elif mistake:
        first = lab.mistakes.get(mistake, mistake).split(". ")[0].rstrip(".")
        out.append(("hint", f"Most failures look like one mistake: {first}."))
    out.append(("note", f"{how_to(lab.name, 'hint', keys)} gives the next hint."))
    return out
