"""SAC's squashed policy and its temperature (chapter 7): the tanh correction and α's own step.

SAC samples u ~ N(μ, σ²) and acts a = tanh(u). The density of a follows from the change of
variables, log π(a) = log N(u; μ, σ²) − ln(1 − tanh²u), and α is learned by descending
L(α) = −log α · (log π(a|s) + H̄) toward the target entropy H̄ = −dim(A), as
``algorithms/sac.py`` does.
"""

from __future__ import annotations

import math

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp

LN2 = math.log(2.0)
_HALF_LN_2PI = 0.5 * math.log(2 * math.pi)
#: exp(x) overflows a float beyond this x.
_LOG_FLOAT_MAX = math.log(1.7976931348623157e308)


def log_one_minus_tanh2(u: float) -> float:
    """ln(1 − tanh²u) = 2(ln 2 − |u| − ln(1 + e^{−2|u|})), finite even where tanh u rounds to ±1."""
    a = abs(u)
    return 2 * (LN2 - a - math.log1p(math.exp(-2 * a)))


def squash(u: float, mu: float = 0.0, sigma: float = 1.0) -> Derivation:
    """log π(a) of a = tanh(u) for u ~ N(μ, σ²): the Gaussian's log-density and the correction."""
    u = checks.finite("u", u)
    mu = checks.finite("mu", mu)
    sigma = checks.positive("sigma", sigma)
    sources = {"u": u, "mu": mu, "sigma": sigma}
    gap = checks.fits("u − μ", u - mu, sources)
    z = checks.fits("z = (u − μ)/σ", gap / sigma, sources)
    half_z2 = checks.fits("½z²", 0.5 * z * z, sources)
    log_n = checks.fits("log N(u; μ, σ²)", -half_z2 - math.log(sigma) - _HALF_LN_2PI, sources)
    correction = checks.fits("ln(1 − tanh²u)", log_one_minus_tanh2(u), sources)
    log_pi = checks.fits("log π(a)", log_n - correction, sources)
    a = math.tanh(u)
    steps = (
        Step("action", "the action", "a = tanh(u)", f"tanh({fmt(u)})", a),
        Step("z", "standardised sample", "z = (u − μ)/σ", f"({fmt(u)} − {fmtp(mu)}) / {fmtp(sigma)}",
             z),
        Step("log_gaussian", "log-density of u", "log N(u; μ, σ²) = −½z² − ln σ − ½ ln 2π",
             f"−½ × {fmtp(z)}² − ln {fmtp(sigma)} − ½ ln 2π", log_n),
        Step("log_jacobian", "log of the squash's slope", "ln(1 − tanh²u)",
             f"2(ln 2 − |{fmt(u)}| − ln(1 + e^(−2·|{fmt(u)}|)))", correction),
        Step("log_pi", "log-density of the action", "log π(a) = log N(u) − ln(1 − tanh²u)",
             f"{fmt(log_n)} − {fmtp(correction)}", log_pi),
        Step("correction", "what the correction adds", "−ln(1 − tanh²u)", f"−{fmtp(correction)}",
             -correction + 0.0),
    )
    meaning = (f"tanh squeezes u = {fmt(u)} to a = {fmt(a)}, piling up density: log π(a) = "
               f"{fmt(log_pi)}, not log N(u) = {fmt(log_n)}. Forget the correction and every "
               f"entropy estimate −log π is off by {fmt(-correction)}.")
    return Derivation("squash", "tanh-squashed Gaussian: log π(a)", {"u": u, "mu": mu,
                      "sigma": sigma}, steps, "log_pi", meaning)


def alpha_step(alpha: float, logp: float, dim: float = 1.0, target: float | None = None,
               lr: float = 0.01) -> Derivation:
    """One gradient step on SAC's temperature: L(α) = −log α·(log π + H̄), descended in log α.

    ∂L/∂log α = −(log π + H̄) = H − H̄ with H = −log π the entropy estimate, so α grows when the
    policy's entropy is below the target H̄ = −dim(A) and shrinks when it is above.
    """
    alpha = checks.positive("alpha", alpha)
    logp = checks.finite("logp", logp)
    lr = checks.positive("lr", lr)
    if target is None:
        dim = checks.positive("dim", dim)
        if dim != int(dim):
            raise checks.CalcInputError("dim", f"the action dimension is a whole number (got {dim:g})")
        h_bar, h_formula, h_sub = -dim, "H̄ = −dim(A)", f"−{fmt(dim)}"
    else:
        h_bar, h_formula, h_sub = checks.finite("target", target), "H̄ (given)", ""
    sources = {"alpha": alpha, "logp": logp, "lr": lr, "target": h_bar}
    gap = checks.fits("log π + H̄", logp + h_bar, sources)
    log_alpha = math.log(alpha)
    loss = checks.fits("−log α·(log π + H̄)", -log_alpha * gap, sources)
    grad = -gap + 0.0
    move = checks.fits("η·∂L/∂log α", lr * grad, sources)
    new_log_alpha = checks.fits("log α − η·∂L/∂log α", log_alpha - move, sources)
    if new_log_alpha > _LOG_FLOAT_MAX:
        raise checks.beyond_range("α = exp(log α)", sources)
    new_alpha = math.exp(new_log_alpha)
    entropy = -logp + 0.0
    direction = "rises" if new_alpha > alpha else "falls" if new_alpha < alpha else "stays"
    steps = (
        Step("target", "target entropy", h_formula, h_sub, h_bar),
        Step("entropy", "entropy estimate from the sample", "H ≈ −log π(a|s)", f"−{fmtp(logp)}",
             entropy),
        Step("gap", "log π + H̄", "log π(a|s) + H̄ = H̄ − H", f"{fmt(logp)} + {fmtp(h_bar)}", gap),
        Step("loss", "α's loss", "L(α) = −log α · (log π + H̄)", f"−ln {fmtp(alpha)} × {fmtp(gap)}",
             loss),
        Step("grad", "its gradient in log α", "∂L/∂log α = −(log π + H̄)", f"−{fmtp(gap)}", grad),
        Step("new_log_alpha", "log α after one step", "log α − η·∂L/∂log α",
             f"{fmt(log_alpha)} − {fmtp(lr)} × {fmtp(grad)}", new_log_alpha),
        Step("new_alpha", "α after one step", "exp(log α)", f"exp({fmt(new_log_alpha)})", new_alpha),
        Step("direction", "which way α moves", "rises if H < H̄, falls if H > H̄",
             f"H = {fmt(entropy)} {'<' if entropy < h_bar else '>' if entropy > h_bar else '='} "
             f"H̄ = {fmt(h_bar)}", direction),
    )
    if direction == "rises":
        why = "the policy is less random than the target, so entropy gets dearer"
    elif direction == "falls":
        why = "the policy is more random than the target, so entropy gets cheaper"
    else:
        why = "the entropy is on target"
    meaning = (f"H ≈ {fmt(entropy)} against the target H̄ = {fmt(h_bar)}: α {direction} from "
               f"{fmt(alpha)} to {fmt(new_alpha)}; {why}.")
    inputs: dict = {"alpha": alpha, "logp": logp, "lr": lr}
    inputs |= {"dim": dim} if target is None else {"target": h_bar}
    return Derivation("sac-alpha", "SAC's temperature step", inputs, steps, "new_alpha", meaning)
