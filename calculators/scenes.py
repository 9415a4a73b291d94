"""The math behind the TUI's simulations: small worked scenes, each returned as a Derivation.

Pure standard-library Python like the rest of ``calculators``. A widget draws a scene's curve or
surface with the plain functions here (``cliff_return``, ``surface_return``, ...) and shows the
numbers of the ``Derivation`` a scene function returns, so every number on screen is computed once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, Table, fmt, fmtp

# --- chapter 0: the cliff -----------------------------------------------------------------------

#: Where the cliff edge sits along the gradient direction, how sharp it is and how deep it drops.
CLIFF_AT = 1.5
CLIFF_WIDTH = 0.04
CLIFF_DROP = 3.0
#: "promise held" when the true gain is at least this share of the gain the tangent promised.
PROMISE_KEPT = 0.8


def _sigmoid(x: float) -> float:
    if x >= 0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


def cliff_return(step: float) -> float:
    """J(s) = 1 + 2s − s² − D·σ((s − s_c)/w): a hill with its peak at s = 1, then a cliff at s_c."""
    return 1.0 + 2.0 * step - step * step - CLIFF_DROP * _sigmoid((step - CLIFF_AT) / CLIFF_WIDTH)


def cliff_slope(step: float) -> float:
    """J′(s) = 2 − 2s − (D/w)·σ(1 − σ), in closed form."""
    sig = _sigmoid((step - CLIFF_AT) / CLIFF_WIDTH)
    return 2.0 - 2.0 * step - CLIFF_DROP / CLIFF_WIDTH * sig * (1.0 - sig)


def cliff(step: float) -> Derivation:
    """Step s along the gradient: the tangent's promise J(0) + s·J′(0) against the true J(s).

    Verdict: "promise held" when the true gain J(s) − J(0) is at least ``PROMISE_KEPT`` (80%) of
    the promised gain s·J′(0); "over the cliff" when the step ends below where it started
    (J(s) < J(0)); "overshot" in between (still up, but well short of the promise).
    """
    step = checks.finite("step", step)
    if step < 0:
        raise checks.CalcInputError("step", f"the step size must be ≥ 0 (got {step:g})")
    j0 = cliff_return(0.0)
    slope = cliff_slope(0.0)
    promised = j0 + step * slope
    true = cliff_return(step)
    promised_gain = promised - j0
    true_gain = true - j0
    kept = true_gain / promised_gain if promised_gain > 0 else 1.0
    if true < j0:
        verdict = "over the cliff"
    elif kept >= PROMISE_KEPT:
        verdict = "promise held"
    else:
        verdict = "overshot"
    steps = (
        Step("j0", "return before the step", "J(0)", "", j0),
        Step("slope", "slope along the gradient", "J′(0)", "", slope),
        Step("promised", "the tangent's promise", "J(0) + s·J′(0)",
             f"{fmt(j0)} + {fmt(step)} × {fmtp(slope)}", promised),
        Step("true", "the true return there", "J(s)", f"J({fmt(step)})", true),
        Step("gap", "promise minus truth", "J(0) + s·J′(0) − J(s)",
             f"{fmt(promised)} − {fmtp(true)}", promised - true),
        Step("kept", "share of the promised gain kept", "(J(s) − J(0)) / (s·J′(0))",
             f"{fmt(true_gain)} / {fmtp(promised_gain)}" if promised_gain > 0 else "no step yet",
             kept),
        Step("cliff_at", "where the cliff edge is", "s_c", "", CLIFF_AT),
        Step("verdict", "verdict", f"kept ≥ {fmt(PROMISE_KEPT)}: held; J(s) < J(0): cliff",
             "", verdict),
    )
    if verdict == "promise held":
        meaning = (f"A step of {fmt(step)} lands at J = {fmt(true)} against the promised "
                   f"{fmt(promised)}: close enough, the first-order model holds here.")
    elif verdict == "overshot":
        meaning = (f"A step of {fmt(step)} still gains, but only {fmt(true)} of the promised "
                   f"{fmt(promised)}: the curve has bent away from the tangent.")
    else:
        meaning = (f"A step of {fmt(step)} promised {fmt(promised)} but lands at {fmt(true)}, "
                   f"below the start {fmt(j0)}: the gradient knew nothing of the cliff.")
    return Derivation("cliff", "One step along the gradient", {"step": step}, steps, "verdict",
                      meaning)


# --- chapter 2: parameter ball vs policy ellipse ------------------------------------------------

FISHER_GRAD = (1.0, 1.0)
FISHER_DELTA = 0.05


def fisher_ellipse(anisotropy: float, grad: Sequence[float] = FISHER_GRAD,
                   delta: float = FISHER_DELTA) -> Derivation:
    """F = diag(k, 1/k): the ball ‖Δ‖ ≤ √(2δ), the ellipse ½ΔᵀFΔ ≤ δ, and the two steps on them.

    The vanilla step goes ‖Δ‖ = √(2δ) along g (the edge of the ball); the natural step is TRPO's
    βF⁻¹g (the edge of the ellipse). Both come from ``calculators.npg``; with k = 1 they agree.
    """
    from calculators.natural_gradient import npg

    k = checks.positive("anisotropy", anisotropy)
    delta = checks.positive("delta", delta)
    grad = checks.vector("grad", grad)
    if len(grad) != 2:
        raise checks.CalcInputError("grad", "the picture is two-dimensional: give two numbers")
    radius = math.sqrt(2 * delta)
    g_norm = math.hypot(*grad)
    if g_norm == 0:
        raise checks.CalcInputError("grad", "g must not be the zero vector")
    fisher = [[k, 0.0], [0.0, 1.0 / k]]
    d = npg(fisher, grad, delta=delta, alpha=radius / g_norm)
    vanilla, natural = d.value("vanilla_step"), d.value("trpo_step")
    vanilla_kl, natural_kl = d.value("vanilla_kl"), d.value("trpo_kl")
    gain_v = math.fsum(g * x for g, x in zip(grad, vanilla, strict=True))
    gain_n = math.fsum(g * x for g, x in zip(grad, natural, strict=True))
    steps = (
        Step("fisher", "Fisher matrix", "F = diag(k, 1/k)", f"k = {fmt(k)}",
             (k, 0.0, 0.0, 1.0 / k), display=f"diag({fmt(k)}, {fmt(1 / k)})"),
        Step("radius", "parameter-ball radius", "√(2δ)", f"√(2 × {fmtp(delta)})", radius),
        Step("semi_axis_1", "ellipse half-width along θ1", "√(2δ / k)",
             f"√(2 × {fmtp(delta)} / {fmtp(k)})", math.sqrt(2 * delta / k)),
        Step("semi_axis_2", "ellipse half-height along θ2", "√(2δ·k)",
             f"√(2 × {fmtp(delta)} × {fmtp(k)})", math.sqrt(2 * delta * k)),
        Step("vanilla_step", "vanilla step (edge of the ball)", "√(2δ)·g/‖g‖",
             f"{fmt(radius)} × {fmtp(tuple(grad))} / {fmtp(g_norm)}", tuple(vanilla)),
        Step("vanilla_kl", "KL the vanilla step costs", "½ ΔᵀFΔ", "", vanilla_kl),
        Step("natural_step", "natural step (edge of the ellipse)", "√(2δ / gᵀF⁻¹g)·F⁻¹g",
             f"{fmt(d.value('max_step'))} × {fmtp(tuple(d.value('natural')))}", tuple(natural)),
        Step("natural_kl", "KL the natural step costs", "½ ΔᵀFΔ", "= δ by construction",
             natural_kl),
        Step("kl_ratio", "vanilla KL over the budget", "KL_vanilla / δ",
             f"{fmt(vanilla_kl)} / {fmtp(delta)}", vanilla_kl / delta),
        Step("gain_vanilla", "first-order gain, vanilla", "gᵀΔ", "", gain_v),
        Step("gain_natural", "first-order gain, natural", "gᵀΔ", "", gain_n),
    )
    if math.isclose(k, 1.0):
        meaning = ("F = I: the ball and the ellipse coincide, and both steps are the same step "
                   f"with KL = δ = {fmt(delta)}.")
    else:
        meaning = (f"The vanilla step stays in the ball but costs KL {fmt(vanilla_kl)}, "
                   f"{fmt(vanilla_kl / delta)}× the budget δ = {fmt(delta)}; the natural step "
                   f"spends exactly δ, leaning into the cheap direction θ{1 if k < 1 else 2}.")
    return Derivation("fisher-ellipse", "Parameter ball vs policy ellipse",
                      {"anisotropy": k, "grad": tuple(grad), "delta": delta}, steps, "vanilla_kl",
                      meaning)


def ellipse_points(semi_x: float, semi_y: float, n: int = 96) -> list[tuple[float, float]]:
    """Points (a·cos t, b·sin t) around an axis-aligned ellipse, closed (first point repeated)."""
    return [(semi_x * math.cos(2 * math.pi * i / n), semi_y * math.sin(2 * math.pi * i / n))
            for i in range(n + 1)]


# --- chapter 3: the trust region on a return surface --------------------------------------------

#: The return surface J(θ) = H / (1 + (θ1 − p1)²/s1 + (θ2 − p2)²/s2): one smooth hill.
SURFACE_PEAK = (1.5, 0.4)
SURFACE_SCALE = (2.0, 0.6)
SURFACE_HEIGHT = 3.0
SURFACE_START = (-2.5, -1.0)
#: The Fisher matrix of this scene's policy, the same at every θ: the identity, so the quadratic
#: estimate ½ΔθᵀFΔθ ≤ δ is a circle of radius √(2δ).
SURFACE_FISHER = ((1.0, 0.0), (0.0, 1.0))
#: The step "fell short" when the true gain is below this share of the predicted gain.
SURROGATE_KEPT = 0.5


def _surface_u(x: float, y: float) -> float:
    return ((x - SURFACE_PEAK[0]) ** 2 / SURFACE_SCALE[0]
            + (y - SURFACE_PEAK[1]) ** 2 / SURFACE_SCALE[1])


def surface_return(x: float, y: float) -> float:
    """J(θ1, θ2) of the trust-region scene."""
    return SURFACE_HEIGHT / (1.0 + _surface_u(x, y))


def surface_grad(x: float, y: float) -> tuple[float, float]:
    """∇J = −H/(1 + u)² · ∇u, with ∇u = (2(θ1 − p1)/s1, 2(θ2 − p2)/s2)."""
    factor = -SURFACE_HEIGHT / (1.0 + _surface_u(x, y)) ** 2
    return (factor * 2 * (x - SURFACE_PEAK[0]) / SURFACE_SCALE[0],
            factor * 2 * (y - SURFACE_PEAK[1]) / SURFACE_SCALE[1])


def surface_kl(step: Sequence[float]) -> float:
    """The exact KL from πθ to πθ+Δθ of the scene's policy: (e^−Δθ₁ − 1 + Δθ₁) + (e^Δθ₂ − 1 − Δθ₂).

    The policy draws two independent actions, each from a Gumbel distribution of scale 1 located
    at θᵢ (the first one mirrored, a ↦ −a). For a location family the KL depends on the shift
    alone, and for the unit Gumbel it is e^Δ − 1 − Δ (e^−Δ − 1 + Δ mirrored): ½Δ² ± Δ³/6 + ...
    So its Hessian at Δθ = 0, the Fisher matrix, is I at every θ (``SURFACE_FISHER``), and
    ½‖Δθ‖² is only its quadratic estimate: a step up θ₂ costs more than the estimate says, a step
    up θ₁ less. That is why TRPO's line search measures the KL instead of trusting the estimate.
    """
    d1, d2 = step
    return (math.expm1(-d1) + d1) + (math.expm1(d2) - d2)


def kl_boundary(delta: float, n: int = 72) -> list[tuple[float, float]]:
    """Offsets Δθ around the region surface_kl(Δθ) ≤ δ, one per direction 2πi/n (bisection on
    the length: along any direction the KL grows with the step, from 0)."""
    out = []
    for i in range(n):
        t = 2 * math.pi * i / n
        u = (math.cos(t), math.sin(t))
        lo, hi = 0.0, math.sqrt(2 * delta)
        while surface_kl((hi * u[0], hi * u[1])) < delta:
            hi *= 2
        for _ in range(50):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if surface_kl((mid * u[0], mid * u[1])) < delta else (lo, mid)
        out.append((lo * u[0], lo * u[1]))
    return out


def _best_inside(theta: Sequence[float], radius: float) -> tuple[tuple[float, float], float]:
    """The highest true return on a polar grid over the disc of the given radius (for contrast)."""
    best = (tuple(theta), surface_return(*theta))
    for i in range(1, 13):
        rho = radius * i / 12
        for j in range(72):
            t = 2 * math.pi * j / 72
            p = (theta[0] + rho * math.cos(t), theta[1] + rho * math.sin(t))
            v = surface_return(*p)
            if v > best[1]:
                best = (p, v)
    return best


_KL_FORMULA = "(e^−Δθ₁ − 1 + Δθ₁) + (e^Δθ₂ − 1 − Δθ₂)"

#: TRPO's backtracking line search: each candidate is the last one times this fraction ...
LINE_SEARCH_COEF = 0.5
#: ... and after this many backtracks without an acceptable candidate the policy stays put.
MAX_BACKTRACKS = 6


def line_search(theta: Sequence[float], full_step: Sequence[float], delta: float,
                coef: float = LINE_SEARCH_COEF, max_backtracks: int = MAX_BACKTRACKS) -> list[dict]:
    """TRPO's backtracking line search on this scene: the candidates cʲ·Δθ for j = 0, 1, ...

    Each candidate's KL is measured exactly (``surface_kl``, not the quadratic estimate the full
    step was sized with) and its improvement is the change of the objective, J(θ + cʲΔθ) − J(θ).
    A candidate is accepted when its KL ≤ δ and the objective rises, as in ``algorithms/trpo.py``;
    the search stops at the first accepted one. Returns one dict per candidate tried, in order.
    """
    j_now = surface_return(*theta)
    out = []
    for j in range(max_backtracks + 1):
        frac = coef ** j
        step = (frac * full_step[0], frac * full_step[1])
        kl = surface_kl(step)
        gain = surface_return(theta[0] + step[0], theta[1] + step[1]) - j_now
        kl_ok = kl <= delta * (1 + 1e-9)
        accepted = kl_ok and gain > 0
        out.append({"j": j, "fraction": frac, "step": step, "kl": kl, "improvement": gain,
                    "kl_ok": kl_ok, "accepted": accepted})
        if accepted:
            break
    return out


def trust_region_step(theta: Sequence[float], delta: float) -> Derivation:
    """TRPO's step from θ: the linear surrogate's best point on the KL ≤ δ boundary, then the
    backtracking line search.

    The full step is β·F⁻¹g with β = √(2δ / gᵀF⁻¹g) (from ``calculators.npg``): it maximises the
    linear surrogate gᵀΔ subject to the quadratic estimate ½ΔᵀFΔ ≤ δ (F = I here). The line
    search then tries cʲ times it (``line_search``) and takes the first candidate whose exact KL
    (``surface_kl``) is ≤ δ and whose objective rises; if none does, θ stays put. A rejected candidate is never taken. Verdict of the step taken: "as
    predicted" when the true gain is at least ``SURROGATE_KEPT`` (half) of the linear
    prediction, "fell short" when it is less, "rejected" when every candidate was, "at the peak"
    when the gradient vanishes.
    """
    from calculators.natural_gradient import npg

    theta = checks.vector("theta", theta)
    if len(theta) != 2:
        raise checks.CalcInputError("theta", "θ has two entries in this scene")
    delta = checks.positive("delta", delta)
    j_now = surface_return(*theta)
    grad = surface_grad(*theta)
    radius = math.sqrt(2 * delta)
    steps = [
        Step("theta", "where we stand", "θ", "", tuple(theta)),
        Step("j_now", "return here", "J(θ)", "", j_now),
        Step("grad", "gradient", "g = ∇θJ(θ)", "", tuple(grad)),
        Step("radius", "radius of the circle KL ≤ δ", "√(2δ) (F = I)", f"√(2 × {fmtp(delta)})",
             radius),
    ]
    inputs = {"theta": tuple(theta), "delta": delta}
    if math.hypot(*grad) < 1e-12:
        steps += [Step("new_theta", "θ after the step", "θ", "", tuple(theta)),
                  Step("backtracks", "backtracks", "j", "", 0),
                  Step("predicted", "surrogate's prediction", "J(θ)", "", j_now),
                  Step("true", "true return there", "J(θ)", "", j_now),
                  Step("verdict", "verdict", "g = 0", "", "at the peak")]
        return Derivation("trust-region", "One TRPO step", inputs, tuple(steps), "verdict",
                          "The gradient is zero: nowhere to go.")
    d = npg([list(row) for row in SURFACE_FISHER], grad, delta=delta)
    full = d.value("trpo_step")
    full_true = surface_return(theta[0] + full[0], theta[1] + full[1])
    full_kl = surface_kl(full)
    tried = line_search(theta, full, delta)
    taken = tried[-1] if tried[-1]["accepted"] else None
    delta_theta = taken["step"] if taken else (0.0, 0.0)
    new = (theta[0] + delta_theta[0], theta[1] + delta_theta[1])
    predicted = j_now + math.fsum(g * s for g, s in zip(grad, delta_theta, strict=True))
    true = surface_return(*new)
    gain_pred, gain_true = predicted - j_now, true - j_now
    if taken is None:
        verdict = "rejected"
    elif gain_true < SURROGATE_KEPT * gain_pred:
        verdict = "fell short"
    else:
        verdict = "as predicted"
    best_point, best_value = _best_inside(theta, radius)
    rows = []
    for c in tried:
        mark = "accepted" if c["accepted"] else ("rejected: KL > δ" if not c["kl_ok"]
                                                   else "rejected: J falls")
        rows.append((str(c["j"]), fmt(c["fraction"]), fmt(c["kl"]), fmt(c["improvement"]), mark))
    table = Table("Backtracking line search", ("j", "cʲ", "KL", "J gain", "verdict"),
                  tuple(rows), tuple((c["j"], c["fraction"], c["kl"], c["improvement"],
                                      c["accepted"]) for c in tried),
                  highlight=(len(tried) - 1,) if taken else ())
    steps += [
        Step("beta", "step size", "β = √(2δ / gᵀF⁻¹g)", "", d.value("max_step")),
        Step("full_step", "the full step", "Δθ = β F⁻¹g", "", tuple(full)),
        Step("full_kl_estimate", "its KL estimate", "½ ΔθᵀFΔθ", "= δ by construction",
             d.value("trpo_kl")),
        Step("full_kl", "its exact KL", _KL_FORMULA, "", full_kl),
        Step("full_true", "true return after the full step", "J(θ + Δθ)", "", full_true),
        Step("backtracks", "backtracks before acceptance", "j", f"of at most {MAX_BACKTRACKS}",
             len(tried) - 1 if taken else len(tried)),
        Step("fraction", "share of the full step taken", "cʲ", f"c = {fmt(LINE_SEARCH_COEF)}",
             taken["fraction"] if taken else 0.0),
        Step("step", "the step taken", "cʲ β F⁻¹g", "", tuple(delta_theta)),
        Step("kl", "its exact KL", _KL_FORMULA, "", taken["kl"] if taken else 0.0),
        Step("new_theta", "θ after the step", "θ + Δθ", "", new),
        Step("predicted", "surrogate's prediction", "J(θ) + gᵀΔθ",
             f"{fmt(j_now)} + {fmtp(gain_pred)}", predicted),
        Step("true", "true return there", "J(θ + Δθ)", "", true),
        Step("best_inside", "best true return inside the circle", "max J over KL ≤ δ",
             f"at {fmt(best_point)}", best_value),
        Step("verdict", "verdict",
             f"every candidate rejected: rejected; gain < {fmt(SURROGATE_KEPT)}×predicted: fell "
             "short", "", verdict),
    ]
    backtracked = len(tried) - 1
    if taken is None:
        meaning = (f"Rejected: {len(tried)} candidates, none raised J within KL ≤ δ, so θ stays "
                   f"at J = {fmt(j_now)}.")
    elif backtracked:
        why = (f"has an exact KL of {fmt(full_kl)}, above δ = {fmt(delta)}, though its estimate is δ"
               if not tried[0]["kl_ok"] else
               f"would reach J = {fmt(full_true)} from {fmt(j_now)}")
        meaning = (f"The full step {why}; after {backtracked} backtrack"
                   f"{'s' if backtracked > 1 else ''} the step {fmt(taken['fraction'])}× as long "
                   f"lands at {fmt(true)}.")
    elif verdict == "fell short":
        meaning = (f"Accepted at once, up to {fmt(true)}, but well short of the predicted "
                   f"{fmt(predicted)}: the linear surrogate is losing its grip.")
    else:
        meaning = (f"Accepted at once: the step lands at {fmt(true)} against the predicted "
                   f"{fmt(predicted)}; inside this circle the surrogate can be trusted.")
    return Derivation("trust-region", "One TRPO step", inputs, tuple(steps), "verdict", meaning,
                      tables=(table,))


# --- chapter 4: the clip curve ------------------------------------------------------------------

def clip_region(r: float, adv: float, eps: float = 0.2) -> Derivation:
    """The flat (zero-gradient) stretch of L_CLIP for this advantage's sign, and the point at r."""
    from calculators.policy import clip

    d = clip(r, adv, eps)
    lo, hi = 1 - eps, 1 + eps
    if adv > 0:
        flat_lo, flat_hi, where = hi, math.inf, f"r > 1+ε = {fmt(hi)}"
        why = "a good action already made more likely: no reward for pushing further"
    elif adv < 0:
        flat_lo, flat_hi, where = 0.0, lo, f"r < 1−ε = {fmt(lo)}"
        why = "a bad action already made rarer: no reward for driving it to zero"
    else:
        flat_lo, flat_hi, where = 0.0, math.inf, "everywhere"
        why = "A = 0 carries no signal"
    steps = (
        Step("lower", "lower edge of the band", "1 − ε", f"1 − {fmtp(eps)}", lo),
        Step("upper", "upper edge of the band", "1 + ε", f"1 + {fmtp(eps)}", hi),
        Step("flat_from", "flat region starts at", "r", "", flat_lo),
        Step("flat_to", "flat region ends at", "r", "", flat_hi),
        Step("flat_region", "the flat region", "∂L/∂r = 0", "", where),
        Step("loss", "L at this r", "min(r·A, clip(r)·A)", "", d.value("loss")),
        Step("unclipped", "r·A at this r", "r·A", "", d.value("unclipped")),
        Step("grad", "slope at this r", "∂L/∂r", "", d.value("grad"), display=d.step("grad").display),
        Step("flat", "is this r in the flat region?", "∂L/∂r = 0", "", d.value("flat")),
        Step("picked", "term the min kept", "argmin", "", d.value("picked")),
    )
    meaning = f"Flat where {where}: {why}. At r = {fmt(d.inputs['r'])}: {d.meaning}"
    return Derivation("clip-region", "Where the clipped objective goes flat",
                      dict(d.inputs), steps, "flat_region", meaning)


# --- chapter 4: GAE's λ, from TD to Monte Carlo -----------------------------------------------

#: One short episode: a reward only at the end, and a critic that is roughly right but not quite.
GAE_REWARDS = (0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
GAE_VALUES = (0.3, 0.35, 0.5, 0.6, 0.7, 0.9)
GAE_GAMMA = 0.9


def gae_lambda(lam: float, rewards: Sequence[float] = GAE_REWARDS,
               values: Sequence[float] = GAE_VALUES, gamma: float = GAE_GAMMA) -> Derivation:
    """GAE(γ, λ) on one episode, beside its two ends: λ = 0 (one-step TD) and λ = 1 (Monte Carlo).

    Â_t = Σ_k (γλ)^k δ_{t+k}: the weights (γλ)^k on the TD errors after t, and the horizon
    1/(1 − γλ) over which they fade, say how far ahead Â_0 looks. All three rows come from
    ``calculators.returns`` (the episode ends after the last reward, so V(s_T) = 0).
    """
    from calculators.advantages import returns

    lam = checks.unit_interval("lam", lam)
    now = returns(rewards, values, gamma, lam)
    td = returns(rewards, values, gamma, 0.0)
    mc = returns(rewards, values, gamma, 1.0)
    n = len(rewards)
    gl = gamma * lam
    weights = tuple(gl ** k for k in range(n))
    horizon = math.inf if gl >= 1 else 1 / (1 - gl)
    mc_check = tuple(g - v for g, v in zip(mc.value("returns"), values, strict=True))
    steps = (
        Step("advantages", f"GAE advantages at λ = {fmt(lam)}", "Â_t = Σ_k (γλ)^k δ_{t+k}", "",
             tuple(now.value("advantages"))),
        Step("td", "λ = 0: one-step TD errors", "Â_t = δ_t = r_t + γV(s_t+1) − V(s_t)", "",
             tuple(td.value("advantages"))),
        Step("mc", "λ = 1: Monte Carlo", "Â_t = G_t − V(s_t)", "", tuple(mc.value("advantages"))),
        Step("mc_check", "G_t − V(s_t) from the returns", "G_t − V(s_t)", "", mc_check),
        Step("adv_0", "Â_0 at this λ", "Â_0", "", now.value("adv_0")),
        Step("weights", "weights of δ_0, δ_1, ... in Â_0", "(γλ)^k", f"γλ = {fmt(gl)}", weights),
        Step("horizon", "how far ahead Â_0 looks", "1 / (1 − γλ)", f"1 / (1 − {fmtp(gl)})", horizon,
             display="the whole episode" if math.isinf(horizon) else fmt(horizon)),
    )
    meaning = (f"λ = {fmt(lam)}: Â_0 = {fmt(now.value('adv_0'))}, between the TD error "
               f"{fmt(td.value('adv_0'))} (λ = 0, leans on V) and the Monte Carlo "
               f"{fmt(mc.value('adv_0'))} (λ = 1, leans on the rewards).")
    return Derivation("gae-lambda", "GAE from TD to Monte Carlo", {"lam": lam, "gamma": gamma},
                      steps, "adv_0", meaning)


# --- chapter 7: the temperature dial ------------------------------------------------------------

TEMPERATURE_VALUES = (1.0, 2.0, 3.0)


def temperature_policy(alpha: float, values: Sequence[float] = TEMPERATURE_VALUES) -> Derivation:
    """π(a) ∝ exp(Q(a)/α) over a few actions, its entropy H and SAC's bonus αH."""
    from calculators.information import entropy

    alpha = checks.positive("alpha", alpha)
    values = checks.vector("values", values, min_len=2)
    e = entropy(logits=values, temperature=alpha, alpha=alpha)
    probs = e.value("p_probs")
    best = max(range(len(values)), key=lambda i: values[i])
    steps = (
        Step("probs", "the policy", "π(a) = softmax(Q/α)",
             f"Q = {fmt(tuple(values))}, α = {fmt(alpha)}", tuple(probs)),
        Step("best_prob", f"probability of the best action a{best + 1}", f"π(a{best + 1})", "",
             probs[best]),
        Step("entropy", "entropy", "H = −Σ π ln π", "", e.value("entropy")),
        Step("max_entropy", "the ceiling", "ln n", f"ln {len(values)}", e.value("max_entropy")),
        Step("bonus", "entropy bonus", "α·H", f"{fmt(alpha)} × {fmtp(e.value('entropy'))}",
             e.value("bonus")),
    )
    share = e.value("normalised")
    if share > 0.9:
        shape = "nearly uniform: hot, exploring everything"
    elif probs[best] > 0.9:
        shape = f"nearly greedy: cold, a{best + 1} takes almost everything"
    else:
        shape = "in between: the better actions get more, none get nothing"
    steps += (Step("shape", "shape of the policy", "H / ln n and the best action's share", "",
                   shape),)
    meaning = f"α = {fmt(alpha)}: the policy is {shape}; H = {fmt(e.value('entropy'))} nats."
    return Derivation("temperature", "Softmax policy at temperature α",
                      {"alpha": alpha, "values": tuple(values)}, steps, "entropy", meaning)


# --- chapter 8: the 2x2 map ---------------------------------------------------------------------

QUADRANT_DATA = ("on", "off")
QUADRANT_POLICY = ("stochastic", "deterministic")

_CELLS: dict[tuple[str, str], tuple[tuple[str, ...], str]] = {
    ("on", "stochastic"): (
        ("REINFORCE", "A2C", "NPG", "TRPO", "PPO"),
        "The policy-gradient family: each update needs fresh rollouts of a policy that is a "
        "distribution, so log πθ(a|s) exists and the data is thrown away after the step."),
    ("off", "stochastic"): (
        ("SAC",),
        "An actor-critic on replayed data whose policy is a distribution: the entropy bonus "
        "needs one, and the critic lets old transitions be reused."),
    ("off", "deterministic"): (
        ("DDPG", "TD3"),
        "Actor-critics on replayed data whose actor returns one action μθ(s) and follows the "
        "critic's gradient ∇aQ; exploration is noise added from outside."),
    ("on", "deterministic"): (
        (),
        "Empty: a method here would throw its data away after every update like the on-policy "
        "family, and have no randomness of its own to explore with, like DDPG without its noise. "
        "It would pay both costs and collect neither benefit."),
}

_ALGORITHMS: dict[str, tuple[str, str, str]] = {
    "REINFORCE": ("on", "stochastic", "plain gradient of log πθ from fresh rollouts"),
    "A2C": ("on", "stochastic", "an actor-critic: the gradient weighted by a critic's "
            "bootstrapped advantage, from fresh rollouts"),
    "NPG": ("on", "stochastic", "the same gradient bent by F⁻¹, the Fisher of a distribution"),
    "TRPO": ("on", "stochastic", "surrogate on fresh data, KL(πold‖πnew) ≤ δ between distributions"),
    "PPO": ("on", "stochastic", "clipped ratio πnew/πold on fresh data, a few epochs, then thrown away"),
    "DDPG": ("off", "deterministic", "actor μθ(s) follows ∇aQ on replayed data"),
    "TD3": ("off", "deterministic", "DDPG plus twin critics, delayed actor, target smoothing"),
    "SAC": ("off", "stochastic", "replayed data; the entropy bonus needs a distribution"),
}


def quadrant(data: str, policy: str) -> Derivation:
    """One cell of the 2x2 map (on/off-policy × stochastic/deterministic): who lives there, and why."""
    data, policy = data.lower().removesuffix("-policy"), policy.lower()
    if data not in QUADRANT_DATA:
        raise checks.CalcInputError("data", f"must be 'on' or 'off' (got {data!r})")
    if policy not in QUADRANT_POLICY:
        raise checks.CalcInputError("policy", f"must be 'stochastic' or 'deterministic' (got {policy!r})")
    algorithms, why = _CELLS[(data, policy)]
    names = ", ".join(algorithms) or "(empty)"
    steps = (
        Step("data", "data", "on-policy or off-policy?", "", f"{data}-policy"),
        Step("policy", "policy", "πθ(a|s) or μθ(s)?", "", policy),
        Step("algorithms", "who lives here", "", "", names),
        Step("count", "how many", "", "", len(algorithms)),
        Step("empty", "is the cell empty?", "", "", not algorithms),
        Step("why", "why", "", "", why),
    )
    return Derivation("quadrant", f"{data}-policy × {policy}", {"data": data, "policy": policy},
                      steps, "algorithms", why)


def placement(algorithm: str) -> Derivation:
    """Where one algorithm sits on the 2x2 map, and the one-line reason."""
    key = algorithm.upper()
    if key not in _ALGORITHMS:
        raise checks.CalcInputError("algorithm", f"one of {', '.join(_ALGORITHMS)} (got {algorithm!r})")
    data, policy, why = _ALGORITHMS[key]
    steps = (
        Step("algorithm", "algorithm", "", "", key),
        Step("data", "data", "on-policy or off-policy?", "", f"{data}-policy"),
        Step("policy", "policy", "πθ(a|s) or μθ(s)?", "", policy),
        Step("why", "why it sits there", "", "", why),
    )
    return Derivation("placement", f"{key} on the map", {"algorithm": key}, steps, "why",
                      f"{key}: {data}-policy, {policy} — {why}.")


def quadrant_algorithms(data: str, policy: str) -> tuple[str, ...]:
    """The names in one cell, in the order the chapter lists them."""
    return _CELLS[(data, policy)][0]
