"""The natural gradient step F⁻¹g beside the vanilla one, and TRPO's largest step (chapters 2, 3)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp

Matrix = list[list[float]]


def cholesky(a: Matrix) -> Matrix:
    """Lower-triangular L with L·Lᵀ = a; raises ValueError if a is not positive definite."""
    n = len(a)
    lower = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = a[i][j] - math.fsum(lower[i][k] * lower[j][k] for k in range(j))
            if i == j:
                if s <= 1e-12 * max(1.0, abs(a[i][i])):
                    raise ValueError("not positive definite")
                lower[i][i] = math.sqrt(s)
            else:
                lower[i][j] = s / lower[j][j]
    return lower


def solve_spd(a: Matrix, b: Sequence[float]) -> list[float]:
    """x with a·x = b for symmetric positive-definite a, by Cholesky and two triangular solves."""
    lower = cholesky(a)
    n = len(b)
    y = [0.0] * n
    for i in range(n):
        y[i] = (b[i] - math.fsum(lower[i][k] * y[k] for k in range(i))) / lower[i][i]
    x = [0.0] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - math.fsum(lower[k][i] * x[k] for k in range(i + 1, n))) / lower[i][i]
    return x


def _matvec(a: Matrix, v: Sequence[float]) -> list[float]:
    return [math.fsum(aij * vj for aij, vj in zip(row, v, strict=True)) for row in a]


def _dot(u: Sequence[float], v: Sequence[float]) -> float:
    return math.fsum(x * y for x, y in zip(u, v, strict=True))


def quadratic_kl(fisher: Matrix, step: Sequence[float]) -> float:
    """The second-order KL estimate ½ ΔθᵀFΔθ."""
    return 0.5 * _dot(step, _matvec(fisher, step))


def check_fisher(fisher: Sequence[Sequence[float]]) -> Matrix:
    rows = [checks.vector("fisher", row) for row in fisher]
    n = len(rows)
    if n == 0 or any(len(row) != n for row in rows):
        raise checks.CalcInputError("fisher", "F must be a square matrix (rows separated by ';')")
    for i in range(n):
        for j in range(i):
            if not math.isclose(rows[i][j], rows[j][i], rel_tol=1e-9, abs_tol=1e-12):
                raise checks.CalcInputError(
                    "fisher", f"F must be symmetric (F[{i + 1},{j + 1}] = {rows[i][j]:g} but "
                    f"F[{j + 1},{i + 1}] = {rows[j][i]:g})")
    try:
        cholesky(rows)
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
    natural = solve_spd(fisher, grad)
    g_nat = _dot(grad, natural)  # gᵀF⁻¹g > 0 whenever g ≠ 0
    if g_nat <= 0:
        raise checks.CalcInputError("grad", "g must not be the zero vector")
    vanilla_step = [alpha * g for g in grad]
    natural_step = [alpha * x for x in natural]
    beta = math.sqrt(2 * delta / g_nat)
    trpo_step = [beta * x for x in natural]
    g_f_g = _dot(grad, _matvec(fisher, grad))
    g_g = _dot(grad, grad)
    # the vanilla direction scaled to KL = δ: Δθ = √(2δ/gᵀFg)·g, so gᵀΔθ = √(2δ/gᵀFg)·gᵀg
    beta_vanilla = math.sqrt(2 * delta / g_f_g)
    gain_vanilla = beta_vanilla * g_g
    gain_natural = _dot(grad, trpo_step)
    fs = ";".join(",".join(fmt(x) for x in row) for row in fisher)
    steps = (
        Step("natural", "natural direction", "F⁻¹g", f"solve F x = g, F = [{fs}], g = {fmt(tuple(grad))}",
             tuple(natural)),
        Step("vanilla_step", "vanilla step", "Δθ = α g", f"{fmt(alpha)} × {fmtp(tuple(grad))}",
             tuple(vanilla_step)),
        Step("vanilla_kl", "its KL estimate", "½ ΔθᵀFΔθ = ½α² gᵀFg",
             f"½ × {fmtp(alpha)}² × {fmtp(g_f_g)}", quadratic_kl(fisher, vanilla_step)),
        Step("natural_step", "natural step", "Δθ = α F⁻¹g", f"{fmt(alpha)} × {fmtp(tuple(natural))}",
             tuple(natural_step)),
        Step("natural_kl", "its KL estimate", "½ ΔθᵀFΔθ = ½α² gᵀF⁻¹g",
             f"½ × {fmtp(alpha)}² × {fmtp(g_nat)}", quadratic_kl(fisher, natural_step)),
        Step("g_finv_g", "gᵀF⁻¹g", "gᵀF⁻¹g", f"{fmt(tuple(grad))} · {fmt(tuple(natural))}", g_nat),
        Step("max_step", "TRPO's largest step size", "β = √(2δ / gᵀF⁻¹g)",
             f"√(2 × {fmtp(delta)} / {fmtp(g_nat)})", beta),
        Step("trpo_step", "TRPO's step", "Δθ = β F⁻¹g", f"{fmt(beta)} × {fmtp(tuple(natural))}",
             tuple(trpo_step)),
        Step("trpo_kl", "its KL estimate", "½ ΔθᵀFΔθ", "equals δ by construction",
             quadratic_kl(fisher, trpo_step)),
        Step("gain_vanilla", "first-order gain, vanilla step with KL = δ",
             "gᵀΔθ = √(2δ/gᵀFg)·gᵀg", f"√(2 × {fmtp(delta)} / {fmtp(g_f_g)}) × {fmtp(g_g)}",
             gain_vanilla),
        Step("gain_natural", "first-order gain, natural step with KL = δ", "gᵀΔθ = √(2δ·gᵀF⁻¹g)",
             f"√(2 × {fmtp(delta)} × {fmtp(g_nat)})", gain_natural),
    )
    ratio = gain_natural / gain_vanilla
    meaning = (f"For the same KL budget δ = {fmt(delta)}, the natural step promises {fmt(ratio)}× the "
               "improvement of the vanilla step: it spends the budget on directions that change the "
               "return, not the policy." if ratio > 1 + 1e-9 else
               f"Here F treats g's direction evenly, so both steps promise the same gain per KL "
               f"(δ = {fmt(delta)}); the natural step matters when F is lopsided.")
    inputs = {"fisher": fs, "grad": tuple(grad), "delta": delta, "alpha": alpha}
    return Derivation("npg", "Natural gradient and TRPO's step", inputs, steps, "natural", meaning)
