"""Input checks shared by the calculators: each failure names the parameter and the rule."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence


class CalcInputError(ValueError):
    """A calculator input broke a rule. ``param`` is the argument name (``logp_new``), which the
    CLI shows as its flag (``--logp-new``)."""

    def __init__(self, param: str, rule: str) -> None:
        self.param = param
        self.rule = rule
        super().__init__(f"{param}: {rule}")

    @property
    def option(self) -> str:
        return "--" + self.param.replace("_", "-")


def _extremity(values: float | Sequence[float]) -> float:
    """How far from 1 the most extreme nonzero number is, in decades (|log10 |x||)."""
    items = values if isinstance(values, Sequence) else [values]
    return max((abs(math.log10(abs(x))) for x in items if x and math.isfinite(x)), default=0.0)


def beyond_range(what: str, inputs: Mapping[str, float | Sequence[float]]) -> CalcInputError:
    """The error for a result whose true value is finite but beyond the float range.

    It names the most extreme of ``inputs`` (the input by name, with its value or values): a huge
    curvature, or a tiny σ that a KL divides by.
    """
    param = max(inputs, key=lambda name: _extremity(inputs[name]))
    return CalcInputError(param, f"{what} overflows the float range (±1.8e308)")


def fits(what: str, value: float, inputs: Mapping[str, float | Sequence[float]]) -> float:
    """``value`` if it is a finite float, else the ``beyond_range`` error for ``what``."""
    if not math.isfinite(value):
        raise beyond_range(what, inputs)
    return value


def all_fit(what: str, values: Iterable[float],
            inputs: Mapping[str, float | Sequence[float]]) -> list[float]:
    """Every one of ``values`` if all are finite floats, else the ``beyond_range`` error."""
    out = list(values)
    if not all(math.isfinite(v) for v in out):
        raise beyond_range(what, inputs)
    return out


def total(what: str, values: Iterable[float], inputs: Mapping[str, float | Sequence[float]]) -> float:
    """The exact sum (``math.fsum``) of finite ``values``, or the ``beyond_range`` error."""
    try:
        return fits(what, math.fsum(values), inputs)
    except OverflowError:  # fsum's "intermediate overflow"
        raise beyond_range(what, inputs) from None


#: How many float roundings a sum's terms may carry before they are added (a product, then the
#: sum): the bound below allows for a few, with room to spare.
ROUNDINGS = 8


def settled(value: float, *terms: float) -> float:
    """``value``, a sum or difference of ``terms`` worked in floats, or 0.0 where it lies within
    the rounding error of those terms: a 0 the float arithmetic could not hit exactly.

    The inputs are decimals a float only approximates, so −0.3 + 0.2·1.5 comes out as 5.6e−17,
    and ln p − ln q of two equal distributions as 6.6e−17. A result no larger than the error
    bound ``ROUNDINGS · 2⁻⁵³ · n · max|terms|`` (n terms; it covers ``ROUNDINGS · 2⁻⁵³ · Σ|terms|``
    and cannot overflow) is shown as the 0 it is. Any result this small but meant would need
    inputs typed to more digits than a float holds.
    """
    sizes = [abs(t) for t in terms if math.isfinite(t)]
    if not math.isfinite(value) or not sizes:
        return value
    bound = max(sizes) * 2.0**-53 * ROUNDINGS * len(sizes)
    return 0.0 if abs(value) <= bound else value


def finite(param: str, x: float) -> float:
    x = float(x)
    if not math.isfinite(x):
        raise CalcInputError(param, f"must be a finite number (got {x})")
    return x


def positive(param: str, x: float) -> float:
    x = finite(param, x)
    if x <= 0:
        raise CalcInputError(param, f"must be > 0 (got {x:g})")
    return x


def epsilon(param: str, x: float) -> float:
    x = finite(param, x)
    if not 0 < x < 1:
        raise CalcInputError(param, f"ε must lie in (0, 1) (got {x:g})")
    return x


def unit_interval(param: str, x: float) -> float:
    x = finite(param, x)
    if not 0 <= x <= 1:
        raise CalcInputError(param, f"must lie in [0, 1] (got {x:g})")
    return x


def vector(param: str, xs: Sequence[float], min_len: int = 1) -> list[float]:
    out = [finite(param, x) for x in xs]
    if len(out) < min_len:
        raise CalcInputError(param, f"needs at least {min_len} number{'s' if min_len > 1 else ''}")
    return out


def probabilities(param: str, ps: Sequence[float], normalize: bool = False,
                  min_len: int = 2) -> list[float]:
    """Check a probability vector: each ≥ 0 and summing to 1 (or rescale with ``normalize``)."""
    out = vector(param, ps, min_len=min_len)
    if any(p < 0 for p in out):
        raise CalcInputError(param, "probabilities must be ≥ 0")
    top = max(out)
    # summed as multiples of the largest, so 1e308,1e308 does not overflow
    total = top * math.fsum(p / top for p in out) if top > 0 else 0.0
    if normalize:
        if total <= 0:
            raise CalcInputError(param, "probabilities must not all be 0")
        scaled = [p / top for p in out]
        share = math.fsum(scaled)
        return [p / share for p in scaled]
    if abs(total - 1.0) > 1e-6:
        raise CalcInputError(
            param, f"probabilities must sum to 1 (they sum to {total:.6g}); or pass --normalize"
        )
    return out


def same_length(params: Sequence[str], *vectors: Sequence[float]) -> None:
    lengths = {len(v) for v in vectors}
    if len(lengths) > 1:
        names = " and ".join("--" + p.replace("_", "-") for p in params)
        detail = ", ".join(str(len(v)) for v in vectors)
        raise CalcInputError(params[0], f"{names} must have equal length (got {detail})")
