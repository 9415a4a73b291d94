"""How a learner's run compares with the library's on the same seed: where the curves part (the
episode, its step, both returns), how each ended (the last episodes' mean return, the final
evaluation, the goal), and what to say before training (a refusal, or a mistake that does not
show at this scale: lab.toml ``[quiet]``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

#: Episodes whose mean return stands for "where a run ended".
RECENT = 10


def _mean(values: list[float]) -> float | None:
    return sum(values) / len(values) if values else None


def final_return(run: Any) -> float | None:
    """The final deterministic evaluation's mean return of a run, if it has one."""
    evaluation = getattr(run, "eval", None)
    if isinstance(evaluation, dict) and isinstance(evaluation.get("mean_return"), int | float):
        return float(evaluation["mean_return"])
    return None


def number_text(x: float | None) -> str:
    from calculators.derivation import fmt

    return "-" if x is None else fmt(round(x, 1))


@dataclass(frozen=True)
class Comparison:
    """Where two runs' curves part, and what each returned."""

    episodes: int  # compared (the shorter run's count)
    first_difference: int | None  # index of the first episode whose return differs
    goal_steps: tuple[int | None, int | None]
    text: str
    part_step: int | None = None  # the env step of that episode (the learner's run)
    recent: tuple[float | None, float | None] = (None, None)  # mean of the last RECENT returns
    final_eval: tuple[float | None, float | None] = (None, None)  # final evaluations' returns

    @property
    def equal(self) -> bool:
        return self.episodes > 0 and self.first_difference is None

    @property
    def gap(self) -> float | None:
        """How much less the learner's run returned at its end: the final evaluations' gap, or
        (without them) the last episodes' (positive: the library's did better)."""
        for pair in (self.final_eval, self.recent):
            if pair[0] is not None and pair[1] is not None:
                return pair[0] - pair[1]
        return None


def compare(library: Any, yours: Any, checks_pass: bool = False) -> Comparison:
    """Compare two runs (their ``RunHistory``): the library's first, the learner's second.

    The text says where the curves part (the episode, its step, both returns there) and where
    each ended (the mean of the last episodes' returns, the final evaluation, the goal).
    ``checks_pass``: every check of the learner's code passed, so a late parting can be laid to
    float32 rounding; without it the text never says so.
    """
    a, b = list(library.returns.ys), list(yours.returns.ys)
    steps_b = list(getattr(yours.returns, "xs", []) or [])
    n = min(len(a), len(b))
    first = next((i for i in range(n) if a[i] != b[i]), None)
    if first is None and len(a) != len(b):
        first = n
    goals = (library.goal_step, yours.goal_step)
    recent = (_mean(a[-RECENT:]), _mean(b[-RECENT:]))
    final = (final_return(library), final_return(yours))
    goal_text = ""
    if library.threshold is not None:
        def reached(step: int | None) -> str:
            return f"at step {step:,}" if step is not None else "not reached"

        goal_text = (f" Goal {library.threshold:g}: the library's {reached(goals[0])}, yours "
                     f"{reached(goals[1])}.")
    ends = (f" Last {RECENT} episodes: the library's mean return {number_text(recent[0])}, yours "
            f"{number_text(recent[1])}.")
    if final[0] is not None or final[1] is not None:
        ends += (f" Final evaluation: the library's {number_text(final[0])}, yours "
                 f"{number_text(final[1])}.")
    part_step = None
    if n == 0:
        text = "No episode finished in either run yet, so there are no curves to compare."
    elif first is None:
        text = (f"The curves match: all {n} episode returns are equal to the library's on the "
                f"same seed.{ends}{goal_text}")
    else:
        if first < len(steps_b):
            part_step = int(steps_b[first])
        where = f" (step {part_step:,})" if part_step is not None else ""
        text = (f"The curves part at episode {first + 1} of {max(len(a), len(b))}{where}: the "
                f"library's return {a[first] if first < len(a) else '-'}, yours "
                f"{b[first] if first < len(b) else '-'}.{ends}{goal_text}")
        if first > 0 and checks_pass:
            text += (" Every check passes, so the parting is float32 rounding: under jax.jit "
                     "XLA fuses a·b + c into one rounding, so the same math in another order "
                     "differs in the last bit, and training amplifies it.")
    return Comparison(n, first, goals, text, part_step, recent, final)


def refuse_training(report, check: str | None = None) -> str:
    """Why the learner's code may not train (``""`` if it may): it does not run, a case raises or
    runs out of time, it passes no check (a write lab), or it fails under jax.numpy (which
    training needs). A debug lab's file trains as long as it runs: seeing the symptom is the
    point. ``check`` names how to check the lab where the learner is (the command line's
    `tutor lab check NAME` by default; the lab screen passes its key)."""
    check = check or f"`tutor lab check {report.lab.name}`"
    if report.syntax or report.load_error:
        first = (report.syntax or report.load_error).splitlines()[0]
        return f"Refused: your file does not run ({first}). {check} shows more."
    if any(r.status in ("error", "timeout") for r in report.results):
        return f"Refused: some cases raise or run out of time. {check} shows them."
    if report.lab.debug:
        return ""
    if report.passed == 0:
        return (f"Refused: your code passes none of the {report.total} checks, so it cannot "
                f"train anything yet. {check} says why.")
    if report.jax.status == "fail":
        return f"Refused: it does not run under jax.numpy, which training needs: {report.jax.message}"
    return ""


def quiet_notes(report) -> list[str]:
    """Before training: for each mistake the checks found in the learner's code that does not
    show in a training run at this scale, the lab's word on why (lab.toml ``[quiet]``)."""
    found = []
    for result in report.results:
        if result.mistake and result.mistake not in found:
            found.append(result.mistake)
    return [f"Your code looks like “{report.lab.mistakes[key].split('. ')[0].rstrip('.')}”. "
            f"At this scale that does not show in the curve: {report.lab.quiet[key]}"
            for key in found if key in report.lab.quiet]


def verdict(runs: list, checks_pass: bool = False) -> str:
    """The Train screen's last word on a lab's two runs (the library's first)."""
    return compare(runs[0], runs[1], checks_pass).text if len(runs) == 2 else ""


def verdict_for(report) -> Callable[[list], str]:
    """``verdict`` with what the checks said about the learner's code bound in."""
    return partial(verdict, checks_pass=bool(report.all_pass))
