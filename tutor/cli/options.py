"""Number options as a user types them: ASCII digits only.

Python's ``int()`` reads ``１`` (full width) and ``𝟙`` (mathematical bold) as one, so a plain
``int`` option would train 100 steps for ``--steps １００``. The calculators and ``--set`` refuse
such digits; every number option of the CLI refuses them through these types.
"""

from __future__ import annotations

from typer._click import types


class _AsciiDigits:
    """Refuses a value with a character that is not ASCII before click converts it."""

    what = "a number"

    def convert(self, value, param, ctx):
        if isinstance(value, str) and not value.strip().isascii():
            self.fail(f"must be {self.what} written with ASCII digits, not {value!r}", param, ctx)
        return super().convert(value, param, ctx)

    def _describe_range(self) -> str:
        # click's range note for the help ("1<=x<=1000"); none when the option has no bounds
        return "" if self.min is None and self.max is None else super()._describe_range()


class AsciiFloat(_AsciiDigits, types.FloatRange):
    """A ``float`` option within ``[min, max]`` (either may be None), written in ASCII digits."""

    name = "number"


class AsciiInt(_AsciiDigits, types.IntRange):
    """An ``int`` option within ``[min, max]`` (either may be None), written in ASCII digits."""

    name = "integer"
    what = "a whole number"


def ascii_int(min: int | None = None, max: int | None = None) -> AsciiInt:  # noqa: A002
    return AsciiInt(min=min, max=max)


def ascii_float(min: float | None = None, max: float | None = None) -> AsciiFloat:  # noqa: A002
    return AsciiFloat(min=min, max=max)
