"""TRPO's two inner loops, worked one iteration at a time (chapter 3): conjugate gradient for
F x = g with only products F·v, and the backtracking line search that keeps a step inside the
trust region.

Conjugate gradient runs exactly, in fractions, up to ``natural_gradient.EXACT_SIZE`` unknowns,
and in its 40-digit decimals beyond (a Fisher of 1e−200 is as good as one of 1 either way). The
line search tries θ + cʲΔ for j = 0, 1, ... and keeps the first
candidate whose measured KL is at most δ *and* whose surrogate rose; each candidate's KL and
gain are given (``line_search``) or come from a model of one step direction
(``line_search_model``: the gain f·s − ½f²h of a surrogate that bends down, a KL that is
quadratic near θ and grows faster further out).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from decimal import Decimal, localcontext

from calculators import checks
from calculators.derivation import Derivation, Step, Table, fmt, fmtp
from calculators.natural_gradient import (
    _CONTEXT,
    EXACT_SIZE,
    _dot,
    _matvec,
    _solve,
    _symmetric,
    as_fractions,
    check_fisher,
    rounded,
)

#: The most iterations the calculator works (TRPO runs 10).
MAX_ITERS = 50
#: The most candidates the line search may try.
MAX_BACKTRACKS = 50


def _floats(sources: dict, formula: str, x: Decimal | Sequence[Decimal]) -> float | tuple:
    values = tuple(float(v) for v in (x if isinstance(x, list | tuple) else [x]))
    if not all(math.isfinite(v) for v in values):
        raise checks.beyond_range(formula, sources)
    return values if isinstance(x, list | tuple) else values[0]


def whole(param: str, x: float, low: int, high: int) -> int:
    """A count given as a number: a whole number in [low, high]."""
    x = checks.finite(param, x)
    if x != int(x) or not low <= x <= high:
        raise checks.CalcInputError(param, f"must be a whole number from {low} to {high} "
                                    f"(got {x:g})")
    return int(x)


def cg_iterates(fisher: Sequence[Sequence[float]], grad: Sequence[float],
                iters: int) -> list[list[float]]:
    """x after each of ``iters`` conjugate-gradient iterations from x = 0 (no input checks: the
    labs' cases call it with their own matrices). An exact zero residual stops the updates."""
    with localcontext(_CONTEXT):
        f = _symmetric(fisher)
        g = [Decimal(v) for v in grad]
        out = []
        for x, *_ in _cg_shown(f, g, iters):
            out.append([float(v) for v in x])
        return out


def _cg_shown(f, g, iters):
    """``_cg`` in decimals to be shown: up to ``EXACT_SIZE`` unknowns worked exactly in fractions
    and each value rounded once, so the residual after n iterations of an n×n system is the 0
    it is, not the 1e−40 that rounding on the way would leave; beyond that, in decimals."""
    if len(g) > EXACT_SIZE:
        yield from _cg(f, g, iters)
        return
    for x, alpha, beta, rr in _cg([as_fractions(row) for row in f], as_fractions(g), iters):
        yield [rounded(v) for v in x], rounded(alpha), rounded(beta), rounded(rr)


def _cg(f, g, iters):
    """Yield (x, α, β, rᵀr) after each iteration, in the numbers' type (Decimals: call inside
    the context)."""
    zero = g[0] * 0
    x = [zero] * len(g)
    r, p = list(g), list(g)
    rr = _dot(r, r)
    for _ in range(iters):
        if rr == 0:  # converged: every later direction is 0
            yield list(x), zero, zero, rr
            continue
        fp = _matvec(f, p)
        alpha = rr / _dot(p, fp)
        x = [xi + alpha * pi for xi, pi in zip(x, p, strict=True)]
        r = [ri - alpha * fi for ri, fi in zip(r, fp, strict=True)]
        new = _dot(r, r)
        beta = new / rr
        p = [ri + beta * pi for ri, pi in zip(r, p, strict=True)]
        rr = new
        yield list(x), alpha, beta, rr


def conjugate_gradient(fisher: Sequence[Sequence[float]], grad: Sequence[float],
                       iters: float = 10) -> Derivation:
    """x ≈ F⁻¹g after ``iters`` iterations of conjugate gradient from x = 0, each iteration's
    α = rᵀr / pᵀFp, x and β = r_newᵀr_new / rᵀr, and the exact F⁻¹g beside it."""
    fisher = check_fisher(fisher)
    grad = checks.vector("grad", grad)
    if len(grad) != len(fisher):
        raise checks.CalcInputError("grad", f"g must have {len(fisher)} entries to match F "
                                    f"(got {len(grad)})")
    iters = whole("iters", iters, 1, MAX_ITERS)
    sources = {"fisher": [v for row in fisher for v in row], "grad": grad}
    steps: list[Step] = []
    with localcontext(_CONTEXT):
        f = _symmetric(fisher)
        g = [Decimal(v) for v in grad]
        exact = _solve(f, g)
        x: list[Decimal] = [Decimal(0)] * len(g)
        for k, (x, alpha, beta, rr) in enumerate(_cg_shown(f, g, iters), 1):
            steps.append(Step(f"alpha_{k}", f"iteration {k}: step along p", "α = rᵀr / pᵀFp", "",
                              _floats(sources, "α", alpha), display=fmt(alpha)))
            steps.append(Step(f"x_{k}", f"iteration {k}: x", "x ← x + α·p", "",
                              _floats(sources, "x", x), display=fmt(tuple(x))))
            steps.append(Step(f"residual_{k}", f"iteration {k}: residual length", "‖r‖ = ‖g − F·x‖",
                              "", _floats(sources, "‖r‖", rr.sqrt()), display=fmt(rr.sqrt())))
            steps.append(Step(f"beta_{k}", f"iteration {k}: share of the old direction",
                              "β = r_newᵀr_new / rᵀr", "", _floats(sources, "β", beta),
                              display=fmt(beta)))
        gap = max((abs(a - b) for a, b in zip(x, exact, strict=True)), default=Decimal(0))
        steps.append(Step("exact", "the exact solution", "F⁻¹g", "",
                          _floats(sources, "F⁻¹g", exact), display=fmt(tuple(exact))))
        steps.append(Step("gap", "largest gap to it", "max |x − F⁻¹g|", "",
                          _floats(sources, "max |x − F⁻¹g|", gap), display=fmt(gap)))
        steps.append(Step("x", f"x after {iters} iteration{'s' if iters > 1 else ''}", "x", "",
                          _floats(sources, "x", x), display=fmt(tuple(x))))
    n = len(grad)
    scale = max(abs(v) for v in _floats(sources, "F⁻¹g", exact)) or 1.0
    solved = float(gap) <= 1e-9 * scale
    if solved:
        meaning = (f"After {iters} iteration{'s' if iters > 1 else ''} x is F⁻¹g"
                   + (f" (n = {n} solve an n×n system exactly)" if iters >= n else "")
                   + ": TRPO never needed F itself, only products F·p.")
    else:
        meaning = (f"After {iters} of the {n} iterations a {n}×{n} system needs, x is still "
                   f"{fmt(gap)} away from F⁻¹g at most; each iteration removes one conjugate "
                   "direction of the error.")
    inputs = {"fisher": ";".join(",".join(fmt(v) for v in row) for row in fisher),
              "grad": tuple(grad), "iters": iters}
    return Derivation("cg", "Conjugate gradient for F x = g", inputs, tuple(steps), "x", meaning)


def first_acceptable(kls: Sequence[float], gains: Sequence[float], delta: float) -> int | None:
    """The index of the first candidate with KL ≤ δ and a gain > 0 (None if none is)."""
    for j, (kl, gain) in enumerate(zip(kls, gains, strict=True)):
        if kl <= delta and gain > 0:
            return j
    return None


def line_search(fractions: Sequence[float], kls: Sequence[float], gains: Sequence[float],
                delta: float) -> Derivation:
    """The backtracking line search over given candidates θ + cʲΔ: each one's fraction cʲ,
    measured KL and surrogate gain L(θ′) − L(θ), the verdict, and the one taken."""
    delta = checks.positive("delta", delta)
    rows, values = [], []
    taken = first_acceptable(kls, gains, delta)
    for j, (fraction, kl, gain) in enumerate(zip(fractions, kls, gains, strict=True)):
        if taken is not None and j > taken:
            verdict = "not tried"
        elif j == taken:
            verdict = "taken"
        elif kl > delta:
            verdict = "rejected: KL > δ"
        else:
            verdict = "rejected: no gain"
        if taken is not None and j > taken + 1:
            break  # the search stopped at the one it took: one untried row says so
        rows.append((str(j), fmt(fraction), fmt(kl), fmt(gain), verdict))
        values.append((j, fraction, kl, gain, verdict))
    table = Table("each candidate θ + cʲΔ", ("j", "cʲ", "KL̄", "gain", "verdict"), tuple(rows),
                  tuple(values), highlight=(taken,) if taken is not None else ())
    steps = (
        Step("delta", "the trust region", "KL̄(θ, θ′) ≤ δ", "", delta),
        Step("accepted", "a candidate passed both tests?", "KL̄ ≤ δ and L(θ′) > L(θ)", "",
             taken is not None),
        Step("backtracks", "candidates rejected before it", "j", "",
             taken if taken is not None else len(kls)),
        Step("fraction", "the fraction of the step taken", "cʲ (0: θ stays)", "",
             fractions[taken] if taken is not None else 0.0),
    )
    if taken is None:
        meaning = (f"No candidate passes both tests, so θ stays where it is and this update "
                   f"changes nothing (backtracks = {len(kls)}).")
    else:
        why = []
        if any(k > delta for k in kls[:taken]):
            why.append("a longer one broke the KL limit")
        if any(k <= delta and g <= 0 for k, g in zip(kls[:taken], gains[:taken], strict=True)):
            why.append("a longer one did not raise the surrogate")
        meaning = (f"Candidate {taken} (cʲ = {fmt(fractions[taken])}) is taken"
                   + (f": {' and '.join(why)}." if why else ": the full step passes both tests."))
    inputs = {"delta": delta, "candidates": len(kls)}
    return Derivation("line-search", "TRPO's backtracking line search", inputs, steps,
                      "fraction", meaning, tables=(table,))


def line_search_model(slope: float, curvature: float, kl: float, delta: float,
                      growth: float = 0.0, shrink: float = 0.5,
                      backtracks: float = 10) -> Derivation:
    """The line search along one step Δ whose full-step first-order gain is ``slope`` (gᵀΔ) and
    whose quadratic KL is ``kl`` (½ΔᵀFΔ): candidate j, a fraction f = cʲ of the step, gains
    f·slope − ½f²·curvature and has KL f²·kl·(1 + growth·f) (growth > 0: the true KL outgrows
    the quadratic model far out, which is why the test must measure it)."""
    slope = checks.finite("slope", slope)
    curvature = checks.finite("curvature", curvature)
    kl = checks.positive("kl", kl)
    growth = checks.finite("growth", growth)
    if growth < 0:
        raise checks.CalcInputError("growth", f"must be ≥ 0 (got {growth:g})")
    shrink = checks.finite("shrink", shrink)
    if not 0 < shrink < 1:
        raise checks.CalcInputError("shrink", f"c must lie in (0, 1) (got {shrink:g})")
    count = whole("backtracks", backtracks, 1, MAX_BACKTRACKS)
    sources = {"slope": slope, "curvature": curvature, "kl": kl, "growth": growth}
    fractions = [shrink ** j for j in range(count)]
    gains = checks.all_fit("a candidate's gain", (f * slope - 0.5 * f * f * curvature
                                                  for f in fractions), sources)
    kls = checks.all_fit("a candidate's KL", (f * f * kl * (1 + growth * f) for f in fractions),
                         sources)
    d = line_search(fractions, kls, gains, delta)
    inputs = {"slope": slope, "curvature": curvature, "kl": kl, "delta": d.inputs["delta"],
              "growth": growth, "shrink": shrink, "backtracks": count}
    steps = (Step("full_kl", "the full step's measured KL", "KL̄(θ, θ + Δ)",
                  f"{fmt(kl)} × (1 + {fmtp(growth)})", kls[0]),
             Step("full_gain", "the full step's gain", "gᵀΔ − ½h",
                  f"{fmt(slope)} − ½ × {fmtp(curvature)}", gains[0]), *d.steps)
    return Derivation(d.kind, d.title, inputs, steps, d.result_key, d.meaning, d.tables)
