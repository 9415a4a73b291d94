"""The natural gradient step F⁻¹g beside the vanilla one, and TRPO's largest step (chapters 2, 3).

The linear algebra runs in ``decimal`` with 40 digits and an exponent range far beyond a float's,
so a Fisher matrix of 1e−20 is as positive definite as one of 1, a g of 1e−200 is not the zero
vector, and gᵀFg = 1e310 on the way to a KL of 5e307 does not overflow. A shown value that does
not fit a float is an error naming the input; one that underflows is shown exactly (its JSON
value is then the nearest float, 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from decimal import Context, Decimal, localcontext
from fractions import Fraction
from typing import Any

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp

Matrix = list[list[float]]

#: Enough digits that no test below sees rounding, and exponents no input can reach.
_CONTEXT = Context(prec=40, Emax=10**6, Emin=-10**6)
#: A pivot of the factorisation at or below this fraction of its diagonal entry counts as zero:
#: the matrix is singular to twelve digits, whatever its scale.
PIVOT_TOLERANCE = Decimal("1e-12")
#: Systems of up to this many unknowns are solved exactly, in fractions (``_solve``): at most a
#: few hundredths of a second for these, where 16 unknowns with extreme exponents take a second.
EXACT_SIZE = 8


def _ldl(a: list[list[Any]]) -> tuple[list[list[Any]], list[Any]]:
    """Unit lower-triangular L and diagonal D with L·D·Lᵀ = a, without square roots, in the
    number type of ``a`` (Decimal or Fraction); ValueError if a is not positive definite: a pivot
    D_j at or below ``PIVOT_TOLERANCE`` of a_jj (scale-free; D_j is Cholesky's pivot).

    With Decimals, call it inside ``localcontext(_CONTEXT)``, as every Decimal function here.
    """
    n = len(a)
    zero = a[0][0] * 0
    tolerance = PIVOT_TOLERANCE if isinstance(zero, Decimal) else Fraction(PIVOT_TOLERANCE)
    lower = [[zero] * n for _ in range(n)]
    pivots = [zero] * n
    for j in range(n):
        pivot = a[j][j] - sum((lower[j][k] * lower[j][k] * pivots[k] for k in range(j)), zero)
        if a[j][j] <= 0 or pivot <= tolerance * a[j][j]:
            raise ValueError("not positive definite")
        pivots[j] = pivot
        lower[j][j] = zero + 1
        for i in range(j + 1, n):
            lower[i][j] = (a[i][j] - sum((lower[i][k] * lower[j][k] * pivots[k] for k in range(j)),
                                         zero)) / pivot
    return lower, pivots


def _solve(a: list[list[Decimal]], b: Sequence[Decimal]) -> list[Decimal]:
    """x with a·x = b for symmetric positive-definite a: LDLᵀ and two triangular solves.

    Up to ``EXACT_SIZE`` unknowns it is worked in fractions, exactly, and rounded to the context's
    digits once at the end: an x that is 0 shows as 0, not as the 1e−41 that rounding on the way
    would leave (F = [2,0.5;0.5,1], g = (1,2) gives x = (0, 2)). Beyond that, in decimals.
    """
    exact = len(b) <= EXACT_SIZE
    kind = Fraction if exact else (lambda v: v)
    lower, pivots = _ldl([[kind(v) for v in row] for row in a])
    n = len(b)
    y = [kind(v) for v in b]
    for i in range(n):
        y[i] -= sum((lower[i][k] * y[k] for k in range(i)), y[i] * 0)
    x = [y[i] / pivots[i] for i in range(n)]
    for i in reversed(range(n)):
        x[i] -= sum((lower[k][i] * x[k] for k in range(i + 1, n)), x[i] * 0)
    if exact:
        return [rounded(v) for v in x]
    return x


def _symmetric(rows: Sequence[Sequence[float]]) -> list[list[Decimal]]:
    """(F + Fᵀ)/2 in decimals: the factorisation reads one triangle, the products both."""
    n = len(rows)
    return [[(Decimal(rows[i][j]) + Decimal(rows[j][i])) / 2 for j in range(n)] for i in range(n)]


def _matvec(a: Sequence[Sequence[Decimal]], v: Sequence[Decimal]) -> list[Decimal]:
    return [_dot(row, v) for row in a]


def _dot(u: Sequence[Any], v: Sequence[Any]) -> Any:
    """uᵀv in the numbers' own type (Decimal, or Fraction for the exact solves)."""
    return sum((x * y for x, y in zip(u, v, strict=True)), u[0] * 0 if u else Decimal(0))


def as_fractions(values: Sequence[Decimal]) -> list[Fraction]:
    """Decimals as the fractions they are (the exact solves' inputs)."""
    return [Fraction(v) for v in values]


def rounded(value: Fraction) -> Decimal:
    """A fraction as a decimal of the context's digits (call inside ``localcontext(_CONTEXT)``)."""
    return Decimal(value.numerator) / Decimal(value.denominator)


def solve_spd(a: Matrix, b: Sequence[float]) -> list[float]:
    """x with a·x = b for symmetric positive-definite a (``_solve``: exact up to EXACT_SIZE)."""
    with localcontext(_CONTEXT):
        return [float(x) for x in _solve(_symmetric(a), [Decimal(v) for v in b])]


def quadratic_kl(fisher: Matrix, step: Sequence[float]) -> float:
    """The second-order KL estimate ½ ΔθᵀFΔθ."""
    with localcontext(_CONTEXT):
        s = [Decimal(x) for x in step]
        return float(_dot(s, _matvec(_symmetric(fisher), s)) / 2)


def check_fisher(fisher: Sequence[Sequence[float]]) -> Matrix:
    """F as a square, symmetric (to nine digits of its largest entry), positive-definite matrix."""
    rows = [checks.vector("fisher", row) for row in fisher]
    n = len(rows)
    if n == 0 or any(len(row) != n for row in rows):
        raise checks.CalcInputError("fisher", "F must be a square matrix (rows separated by ';')")
    scale = max(abs(x) for row in rows for x in row)
    for i in range(n):
        for j in range(i):
            if not math.isclose(rows[i][j], rows[j][i], rel_tol=1e-9, abs_tol=1e-9 * scale):
                raise checks.CalcInputError(
                    "fisher", f"F must be symmetric (F[{i + 1},{j + 1}] = {rows[i][j]:g} but "
                    f"F[{j + 1},{i + 1}] = {rows[j][i]:g})")
    try:
        with localcontext(_CONTEXT):
            _ldl(_symmetric(rows))
    except ValueError:
        raise checks.CalcInputError("fisher", "F must be positive definite (a Fisher matrix with a "
                                    "zero or negative direction has no inverse)") from None
    return rows


def npg(fisher: Sequence[Sequence[float]], grad: Sequence[float], delta: float = 0.01,
        alpha: float = 0.1) -> Derivation:
    """Vanilla step αg vs natural step αF⁻¹g, their quadratic KL, and TRPO's step √(2δ/gᵀF⁻¹g)·F⁻¹g."""
    fisher = check_fisher(fisher)
    grad = checks.vector("grad", grad)
    if len(grad) != len(fisher):
        raise checks.CalcInputError("grad", f"g must have {len(fisher)} entries to match F "
                                    f"(got {len(grad)})")
    delta = checks.positive("delta", delta)
    alpha = checks.positive("alpha", alpha)
    if not any(grad):  # exactly zero: a g of 1e−200 still has a direction
        raise checks.CalcInputError("grad", "g must not be the zero vector")
    sources = {"fisher": [x for row in fisher for x in row], "grad": grad, "delta": delta,
               "alpha": alpha}
    fs = ";".join(",".join(fmt(x) for x in row) for row in fisher)
    with localcontext(_CONTEXT):
        steps, ratio = _npg_steps(fisher, grad, delta, alpha, fs, sources)
    meaning = (f"For the same KL budget δ = {fmt(delta)}, the natural step promises {fmt(ratio)}× the "
               "improvement of the vanilla step: it spends the budget on directions that change the "
               "return, not the policy." if ratio > 1 + 1e-9 else
               f"Here F treats g's direction evenly, so both steps promise the same gain per KL "
               f"(δ = {fmt(delta)}); the natural step matters when F is lopsided.")
    inputs = {"fisher": fs, "grad": tuple(grad), "delta": delta, "alpha": alpha}
    return Derivation("npg", "Natural gradient and TRPO's step", inputs, steps, "natural", meaning)


def _npg_steps(fisher: Matrix, grad: list[float], delta: float, alpha: float, fs: str,
               sources: dict) -> tuple[tuple[Step, ...], float]:
    """The steps of ``npg`` and the ratio of its two gains, worked in decimals."""
    f = _symmetric(fisher)
    g = [Decimal(x) for x in grad]
    a, d, two = Decimal(alpha), Decimal(delta), Decimal(2)
    natural = _solve(f, g)
    g_nat = _dot(g, natural)  # gᵀF⁻¹g > 0 whenever g ≠ 0
    g_f_g = _dot(g, _matvec(f, g))
    g_g = _dot(g, g)
    vanilla_step = [a * x for x in g]
    natural_step = [a * x for x in natural]
    beta = (two * d / g_nat).sqrt()
    trpo_step = [beta * x for x in natural]
    # the vanilla direction scaled to KL = δ: Δθ = √(2δ/gᵀFg)·g, so gᵀΔθ = √(2δ/gᵀFg)·gᵀg
    gain_vanilla = (two * d / g_f_g).sqrt() * g_g
    gain_natural = _dot(g, trpo_step)

    def step(key: str, label: str, formula: str, sub: str, x: Decimal | list[Decimal]) -> Step:
        """A step whose value is x as float(s); an error naming the most extreme input if x
        overflows a float. The display is x's own, exact where a float would underflow."""
        floats = tuple(float(v) for v in (x if isinstance(x, list) else [x]))
        if not all(math.isfinite(v) for v in floats):
            raise checks.beyond_range(formula, sources)
        return Step(key, label, formula, sub, floats if isinstance(x, list) else floats[0],
                    display=fmt(x))

    steps = (
        step("natural", "natural direction", "F⁻¹g",
             f"solve F x = g, F = [{fs}], g = {fmt(tuple(grad))}", natural),
        step("vanilla_step", "vanilla step", "Δθ = α g", f"{fmt(alpha)} × {fmtp(tuple(grad))}",
             vanilla_step),
        step("vanilla_kl", "its KL estimate", "½ ΔθᵀFΔθ = ½α² gᵀFg",
             f"½ × {fmtp(alpha)}² × {fmtp(g_f_g)}", a * a * g_f_g / two),
        step("natural_step", "natural step", "Δθ = α F⁻¹g", f"{fmt(alpha)} × {fmtp(natural)}",
             natural_step),
        step("natural_kl", "its KL estimate", "½ ΔθᵀFΔθ = ½α² gᵀF⁻¹g",
             f"½ × {fmtp(alpha)}² × {fmtp(g_nat)}", _dot(natural_step, _matvec(f, natural_step)) / two),
        step("g_finv_g", "gᵀF⁻¹g", "gᵀF⁻¹g", f"{fmt(tuple(grad))} · {fmt(natural)}", g_nat),
        step("max_step", "TRPO's largest step size", "β = √(2δ / gᵀF⁻¹g)",
             f"√(2 × {fmtp(delta)} / {fmtp(g_nat)})", beta),
        step("trpo_step", "TRPO's step", "Δθ = β F⁻¹g", f"{fmt(beta)} × {fmtp(natural)}",
             trpo_step),
        step("trpo_kl", "its KL estimate", "½ ΔθᵀFΔθ", "equals δ by construction",
             _dot(trpo_step, _matvec(f, trpo_step)) / two),
        step("gain_vanilla", "first-order gain, vanilla step with KL = δ",
             "gᵀΔθ = √(2δ/gᵀFg)·gᵀg", f"√(2 × {fmtp(delta)} / {fmtp(g_f_g)}) × {fmtp(g_g)}",
             gain_vanilla),
        step("gain_natural", "first-order gain, natural step with KL = δ", "gᵀΔθ = √(2δ·gᵀF⁻¹g)",
             f"√(2 × {fmtp(delta)} × {fmtp(g_nat)})", gain_natural),
    )
    # scale-free, √(gᵀF⁻¹g · gᵀFg) / gᵀg ≥ 1, so it always fits a float
    return steps, float(gain_natural / gain_vanilla)
