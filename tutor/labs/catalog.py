"""The code labs as data: each is a folder ``chapters/labs/NAME/`` (see its README.md).

Standard library only: ``tutor lab list`` reads this and nothing heavier.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources

#: The labs in the order the chapters reach them.
ORDER = ("npg-step", "ratio-kl", "cg", "gae", "clip", "action-grad", "td3-target",
         "soft-target", "squashed-logp")
#: What each parameter kind is in the checks: an array, a float, an int, or a function.
KINDS = ("array", "float", "int", "function")
#: How a parameter is shown: the chapters' symbols.
SYMBOLS = {"eps": "ε", "gamma": "γ", "lam": "λ", "delta": "δ", "alpha": "α", "sigma": "σ",
           "mu": "μ", "log_std": "log σ", "mu_next": "μ′", "logp_next": "log π′"}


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
    name: str
    title: str
    chapter: int
    summary: str
    functions: tuple[Function, ...]
    hints: tuple[str, ...]
    mistakes: dict[str, str]
    trains: str = ""  # the algorithm whose library function this lab's code can replace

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
        return Lab(name, data["title"], int(data["chapter"]), data["summary"], tuple(functions),
                   tuple(data["hints"]["ladder"]), dict(data.get("mistakes", {})),
                   data.get("trains", ""))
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
