"""The cases of every code lab: inputs, the expected outputs from ``calculators``, and what each
typical mistake would return on the same inputs, so a wrong answer can be matched to its hint.

Each lab has a module here named after it (``td3-target`` → ``td3_target.py``) with a function
``cases() -> list[Case]``. Values are plain Python (floats, nested lists, bools) so they travel
to the sandbox as JSON; a ``function`` parameter is a small description the sandbox turns into
a callable (``{"matrix": F}`` is v ↦ F·v, ``{"critic": {...}}`` a quadratic critic). Seeded
random cases use ``random.Random(f"{lab}:{i}")``, the same every run.

Standard library only.
"""

from __future__ import annotations

import importlib
import math
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

#: How many seeded random cases each function gets.
RANDOM_CASES = 3


@dataclass(frozen=True)
class Case:
    """One call of one of the lab's functions, what it should return, and what mistakes return.

    ``expected`` and each mistake's value hold one entry per output of the function. ``jax``
    marks the cases also run under jax.numpy (ordinary ones: no edge of the float range).

    A debug lab's case is a *scenario*: ``scenario`` names a function ("module:function") that
    the sandbox calls with the learner's module and ``args``; it runs the learner's step on
    inputs it builds there and returns what the step did (its outputs, and where they can only
    be known in the sandbox, the expected value). ``at_least`` makes each expected number a
    floor instead of a value to match (a training run's return); ``stage`` 2 runs only once every
    stage-1 case passes; ``limit`` gives such a case more seconds than one call; ``hint`` is the
    mistake whose hint a failure gets when no mistake model explains it; ``outputs`` names what a
    scenario returns.
    """

    function: str
    label: str
    args: dict[str, Any]
    expected: tuple
    mistakes: dict[str, tuple] = field(default_factory=dict)
    jax: bool = False
    scenario: str = ""
    at_least: bool = False
    stage: int = 1
    limit: float | None = None
    hint: str = ""
    outputs: tuple[str, ...] = ()  # a scenario's outputs' names (a function's are in lab.toml)
    tolerance: tuple[float, float] | None = None  # (relative, absolute), if not the runner's


Model = Callable[[dict[str, Any]], Any]


def make(function: str, label: str, args: dict[str, Any], expected: Model,
         mistakes: dict[str, Model], jax: bool = False) -> Case:
    """A case whose expected value and mistake values are computed from ``args``.

    A model returns one output or a tuple of outputs; a mistake model that cannot be computed on
    these inputs (a math domain error, say) is left out of this case.
    """
    def outputs(model: Model) -> tuple:
        value = model(args)
        return value if isinstance(value, tuple) else (value,)

    wrong = {}
    for key, model in mistakes.items():
        try:
            wrong[key] = outputs(model)
        except (ArithmeticError, ValueError):
            continue
    return Case(function, label, args, outputs(expected), wrong, jax)


def rng(lab: str, i: int) -> random.Random:
    return random.Random(f"{lab}:{i}")


def each(f: Callable[..., Any], *arrays: Any) -> Any:
    """``f`` applied element by element over equally shaped nested lists (scalars broadcast)."""
    lists = [a for a in arrays if isinstance(a, list)]
    if not lists:
        return f(*arrays)
    n = len(lists[0])
    return [each(f, *(a[i] if isinstance(a, list) else a for a in arrays)) for i in range(n)]


def rows(f: Callable[..., Any], *arrays: Any) -> Any:
    """``f`` applied to each last-axis row of equally shaped nested lists ([n] or [batch, n])."""
    if arrays and isinstance(arrays[0], list) and arrays[0] and isinstance(arrays[0][0], list):
        return [rows(f, *(a[i] for a in arrays)) for i in range(len(arrays[0]))]
    return f(*arrays)


def clamp(x: float, lo: float, hi: float) -> float:
    """min(max(x, lo), hi). (Not named clip: the `clip` lab's module is a sibling.)"""
    return min(max(x, lo), hi)


def dot(u: Sequence[float], v: Sequence[float]) -> float:
    return math.fsum(a * b for a, b in zip(u, v, strict=True))


def matvec(m: Sequence[Sequence[float]], v: Sequence[float]) -> list[float]:
    return [dot(row, v) for row in m]


def scenario(function: str, label: str, run: str, args: dict[str, Any] | None = None,
             expected: tuple = (), **options: Any) -> Case:
    """A debug lab's case: ``run`` ("module:function") is called in the sandbox with the learner's
    module and ``args`` (see ``Case``)."""
    return Case(function, label, dict(args or {}), tuple(expected), scenario=run, **options)


def cases_for(lab_name: str) -> list[Case]:
    module = importlib.import_module(f"tutor.labs.checks.{lab_name.replace('-', '_')}")
    return module.cases()
