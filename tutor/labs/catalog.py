"""The code labs as data: each is a folder ``chapters/labs/NAME/`` (see its README.md).

Two kinds share one runner. A *write* lab hands over stubs that state a contract and asks for
the bodies; a *debug* lab hands over a whole, runnable algorithm step with one planted bug and
tells its symptom (its ``summary``), and its checks watch what the step does.

Standard library only: ``tutor lab list`` reads this and nothing heavier.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from typing import Any

#: The labs in the order the chapters reach them.
ORDER = ("npg-step", "policy-gradient", "ratio-kl", "cg", "line-search", "gae", "debug-gae",
         "ppo-loss", "debug-ppo", "clip", "action-grad", "td3-target", "twin-critic",
         "soft-target", "squashed-logp", "sac-alpha", "debug-sac")
#: What each parameter kind is in the checks: an array, a float, an int, a function, or (a debug
#: lab's step) an object of the library's own that the checks build in the sandbox.
KINDS = ("array", "float", "int", "function", "object")
#: The two kinds of lab.
LAB_KINDS = ("write", "debug")


class LabError(ValueError):
    """A lab's files are malformed (a packaging error, caught by the tests)."""


@dataclass(frozen=True)
class Function:
    """One function the learner writes: its name, parameters (name, kind) and outputs."""

    name: str
    params: tuple[tuple[str, str], ...]
    returns: tuple[str, ...]

    def signature(self) -> str:
        return f"{self.name}(xp, {', '.join(name for name, _ in self.params)})"


@dataclass(frozen=True)
class Lab:
    """One lab. ``hints`` is the ladder's words: (1) the idea, (2) the chapter's formula in the
    lecture's notation; ``worked`` is a calculator line (``tutor calc``'s, in the chapters'
    syntax) whose derivation is the third rung; the fourth is the solution, asked for twice.
    ``quiet`` says, for a mistake that does not show in a training run at this scale, why."""

    name: str
    title: str
    chapter: int
    summary: str  # for a debug lab: the symptom the learner is told
    functions: tuple[Function, ...]
    hints: tuple[str, ...]
    mistakes: dict[str, str]
    trains: str = ""  # the algorithm whose library function this lab's code can replace
    kind: str = "write"
    worked: str = ""
    quiet: dict[str, str] = field(default_factory=dict)
    env: str = ""  # the env its runs train on ("" = the algorithm family's usual cart-pole)
    steps: int | None = None  # the budget of `tutor lab train` (None: the Config's)
    seed: int = 0  # the seed `tutor lab train` uses when none is given
    settings: tuple[str, ...] = ()  # Config settings both runs train with ("num_steps=32")
    #: a debug lab's summary, figure by figure (lab.toml's [[symptom]]; ``tutor.labs.symptoms``)
    symptom: tuple[Claim, ...] = ()

    @property
    def debug(self) -> bool:
        return self.kind == "debug"

    @property
    def check_wait(self) -> str:
        """How long a debug lab's check takes, its short training run included, in words: the
        on-policy ones train a cart-pole PPO in seconds, the off-policy ones a SAC in about half
        a minute (measured with `tutor lab check` on this project's 2-core machine: 4–10 s and
        26–29 s, with and without a warm compilation cache)."""
        from algorithms.interface import family_of

        if self.trains and family_of(self.trains) == "off-policy":
            return "about half a minute"
        return "several seconds"

    @property
    def ladder_length(self) -> int:
        """Rungs before the solution: the words, and the worked case if there is one."""
        return len(self.hints) + (1 if self.worked else 0)

    def function(self, name: str) -> Function:
        for f in self.functions:
            if f.name == name:
                return f
        raise KeyError(name)

    def _text(self, file: str) -> str:
        return (resources.files("chapters") / "labs" / self.name / file).read_text(encoding="utf-8")

    def template(self) -> str:
        return self._text("template.py")

    def solution(self) -> str:
        return self._text("solution.py")

    @property
    def file_name(self) -> str:
        """The learner's file: a valid module name, so editors and linters treat it as Python."""
        return self.name.replace("-", "_") + ".py"


#: What a [[symptom]] claim can measure (``tutor.labs.symptoms`` says how) and on which run.
MEASURES = ("peak", "last", "final", "reached", "metric", "setting")
RUNS = ("yours", "library")


@dataclass(frozen=True)
class Claim:
    """One figure of a debug lab's summary: the phrase, which run, what is measured, the range."""

    says: str
    measure: str
    run: str = "yours"  # the planted file's run, or the library's
    min: float = -math.inf
    max: float = math.inf
    before: int | None = None  # peak: only episodes that end by this step
    at: float | None = None  # reached: the mean return to reach
    metric: str = ""  # metric: its name
    setting: str = ""  # setting: the Config field

    def holds(self, value: float | None) -> bool:
        return value is not None and self.min <= value <= self.max

    def range_text(self) -> str:
        if self.min == -math.inf:
            return f"at most {self.max:g}"
        if self.max == math.inf:
            return f"at least {self.min:g}"
        return f"{self.min:g} to {self.max:g}"


def parse_claims(entries: list[dict[str, Any]]) -> tuple[Claim, ...]:
    """lab.toml's ``[[symptom]]`` entries as claims (ValueError naming the entry if one is wrong)."""
    claims = []
    for i, entry in enumerate(entries):
        try:
            claim = Claim(**entry)
        except TypeError as exc:
            raise ValueError(f"[[symptom]] {i + 1}: {exc}") from exc
        if claim.measure not in MEASURES:
            raise ValueError(f"[[symptom]] {i + 1}: measure {claim.measure!r} is not one of {MEASURES}")
        if claim.run not in RUNS:
            raise ValueError(f"[[symptom]] {i + 1}: run {claim.run!r} is not one of {RUNS}")
        if claim.measure == "reached" and claim.at is None:
            raise ValueError(f"[[symptom]] {i + 1}: measure 'reached' needs at")
        if claim.measure in ("metric", "setting") and not (claim.metric or claim.setting):
            raise ValueError(f"[[symptom]] {i + 1}: measure {claim.measure!r} needs its name")
        claims.append(claim)
    return tuple(claims)


def _read(name: str) -> Lab:
    folder = resources.files("chapters") / "labs" / name
    try:
        data = tomllib.loads((folder / "lab.toml").read_text(encoding="utf-8"))
        functions = []
        for fname, spec in data["functions"].items():
            params = tuple((p, k) for p, k in spec["params"].items())
            bad = [k for _, k in params if k not in KINDS]
            if bad:
                raise LabError(f"lab {name}: {fname} has a parameter of unknown kind {bad[0]!r}")
            functions.append(Function(fname, params, tuple(spec["returns"])))
        kind = data.get("kind", "write")
        if kind not in LAB_KINDS:
            raise LabError(f"lab {name}: kind {kind!r} is not one of {', '.join(LAB_KINDS)}")
        quiet = dict(data.get("quiet", {}))
        unknown = set(quiet) - set(data.get("mistakes", {}))
        if unknown:
            raise LabError(f"lab {name}: [quiet] names no mistake {sorted(unknown)[0]!r}")
        steps = data.get("steps")
        try:
            symptom = parse_claims(list(data.get("symptom", [])))
        except ValueError as exc:
            raise LabError(f"lab {name}: {exc}") from exc
        return Lab(name, data["title"], int(data["chapter"]), data["summary"], tuple(functions),
                   tuple(data["hints"]["ladder"]), dict(data.get("mistakes", {})),
                   data.get("trains", ""), kind, data["hints"].get("worked", ""), quiet,
                   data.get("env", ""), int(steps) if steps is not None else None,
                   int(data.get("seed", 0)), tuple(data.get("settings", ())), symptom)
    except (OSError, KeyError, tomllib.TOMLDecodeError) as exc:
        raise LabError(f"lab {name}: {exc.__class__.__name__}: {exc}") from exc


@cache
def labs() -> dict[str, Lab]:
    """Every lab by name, in ``ORDER``."""
    return {name: _read(name) for name in ORDER}


def lab(name: str) -> Lab:
    """The lab called ``name``; a KeyError's message lists the real ones."""
    try:
        return labs()[name]
    except KeyError:
        raise KeyError(f"no code lab {name!r}; the labs are: {', '.join(ORDER)}") from None
