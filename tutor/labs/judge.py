"""A lab check's results, and how each case is judged: the learner's values against the
calculators', the typical mistake a failure looks like, and how values print in the report.

Standard library only: the values come back from the sandbox as JSON (lists and numbers).
"""

from __future__ import annotations

import math
import os
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from tutor.labs.catalog import Lab
    from tutor.labs.checks import Case

#: How a parameter is shown: the chapters' symbols.
SYMBOLS = {"eps": "ε", "gamma": "γ", "lam": "λ", "delta": "δ", "alpha": "α", "sigma": "σ",
           "mu": "μ", "log_std": "log σ", "mu_next": "μ′", "logp_next": "log π′"}

#: Seconds one call of the learner's function may take (``RL_TUTOR_LAB_LIMIT`` changes it).
LIMIT = 3.0


def time_limit() -> float:
    """Seconds one call may take: ``RL_TUTOR_LAB_LIMIT``, or LIMIT."""
    try:
        return float(os.environ.get("RL_TUTOR_LAB_LIMIT", LIMIT))
    except ValueError:
        return LIMIT


#: How close a value must be to the expected one.
REL_TOL, ABS_TOL = 1e-6, 1e-9
#: How close jax.numpy (float32) must come to the same function under numpy (float64).
JAX_REL_TOL, JAX_ABS_TOL = 2e-4, 1e-5


# --- the results ----------------------------------------------------------------------------------


@dataclass
class CaseResult:
    case: Case
    status: str  # pass, fail, todo, error, timeout, skipped
    received: list | None = None
    problem: str = ""  # what is wrong, in one line
    mistake: str = ""  # the typical mistake it matches, if any
    hint: str = ""
    frames: list = field(default_factory=list)  # the learner's frames of an exception
    printed: str = ""
    candidates: list = field(default_factory=list)  # every typical mistake that explains it
    note: str = ""  # a scenario's word on what it measured (shown with the case)

    @property
    def passed(self) -> bool:
        return self.status == "pass"


@dataclass
class JaxResult:
    status: str  # pass, fail, skipped, missing
    message: str = ""
    line: int | None = None


@dataclass
class Report:
    lab: Lab
    path: Path
    results: list[CaseResult] = field(default_factory=list)
    syntax: str = ""  # a syntax error, with its line and column
    load_error: str = ""  # the file's top level raised, or a function is missing
    jax: JaxResult = field(default_factory=lambda: JaxResult("skipped"))
    seconds: float = 0.0
    source: str | None = None  # the text that was checked (None: the file could not be read)

    @property
    def passed(self) -> int:
        return sum(r.passed for r in self.results)

    @property
    def total(self) -> int:
        return len(self.results)

    @property
    def all_pass(self) -> bool:
        return bool(self.results) and self.passed == self.total and not (self.syntax or
                                                                         self.load_error)

    @property
    def solved(self) -> bool:
        """Every case passes, and the same code runs under jax.numpy."""
        return self.all_pass and self.jax.status == "pass"

    def inputs(self, case: Case) -> str:
        """A case's inputs as the chapters name them (``inputs_text``)."""
        return inputs_text(case, self.lab)

    def main_mistake(self) -> str:
        """The typical mistake most failing cases match ("" if none does)."""
        counts = Counter(r.mistake for r in self.results if r.mistake)
        return counts.most_common(1)[0][0] if counts else ""


# --- comparing values -----------------------------------------------------------------------------


def shape_of(x: Any) -> tuple[int, ...]:
    if isinstance(x, list | tuple):
        return (len(x), *(shape_of(x[0]) if x else ()))
    return ()


def flat(x: Any) -> list:
    if isinstance(x, list | tuple):
        return [v for item in x for v in flat(item)]
    return [x]


def _number(v: Any) -> float:
    return float(v) if not isinstance(v, bool) else (1.0 if v else 0.0)


def close(expected: Any, got: Any, rel: float = REL_TOL, abs_: float = ABS_TOL,
          nan_equal: bool = False) -> bool:
    """Equal shapes and every value within tolerance (bools exactly; ∞ only equals ∞)."""
    if shape_of(expected) != shape_of(got):
        return False
    for e, g in zip(flat(expected), flat(got), strict=True):
        if isinstance(e, bool):
            if _number(g) != _number(e):
                return False
            continue
        e, g = _number(e), _number(g)
        if math.isnan(e) or math.isnan(g):
            if not (nan_equal and math.isnan(e) and math.isnan(g)):
                return False
        elif not math.isclose(e, g, rel_tol=rel, abs_tol=abs_):
            return False
    return True


def finite(x: Any) -> bool:
    return all(math.isfinite(_number(v)) for v in flat(x))


def judge(lab: Lab, case: Case, event: dict[str, Any]) -> CaseResult:
    """One case's result from the sandbox's answer."""
    printed = event.get("printed", "")
    if event.get("skipped"):
        return CaseResult(case, "skipped", problem="not run: the function ran out of time on an "
                          "earlier case", printed=printed)
    error = event.get("error")
    if error is not None:
        kind = error["kind"]
        if kind == "todo":
            return CaseResult(case, "todo", problem="not written yet (the body still raises "
                              "NotImplementedError)")
        if kind == "timeout":
            where = at_line(error["frames"])
            return CaseResult(case, "timeout", problem=f"an endless loop? Stopped after "
                              f"{time_limit():g} s{where}", frames=error["frames"], printed=printed)
        result = CaseResult(case, "error", problem=error_line(error), frames=error["frames"],
                            printed=printed)
        if kind == "truth_value":
            result.hint = TRUTH_VALUE_ADVICE
        return result
    received = event["value"]
    if case.scenario and ("expected" in event or "mistakes" in event):
        # what a scenario's step should do can only be worked out where it ran
        case = replace(case, expected=tuple(event.get("expected", case.expected)),
                       mistakes={**case.mistakes, **{k: tuple(v) for k, v in
                                                     event.get("mistakes", {}).items()}})
    names = case.outputs or lab.function(case.function).returns
    problems, shape_wrong = [], False
    for name, expected, got in zip(names, case.expected, received, strict=True):
        label = f"{SYMBOLS.get(name, name)}: " if len(names) > 1 else ""
        if shape_of(expected) != shape_of(got):
            shape_wrong = True
            problems.append(f"{label}expected shape {_shape_text(expected)}, got "
                            f"{_shape_text(got)}")
        elif case.at_least and not at_least(expected, got):
            problems.append(f"{label}expected at least {show(expected)}, got {show(got)}")
        elif not case.at_least and not close(expected, got, *(case.tolerance or ())):
            problems.append(f"{label}expected {show(expected)}, got {show(got)}"
                            + (hidden_difference(expected, got, case.tolerance)
                               or difference(expected, got)))
    note = event.get("note", "")
    if not problems:
        return CaseResult(case, "pass", received, printed=printed, note=note)
    tol = case.tolerance or (REL_TOL, ABS_TOL)
    candidates = [key for key, wrong in case.mistakes.items()
                  if close(wrong, received, *tol, nan_equal=True)
                  and not close(wrong, case.expected, *tol, nan_equal=True)]
    mistake = candidates[0] if candidates else ""
    if mistake:
        hint = lab.mistakes.get(mistake, "")
    elif shape_wrong:
        hint = lab.mistakes.get("shape", "")
    elif not finite(received) and finite(case.expected):
        hint = lab.mistakes.get("non_finite", "")
    elif case.hint:
        mistake, hint = case.hint, lab.mistakes.get(case.hint, "")
    else:
        hint = ""
    return CaseResult(case, "fail", received, "; ".join(problems), mistake, hint, printed=printed,
                      candidates=candidates, note=note)


def at_least(floor: Any, got: Any) -> bool:
    """Equal shapes and every value at least its floor (nan never is)."""
    if shape_of(floor) != shape_of(got):
        return False
    return all(_number(g) >= _number(f) for f, g in zip(flat(floor), flat(got), strict=True)
               if not math.isnan(_number(f))) and all(not math.isnan(_number(g))
                                                      for g in flat(got))


def hidden_difference(expected: Any, got: Any, tolerance: tuple | None = None,
                      most: int = 3) -> str:
    """For values too long to print whole: the positions (in reading order) where they really
    differ, each with both values, so a difference past the printed part is not hidden."""
    e_flat, g_flat = flat(expected), flat(got)
    if len(e_flat) <= 8 or len(e_flat) != len(g_flat):
        return ""
    from calculators.derivation import fmt

    tol = tolerance or (REL_TOL, ABS_TOL)
    bad = [i for i, (e, g) in enumerate(zip(e_flat, g_flat, strict=True)) if not close(e, g, *tol)]
    if not bad:
        return ""
    where = "; ".join(f"[{i}] expected {fmt(_number(e_flat[i]))}, got {fmt(_number(g_flat[i]))}"
                      for i in bad[:most])
    more = f"; … {len(bad) - most} more" if len(bad) > most else ""
    return (f"; they differ at {len(bad)} of {len(e_flat)} positions (counting from 0): "
            f"{where}{more}")


def difference(expected: Any, got: Any) -> str:
    """Where two values differ beyond what ``show`` prints: " (they differ by …)", else ""."""
    if show(expected) != show(got) or not finite(expected) or not finite(got):
        return ""
    from calculators.derivation import fmt

    gaps = [_number(g) - _number(e) for e, g in zip(flat(expected), flat(got), strict=True)]
    if isinstance(expected, list | tuple):
        shown = "(" + ", ".join(fmt(d, digits=2) for d in gaps[:8]) + (
            f", … {len(gaps)} in all" if len(gaps) > 8 else "") + ")"
        return f", which print alike: got − expected = {shown}"
    return f", which print alike: got − expected = {fmt(gaps[0], digits=2)}"


def settle_mistakes(lab: Lab, results: list[CaseResult]) -> None:
    """Name one mistake for the whole file where the cases allow: the one that explains the most
    failing cases (a case where Q1′ > Q2′ cannot tell "Q1′ alone" from "the max"; the others can)
    and, of those, the one that the passing cases contradict least (a mistake that would have
    failed a case that passed is not what the file does), and give each case that mistake's hint
    when it explains that case too."""
    counts = Counter(key for r in results for key in r.candidates)
    if not counts:
        return

    def contradicted(key: str) -> int:
        tol = REL_TOL, ABS_TOL
        return sum(1 for r in results if r.passed and key in r.case.mistakes
                   and not close(r.case.mistakes[key], r.case.expected,
                                 *(r.case.tolerance or tol), nan_equal=True))

    order = list(lab.mistakes)
    best = max(counts, key=lambda k: (counts[k], -contradicted(k),
                                      -order.index(k) if k in order else 0))
    for r in results:
        if best in r.candidates and r.mistake != best:
            r.mistake, r.hint = best, lab.mistakes.get(best, r.hint)


def _shape_text(x: Any) -> str:
    s = shape_of(x)
    if not s:
        return "() (one number)"
    return f"({s[0]},)" if len(s) == 1 else "(" + ", ".join(map(str, s)) + ")"


def at_line(frames: list) -> str:
    """Where in the learner's file: ' at line 6 in f, line 2 in helper (return r.x())'."""
    if not frames:
        return ""
    *outer, (line, name, source) = frames
    chain = "".join(f"line {n} in {f}, " for n, f, _ in outer if f != "<module>")
    last = f"line {line}" + (f" in {name}" if name != "<module>" else "")
    return f" at {chain}{last}" + (f": {source}" if source else "")


def error_line(error: dict[str, Any]) -> str:
    """An exception as one line: its type and message, and the learner's line it came from."""
    where = at_line(error.get("frames", []))
    what = f"{error['type']}: {error['message']}" if error.get("type") else error["message"]
    return f"{what}{where}" if where else what


def show(value: Any, items: int = 8) -> str:
    """A value as the checks print it: numbers as the calculators format them."""
    from calculators.derivation import fmt

    if isinstance(value, list | tuple):
        parts = [show(v, items) for v in value[:items]]
        if len(value) > items:
            parts.append(f"… {len(value)} in all")
        return "(" + ", ".join(parts) + ")"
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, dict):
        if "matrix" in value:
            return f"v ↦ F·v, F = {show(value['matrix'])}"
        if "surrogate" in value:
            s = value["surrogate"]
            return (f"L(θ′) = {fmt(s.get('c', 0.0))} + gᵀd − ½dᵀHd, d = θ′ − {show(s['theta0'])}, "
                    f"g = {show(s['g'])}, H = {show(s['H'])}")
        if "kl" in value:
            s = value["kl"]
            return (f"KL(θ′) = q·(1 + {fmt(s.get('cubic', 0.0))}·√(2q)), q = ½dᵀFd, "
                    f"d = θ′ − {show(s['theta0'])}, F = {show(s['F'])}")
        critic = value.get("critic", {})
        return (f"Q(a) = {fmt(critic.get('c', 0.0))} − ½Σk(a − a*)², "
                f"a* = {show(critic.get('target'))}, k = {show(critic.get('curvature'))}")
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    return fmt(value)


def inputs_text(case: Case, lab: Lab) -> str:
    """The case's inputs in the order of the function's parameters, named as the chapters do."""
    order = [name for name, _ in lab.function(case.function).params]
    return ", ".join(f"{SYMBOLS.get(k, k)} = {show(case.args[k])}" for k in order)


#: The hint for numpy's "truth value of an array is ambiguous" (Python's own ``and``, ``or``,
#: ``if``, ``min`` or ``max`` given an array of several values).
TRUTH_VALUE_ADVICE = (
    "Python's `and`, `or`, `not`, `if`, `min` and `max` want one True/False or one number, and "
    "an array holds many. Combine conditions element by element with & and | (or "
    "xp.logical_and / xp.logical_or), choose with xp.where(condition, a, b), and take the "
    "smaller or larger of two arrays with xp.minimum(a, b) / xp.maximum(a, b).")

#: What each kind of jax.numpy failure means, and what to write instead.
JAX_ADVICE = {
    "branch": ("a Python `if` (or bool(), float(), int(), `and`/`or`) on an array: under jax.jit "
               "the values are not known while the code is traced. Write the condition as an "
               "array and choose with xp.where(condition, a, b)."),
    "in_place": ("an assignment into an array (x[i] = …): jax arrays cannot be changed in place. "
                 "Collect the values in a Python list and return xp.stack(values), or build "
                 "the array from whole-array operations."),
    "numpy_call": ("numpy called on a jax array: use xp (here jax.numpy) for every array "
                   "operation, not np."),
    "mask": ("indexing with a boolean array (x[mask]): under jax.jit the number of selected "
             "values is not known while the code is traced. Keep every value and choose with "
             "xp.where(mask, a, b)."),
}


def jax_failure(case: Case, error: dict[str, Any]) -> JaxResult:
    frames = error.get("frames") or []
    line = frames[-1][0] if frames else None
    where = ""
    if frames:
        number, _, source = frames[-1]
        where = f"line {number}" + (f" ({source})" if source else "")
    advice = JAX_ADVICE.get(error["kind"])
    if advice:
        message = f"{where}: {advice}" if where else advice
    else:
        message = f"{case.function} fails under jax.numpy: {error_line(error)}"
    return JaxResult("fail", message, line)
