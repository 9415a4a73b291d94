"""The parts every algorithm's ``Config`` is made of: a documented field, its domain, and the checks.

A knob is a dataclass field whose metadata carries what a learner needs to use it: one line of
documentation, the symbol the chapters write for it (ε, γ, τ, ...), the chapter that explains it,
and the rule its values must follow. The CLI's ``--set``, the Train form and the worker all read
that same metadata, so a knob is described once, beside its default.

Standard library only: the CLI and the UI import this without jax or numpy.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

#: The most env steps one run may ask for: far more than any lesson needs, and a bound that keeps
#: a typo (``--steps 1e23``) from starting a run nobody can finish.
MAX_STEPS = 100_000_000


class ConfigError(ValueError):
    """A config value broke its rule; ``field`` names the knob, ``rule`` says what is allowed."""

    def __init__(self, field: str, rule: str) -> None:
        self.field = field
        self.rule = rule
        super().__init__(f"{field}: {rule}")


@dataclass(frozen=True)
class Domain:
    """The values a number may take: an interval (each end open or closed) or a set of choices."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] = ()

    def contains(self, value: Any) -> bool:
        if self.choices:
            return value in self.choices
        if isinstance(value, float) and not math.isfinite(value):
            return False
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            return False
        return not (self.high is not None and
                    (value > self.high or (self.high_open and value == self.high)))

    def describe(self) -> str:
        """The rule in words, e.g. "in (0, 1)", "≥ 1", "one of sgd, adam"."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        if self.low is not None and self.high is not None:
            left = "(" if self.low_open else "["
            right = ")" if self.high_open else "]"
            return f"in {left}{_num(self.low)}, {_num(self.high)}{right}"
        if self.low is not None:
            return f"{'>' if self.low_open else '≥'} {_num(self.low)}"
        if self.high is not None:
            return f"{'<' if self.high_open else '≤'} {_num(self.high)}"
        return "a finite number"


def _num(x: float) -> str:
    return f"{x:,}" if isinstance(x, int) and abs(x) >= 10_000 else f"{x:g}"


#: The domains the configs use, named for what they mean.
ANY_FINITE = Domain()
UNIT = Domain(0.0, 1.0)  # a discount, GAE's λ, a Polyak rate
OPEN_UNIT = Domain(0.0, 1.0, low_open=True, high_open=True)  # ε of the clip, a shrink factor
POSITIVE = Domain(0.0, low_open=True)  # step sizes, trust-region sizes, temperatures
NON_NEGATIVE = Domain(0.0)  # coefficients, noise scales
COUNT = Domain(1)  # sizes and counts
NON_NEGATIVE_INT = Domain(0)  # seeds, warm-up steps, cadences where 0 means "never"
STEPS = Domain(1, MAX_STEPS)
LOG_STD = Domain(-20.0, 2.0)  # a log σ: σ from 2·10⁻⁹ to e² ≈ 7.4 (beyond, exp over- or underflows)


@dataclass(frozen=True)
class Knob:
    """What a config field's metadata says about it."""

    doc: str  # one line: what the knob does
    symbol: str = ""  # how the chapters write it (ε, γ, ...)
    chapter: int | None = None  # where it is explained
    domain: Domain = ANY_FINITE  # for tuples: the rule of each item
    #: False for a knob that never reaches a compiled program (only the host-side loop reads it):
    #: runs that differ in such knobs alone share their compiled programs (``program_part``)
    program: bool = True

    def rule(self) -> str:
        return self.domain.describe()


def knob(default: Any, doc: str, *, symbol: str = "", chapter: int | None = None,
         domain: Domain = ANY_FINITE, program: bool = True) -> Any:
    """A dataclass field with its default and the knob's documentation and domain."""
    meta = {"knob": Knob(doc, symbol, chapter, domain, program)}
    return dataclasses.field(default=default, metadata=meta)


def total_steps(default: int, program: bool = True) -> Any:
    """The budget field every Config has. ``program=False`` where only the loop reads it (every
    algorithm but PPO, whose annealed α decays over the run's steps inside its update)."""
    return knob(default, "env steps to train for, over all envs together", domain=STEPS,
                program=program)


def seed() -> Any:
    """The seed field every Config has."""
    return knob(0, "seeds the networks, the action sampling, the envs and the minibatches: "
                "the same seed gives the same run", domain=NON_NEGATIVE_INT, program=False)


def eval_every(default: int) -> Any:
    return knob(default, "a deterministic evaluation every this many env steps (0: never); the "
                "best one's parameters are kept as best.npz", domain=NON_NEGATIVE_INT,
                program=False)


def eval_episodes() -> Any:
    return knob(10, "episodes per periodic evaluation", domain=COUNT, program=False)


def probe_every() -> Any:
    return knob(10, "keep a probe of every this many updates: the chapter's per-sample table on "
                "the update's own batch (tutor inspect; 0: none)", domain=NON_NEGATIVE_INT,
                program=False)


def probe_samples() -> Any:
    return knob(32, "samples of the batch each probe keeps", domain=Domain(1, 1024))


def hidden_sizes(default: tuple[int, ...] = (64, 64)) -> Any:
    return knob(default, "widths of the hidden layers of every network", domain=COUNT)


def init_log_std() -> Any:
    """The on-policy family's starting exploration for Box actions."""
    return knob(0.0, "initial log σ of a Gaussian policy (Box actions)", symbol="log σ",
                domain=LOG_STD)


def normalize_obs() -> Any:
    return knob(False, "feed the networks (s − running mean) / running std instead of s; the "
                "statistics are saved with the parameters")


def knob_of(field: dataclasses.Field) -> Knob:
    return field.metadata.get("knob") or Knob(doc="")


def program_part(config: Any) -> Any:
    """``config`` with every knob that never reaches a compiled program (``Knob.program`` False:
    the seed, the evaluation and probe cadences, and the budget where only the loop reads it) put
    back to its default: what decides the programs a run compiles (tests/test_executables.py
    lowers every algorithm to check it)."""
    neutral = {f.name: f.default for f in dataclasses.fields(config) if not knob_of(f).program}
    return dataclasses.replace(config, **neutral)


def check_fields(config: Any) -> None:
    """Check every field of ``config`` against its type and domain (call from ``__post_init__``).

    Lists are turned into tuples (``Config(hidden_sizes=[32, 32])`` from Python code is fine), and
    ints are accepted for float fields; anything else wrong raises ConfigError naming the field.
    """
    import typing

    hints = typing.get_type_hints(type(config))
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        checked = check_value(field.name, hints[field.name], knob_of(field).domain, value)
        if checked is not value:
            object.__setattr__(config, field.name, checked)


def check_value(name: str, annotation: Any, domain: Domain, value: Any) -> Any:
    """``value`` if it has the annotated type and lies in ``domain``, else ConfigError."""
    import types
    import typing

    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin in (types.UnionType, typing.Union):
        if value is None and type(None) in args:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return check_value(name, inner, domain, value)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(name, f"must be a list of numbers, not {value!r}")
        return tuple(check_value(name, args[0], domain, item) for item in value)
    if annotation is bool:
        if not isinstance(value, bool):
            raise ConfigError(name, f"must be true or false, not {value!r}")
        return value
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(name, f"must be a whole number, not {value!r}")
    elif annotation is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(name, f"must be a number, not {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(name, f"must be a finite number, not {value}")
    elif annotation is str and not isinstance(value, str):
        raise ConfigError(name, f"must be text, not {value!r}")
    if not domain.contains(value):
        raise ConfigError(name, f"must be {domain.describe()} (got {_shown(value)})")
    return value


def _shown(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else repr(value) if isinstance(value, str) else str(value)
