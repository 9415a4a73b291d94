"""KL divergence and entropy, term by term (chapters 2, 3 and 7): categorical and Gaussian."""

from __future__ import annotations

import math
from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp

LN2 = math.log(2.0)


def log_softmax(logits: Sequence[float], temperature: float = 1.0) -> list[float]:
    """ln softmax(z / T)ᵢ = (zᵢ − max z)/T − ln Σⱼ exp((zⱼ − max z)/T).

    Nothing large is exponentiated, so a probability that underflows to 0 keeps a finite log
    (a logit gap of 1000 gives ln p = −1000, not ln 0).
    """
    top = max(logits)
    scaled = []
    for z in logits:
        gap = z - top
        # z − max z overflows only for logits near ±1.8e308 of opposite signs; then z/T − max/T
        # is the gap (still finite when T ≥ 1, −∞ otherwise: a probability that is 0 in floats)
        scaled.append(gap / temperature if math.isfinite(gap) else z / temperature - top / temperature)
    norm = math.log(math.fsum(math.exp(s) for s in scaled))  # the largest term is exp(0) = 1
    return [s - norm for s in scaled]


def softmax(logits: Sequence[float], temperature: float = 1.0) -> list[float]:
    """softmax(z / T), the exponential of ``log_softmax``."""
    return [math.exp(lp) for lp in log_softmax(logits, temperature)]


def _softmax_steps(param: str, logits: Sequence[float], temperature: float,
                   name: str) -> tuple[list[float], list[float], list[Step]]:
    """(probabilities, their logs, the step showing them) for logits put through softmax(z / T)."""
    logits = checks.vector(param, logits, min_len=2)
    temperature = checks.positive("temperature", temperature)
    logs = log_softmax(logits, temperature)
    probs = [math.exp(lp) for lp in logs]
    step = Step(f"{name}_probs", f"{name} = softmax(z / T)", f"{name}ᵢ = exp(zᵢ/T) / Σⱼ exp(zⱼ/T)",
                f"z = {fmt(tuple(logits))}, T = {fmt(temperature)}", tuple(probs))
    return probs, logs, [step]


def _log(p: float) -> float:
    return math.log(p) if p > 0 else -math.inf


def categorical_kl(p: Sequence[float], q: Sequence[float]) -> float:
    """KL(p‖q) = Σ pᵢ (ln pᵢ − ln qᵢ) in nats, with 0·ln 0 = 0 and ∞ where q = 0 < p."""
    terms = [pi * (math.log(pi) - _log(qi)) for pi, qi in zip(p, q, strict=True) if pi > 0]
    return max(math.fsum(terms), 0.0)


def categorical_kl_logp(logp: Sequence[float], logq: Sequence[float]) -> float:
    """KL(p‖q) = Σ pᵢ (ln pᵢ − ln qᵢ) from log-probabilities, pᵢ = exp(ln pᵢ), in nats.

    Nothing is exponentiated and logged back, so a probability of e^−800 keeps its term; a
    ln pᵢ of −∞ (an action p never takes) adds 0, and a ln qᵢ of −∞ where p can act gives ∞.
    """
    terms = []
    for lp, lq in zip(logp, logq, strict=True):
        if lp == -math.inf:
            continue
        if lq == -math.inf:
            return math.inf
        terms.append(math.exp(lp) * (lp - lq))
    return max(math.fsum(terms), 0.0)


def categorical_entropy(p: Sequence[float]) -> float:
    """H(p) = −Σ pᵢ ln pᵢ in nats."""
    return -math.fsum(pi * math.log(pi) for pi in p if pi > 0)


def _kl_terms(a: Sequence[float], la: Sequence[float], b: Sequence[float], lb: Sequence[float],
              scale: float, an: str, bn: str, key: str, from_logits: bool) -> list[Step]:
    """The terms aᵢ (ln aᵢ − ln bᵢ) of KL(a‖b), from the probabilities and their logs.

    From probabilities a term is written aᵢ ln(aᵢ/bᵢ), and ∞ where bᵢ = 0 < aᵢ; from logits it is
    aᵢ (ln aᵢ − ln bᵢ) with the logs of the log-softmax, so it stays finite where bᵢ underflows.
    """
    log = "log₂" if scale != 1.0 else "ln"
    over = " / ln 2" if scale != 1.0 else ""
    steps = []
    for i, (ai, lai, bi, lbi) in enumerate(zip(a, la, b, lb, strict=True), 1):
        if from_logits:
            formula = f"{an}{i} (ln {an}{i} − ln {bn}{i}){over}"
            if lai == -math.inf:  # aᵢ is 0 in floats, and so is its term
                value, sub = 0.0, f"{an}{i} = 0, so the term is 0"
            else:
                value = ai * checks.settled(lai - lbi, lai, lbi) / scale
                sub = f"{fmt(ai)} · ({fmt(lai)} − {fmtp(lbi)}){over}"
        else:
            formula = f"{an}{i} {log}({an}{i}/{bn}{i})"
            if ai == 0:
                value, sub = 0.0, f"0 · {log}(0/{fmt(bi)}) = 0 by convention"
            elif bi == 0:
                value, sub = math.inf, f"{fmt(ai)} · {log}({fmt(ai)}/0)"
            else:
                value = ai * checks.settled(lai - lbi, lai, lbi) / scale
                sub = f"{fmt(ai)} · {log}({fmt(ai)} / {fmtp(bi)})"
        steps.append(Step(f"{key}_term_{i}", f"term {i}", formula, sub, value))
    return steps


def _kl_meaning(forward: float, backward: float, unit: str) -> str:
    if forward == 0 and backward == 0:
        return "p and q are the same distribution, so both divergences are 0."
    if math.isinf(forward) and math.isinf(backward):
        return ("p and q each give probability 0 to an action the other can take: KL(p‖q) and "
                "KL(q‖p) are both infinite, and their difference is undefined.")
    if math.isinf(forward):
        return (f"q gives probability 0 to an action p can take: KL(p‖q) is infinite, while "
                f"KL(q‖p) = {fmt(backward)} {unit}.")
    if math.isinf(backward):
        return (f"p gives probability 0 to an action q can take: KL(q‖p) is infinite, while "
                f"KL(p‖q) = {fmt(forward)} {unit}; the direction matters (TRPO caps KL(πold‖πnew)).")
    if math.isclose(forward, backward, rel_tol=1e-9):
        return (f"KL(p‖q) = KL(q‖p) = {fmt(forward)} {unit}: p and q mirror each other here; in "
                "general the direction matters (TRPO caps KL(πold‖πnew)).")
    return (f"KL(p‖q) = {fmt(forward)} {unit} but KL(q‖p) = {fmt(backward)} {unit}: the "
            "direction matters, so say which one a trust region caps (TRPO caps KL(πold‖πnew)).")


def _asymmetry(forward: float, backward: float) -> Step:
    """KL(p‖q) − KL(q‖p): −∞ when only KL(q‖p) is infinite, undefined when both are."""
    sub = f"{fmt(forward)} − {fmtp(backward)}"
    if math.isinf(forward) and math.isinf(backward):
        return Step("asymmetry", "KL(p‖q) − KL(q‖p)", "not 0 in general", sub, math.nan,
                    display="undefined")
    return Step("asymmetry", "KL(p‖q) − KL(q‖p)", "not 0 in general", sub, forward - backward)


def kl(p: Sequence[float] | None = None, q: Sequence[float] | None = None, *,
       logits_p: Sequence[float] | None = None, logits_q: Sequence[float] | None = None,
       temperature: float = 1.0, bits: bool = False, normalize: bool = False) -> Derivation:
    """KL(p‖q) term by term, and KL(q‖p) beside it to show that KL is not symmetric.

    From logits it works in log space (log-softmax), so a divergence of 1000 nats is 1000, not ∞.
    """
    steps: list[Step] = []
    from_logits = logits_p is not None or logits_q is not None
    if from_logits:
        if p is not None or q is not None:
            raise checks.CalcInputError("p", "give probabilities or logits, not both")
        if logits_p is None or logits_q is None:
            raise checks.CalcInputError("logits_p", "--logits-p and --logits-q go together")
        p, lp, sp = _softmax_steps("logits_p", logits_p, temperature, "p")
        q, lq, sq = _softmax_steps("logits_q", logits_q, temperature, "q")
        checks.same_length(("logits_p", "logits_q"), p, q)
        steps += sp + sq
        inputs = {"logits_p": tuple(logits_p), "logits_q": tuple(logits_q),
                  "temperature": temperature}
        sources: dict = {"logits_p": logits_p, "logits_q": logits_q, "temperature": temperature}
    else:
        if p is None or q is None:
            raise checks.CalcInputError("p" if p is None else "q", "--p and --q go together")
        p = checks.probabilities("p", p, normalize)
        q = checks.probabilities("q", q, normalize)
        checks.same_length(("p", "q"), p, q)
        lp, lq = [_log(x) for x in p], [_log(x) for x in q]
        inputs = {"p": tuple(p), "q": tuple(q)}
        sources = {"p": p, "q": q}
    unit = "bits" if bits else "nats"
    scale = LN2 if bits else 1.0
    pq = _kl_terms(p, lp, q, lq, scale, "p", "q", "pq", from_logits)
    qp = _kl_terms(q, lq, p, lp, scale, "q", "p", "qp", from_logits)
    if from_logits:  # every probability of a softmax is > 0: each KL is finite, if it fits a float
        forward = checks.total("KL(p‖q)", (s.value for s in pq), sources)
        backward = checks.total("KL(q‖p)", (s.value for s in qp), sources)
    else:  # each term is ∞ (a q of 0) or below 746 in size
        forward, backward = (math.fsum(s.value for s in terms) for terms in (pq, qp))
    forward, backward = max(forward, 0.0), max(backward, 0.0)
    steps += pq
    steps.append(Step("kl_pq", f"KL(p‖q) in {unit}", "Σᵢ pᵢ log(pᵢ/qᵢ)", "sum of the terms above",
                      forward))
    steps += qp
    steps.append(Step("kl_qp", f"KL(q‖p) in {unit}", "Σᵢ qᵢ log(qᵢ/pᵢ)", "sum of the terms above",
                      backward))
    steps.append(_asymmetry(forward, backward))
    return Derivation("kl", "KL divergence, term by term", inputs | {"units": unit},
                      tuple(steps), "kl_pq", _kl_meaning(forward, backward, unit))


def _half_expm1_minus(y: float) -> float:
    """½(eʸ − 1 − y), without cancellation near y = 0; ∞ where eʸ overflows."""
    if abs(y) < 1e-2:  # the series y²/2! + y³/3! + …, to well below float precision
        term, total = y * y / 2, 0.0
        for k in range(3, 12):
            total += term
            term *= y / k
        return total / 2
    try:
        return (math.expm1(y) - y) / 2
    except OverflowError:
        return math.inf


def gaussian_kl_1d(mu1: float, sigma1: float, mu2: float, sigma2: float) -> float:
    """KL(N(μ1,σ1²) ‖ N(μ2,σ2²)) = ln(σ2/σ1) + (σ1² + (μ1−μ2)²)/(2σ2²) − ½ in nats.

    Worked as ½(r² − 1) − ln r + ½d² with ln r = ln σ1 − ln σ2 and d = (μ1 − μ2)/σ2, so that σ's
    1e200 apart neither divide by 0 nor overflow on the way: the result is ∞ only where the
    divergence itself is beyond the float range.
    """
    log_r = math.log(sigma1) - math.log(sigma2)
    gap = mu1 - mu2
    d = gap / sigma2 if math.isfinite(gap) else mu1 / sigma2 - mu2 / sigma2
    return _half_expm1_minus(2 * log_r) + 0.5 * d * d


def kl_gaussian(mu1: Sequence[float], sigma1: Sequence[float], mu2: Sequence[float],
                sigma2: Sequence[float], bits: bool = False) -> Derivation:
    """KL between two diagonal Gaussians in closed form, one dimension at a time."""
    mu1 = checks.vector("gaussian", mu1)
    mu2 = checks.vector("gaussian", mu2)
    sigma1 = [checks.positive("gaussian", s) for s in sigma1]
    sigma2 = [checks.positive("gaussian", s) for s in sigma2]
    checks.same_length(("gaussian", "gaussian"), mu1, sigma1, mu2, sigma2)
    unit = "bits" if bits else "nats"
    scale = LN2 if bits else 1.0
    over = " / ln 2" if bits else ""
    sources = {"gaussian": mu1 + sigma1 + mu2 + sigma2}

    def dimension(key: str, label: str, ma: float, sa: float, mb: float, sb: float) -> Step:
        formula = "ln(σ2/σ1) + (σ1² + (μ1−μ2)²)/(2σ2²) − ½"
        if key.startswith("r"):
            formula = "ln(σ1/σ2) + (σ2² + (μ2−μ1)²)/(2σ1²) − ½"
        sub = f"ln({fmt(sb)}/{fmt(sa)}) + ({fmt(sa)}² + ({fmt(ma)}−{fmtp(mb)})²)/(2·{fmt(sb)}²) − ½"
        if bits:
            formula, sub = f"({formula}){over}", f"({sub}){over}"
        what = f"KL({'q‖p' if key.startswith('r') else 'p‖q'}) in dimension {key.rpartition('_')[2]}"
        value = checks.fits(what, gaussian_kl_1d(ma, sa, mb, sb) / scale, sources)
        return Step(key, label, formula, sub, value)

    steps = []
    for i, (m1, s1, m2, s2) in enumerate(zip(mu1, sigma1, mu2, sigma2, strict=True), 1):
        steps.append(dimension(f"dim_{i}", f"dimension {i}", m1, s1, m2, s2))
        steps.append(dimension(f"rdim_{i}", f"dimension {i}, reversed", m2, s2, m1, s1))
    forward = checks.total("KL(p‖q)", (s.value for s in steps if s.key.startswith("dim_")), sources)
    backward = checks.total("KL(q‖p)", (s.value for s in steps if s.key.startswith("rdim_")),
                            sources)
    steps.append(Step("kl_pq", f"KL(p‖q) in {unit}", "Σ over dimensions", "", max(forward, 0.0)))
    steps.append(Step("kl_qp", f"KL(q‖p) in {unit}", "Σ over dimensions", "", max(backward, 0.0)))
    meaning = (f"KL(p‖q) = {fmt(forward)} {unit}, KL(q‖p) = {fmt(backward)} {unit}: equal only when "
               "the two spreads match; a narrower q is punished harder where p spreads.")
    inputs = {"p": f"N(μ={fmt(tuple(mu1))}, σ={fmt(tuple(sigma1))})",
              "q": f"N(μ={fmt(tuple(mu2))}, σ={fmt(tuple(sigma2))})", "units": unit}
    return Derivation("kl", "KL divergence between diagonal Gaussians", inputs, tuple(steps),
                      "kl_pq", meaning)


def _alpha(alpha: float) -> float:
    alpha = checks.finite("alpha", alpha)
    if alpha < 0:
        raise checks.CalcInputError("alpha", f"the temperature α must be ≥ 0 (got {alpha:g})")
    return alpha


def entropy(p: Sequence[float] | None = None, *, logits: Sequence[float] | None = None,
            temperature: float = 1.0, alpha: float | None = None, normalize: bool = False,
            bits: bool = False) -> Derivation:
    """H = −Σ pᵢ log pᵢ term by term, ln n as the ceiling, and SAC's bonus αH."""
    steps: list[Step] = []
    if logits is not None:
        if p is not None:
            raise checks.CalcInputError("p", "give probabilities or logits, not both")
        p, logs, steps = _softmax_steps("logits", logits, temperature, "p")
        inputs: dict = {"logits": tuple(logits), "temperature": temperature}
    else:
        if p is None:
            raise checks.CalcInputError("p", "give --p or --logits")
        p = checks.probabilities("p", p, normalize)
        logs = [_log(x) for x in p]
        inputs = {"p": tuple(p)}
    scale = LN2 if bits else 1.0
    unit = "bits" if bits else "nats"
    log = "log₂" if bits else "ln"
    terms = []
    for i, (pi, lpi) in enumerate(zip(p, logs, strict=True), 1):
        # from the log-softmax's logs: a p that underflows to 0 gives a term of 0, not 0·(−∞)
        value = -pi * lpi / scale + 0.0 if pi > 0 else 0.0
        sub = f"−{fmt(pi)} · {log} {fmt(pi)}" if pi > 0 else "0 by convention"
        terms.append(Step(f"term_{i}", f"term {i}", f"−p{i} {log} p{i}", sub, value))
    steps += terms
    h = max(math.fsum(s.value for s in terms), 0.0)
    n = len(p)
    h_max = math.log(n) / scale
    steps.append(Step("entropy", f"entropy H in {unit}", f"H = −Σᵢ pᵢ {log} pᵢ",
                      "sum of the terms above", h))
    steps.append(Step("max_entropy", "largest possible H", f"{log} n", f"{log} {n}", h_max))
    steps.append(Step("normalised", "normalised entropy", f"H / {log} n",
                      f"{fmt(h)} / {fmtp(h_max)}", h / h_max))
    if alpha is not None:
        alpha = _alpha(alpha)
        bonus = checks.fits("the bonus α·H", alpha * h, {"alpha": alpha})
        steps.append(Step("bonus", "entropy bonus", "α·H", f"{fmt(alpha)} × {fmtp(h)}", bonus))
        inputs["alpha"] = alpha
    share = h / h_max
    if share > 0.9:
        shape = "close to uniform: the policy is still exploring widely"
    elif share < 0.5:
        shape = "peaked: the policy has nearly committed to one action"
    else:
        shape = "between peaked and uniform"
    meaning = f"H = {fmt(h)} {unit} of at most {fmt(h_max)} ({fmt(100 * share, digits=3)}%): {shape}."
    if alpha is not None:
        meaning += f" SAC pays it α·H = {fmt(alpha * h)} per step."
    return Derivation("entropy", "Entropy of a categorical policy", inputs | {"units": unit},
                      tuple(steps), "entropy", meaning)


def _mean_abs(mu: float, sigma: float) -> float:
    """E|u| for u ~ N(μ, σ²) in closed form: σ√(2/π)·exp(−μ²/2σ²) + μ·erf(μ/(σ√2))."""
    z = mu / sigma
    if math.isinf(z):  # σ is negligible beside μ
        return abs(mu)
    return sigma * math.sqrt(2 / math.pi) * math.exp(-0.5 * z * z) + mu * math.erf(z / math.sqrt(2))


#: ln(1 + e^{−2|u|}) is below 1e−34 beyond |u| = 40: the softplus part is integrated up to there.
_SOFTPLUS_REACH = 40.0
#: Simpson intervals on each side of u = 0 (the softplus part has a kink there); a
#: multiple of 4, for the Richardson step.
_SIMPSON_INTERVALS = 1024


def _simpson(values: Sequence[float], h: float) -> float:
    """Simpson's rule over equally spaced samples (an odd number of them)."""
    inner = math.fsum(values[1:-1:2]) * 4 + math.fsum(values[2:-1:2]) * 2
    return (values[0] + inner + values[-1]) * h / 3


def _softplus_part(mu: float, sigma: float, intervals: int = _SIMPSON_INTERVALS) -> float:
    """E[ln(1 + e^{−2|u|})] for u = μ + σz, z ~ N(0, 1), by Simpson's rule in z on each side of
    u = 0, over |z| ≤ 12 and |u| ≤ 40 (in z, so no σ ever divides a density)."""
    z_lo = max(-12.0, (-_SOFTPLUS_REACH - mu) / sigma)
    z_hi = min(12.0, (_SOFTPLUS_REACH - mu) / sigma)
    z_zero = min(max(-mu / sigma, z_lo), z_hi)  # where u = 0
    total = 0.0
    for a, b in ((z_lo, z_zero), (z_zero, z_hi)):
        if not a < b:
            continue
        h = (b - a) / intervals
        values = [math.exp(-0.5 * z * z) * math.log1p(math.exp(-2 * abs(mu + sigma * z)))
                  for z in (a + k * h for k in range(intervals + 1))]
        fine = _simpson(values, h)
        coarse = _simpson(values[::2], 2 * h)
        total += fine + (fine - coarse) / 15  # Richardson: Simpson's h⁴ error cancels
    return total / math.sqrt(2 * math.pi)


def log1m_tanh_squared(u: float) -> float:
    """ln(1 − tanh²u) = 2(ln 2 − |u| − ln(1 + e^{−2|u|})): finite where tanh u rounds to ±1."""
    a = abs(u)
    return 2 * (LN2 - a - math.log1p(math.exp(-2 * a)))


def squashed_gaussian_log_prob(u: Sequence[float], mu: Sequence[float],
                               log_std: Sequence[float]) -> float:
    """log π(a) of a = tanh(u), u ~ N(μ, σ²) per dimension, σ = e^{log σ} (SAC's policy, ch. 7).

    The change of variables a = tanh(u) divides the density by |da/du| = 1 − tanh²u, so
    log π(a) = Σᵢ [log N(uᵢ; μᵢ, σᵢ²) − ln(1 − tanh²uᵢ)].
    """
    total = []
    for ui, mi, ls in zip(u, mu, log_std, strict=True):
        z = (ui - mi) * math.exp(-ls)
        total.append(-0.5 * z * z - ls - 0.5 * math.log(2 * math.pi) - log1m_tanh_squared(ui))
    return math.fsum(total)


def squashed_entropy_1d(mu: float, sigma: float) -> float:
    """Entropy of a = tanh(u), u ~ N(μ, σ²): H(u) + E[ln(1 − tanh²u)].

    ln(1 − tanh²u) = 2 ln 2 − 2|u| − 2 ln(1 + e^{−2|u|}): E|u| has a closed form, and only the last,
    bounded part is integrated numerically, where it lives (|u| < 40, within ±12σ of μ). So a wide
    σ (50, 1e200) costs no accuracy: the old Simpson's rule over ±8σ stepped over the bend at 0.
    """
    gaussian = 0.5 * math.log(2 * math.pi * math.e) + math.log(sigma)
    return gaussian + 2 * LN2 - 2 * _mean_abs(mu, sigma) - 2 * _softplus_part(mu, sigma)


def entropy_gaussian(sigma: Sequence[float], mu: Sequence[float] | None = None,
                     alpha: float | None = None) -> Derivation:
    """Differential entropy of a diagonal Gaussian, and of its tanh-squashed version (SAC's policy)."""
    sigma = [checks.positive("gaussian", s) for s in checks.vector("gaussian", sigma)]
    mu = [0.0] * len(sigma) if mu is None else checks.vector("mu", mu)
    checks.same_length(("gaussian", "mu"), sigma, mu)
    sources: dict = {"gaussian": sigma, "mu": mu}
    steps = []
    for i, s in enumerate(sigma, 1):
        # ½ ln(2πe) + ln σ: σ² would underflow or overflow for σ = 1e−200 or 1e200
        steps.append(Step(f"dim_{i}", f"dimension {i}", "½ ln(2πe σ²)", f"½ ln(2πe · {fmt(s)}²)",
                          0.5 * math.log(2 * math.pi * math.e) + math.log(s)))
    h = math.fsum(s.value for s in steps)
    steps.append(Step("entropy", "Gaussian entropy (nats)", "H = Σᵢ ½ ln(2πe σᵢ²)",
                      "sum of the dimensions", h))
    squashed = checks.total("the squashed entropy",
                            (squashed_entropy_1d(m, s) for m, s in zip(mu, sigma, strict=True)),
                            sources)
    steps.append(Step("squashed_entropy", "after a = tanh(u)",
                      "H(u) + E[Σᵢ ln(1 − tanh² uᵢ)]", f"μ = {fmt(tuple(mu))}, numerical",
                      squashed))
    inputs: dict = {"sigma": tuple(sigma), "mu": tuple(mu)}
    if alpha is not None:
        alpha = _alpha(alpha)
        bonus = checks.fits("the bonus α·H(tanh u)", alpha * squashed, sources | {"alpha": alpha})
        steps.append(Step("bonus", "entropy bonus of the squashed policy", "α·H(tanh u)",
                          f"{fmt(alpha)} × {fmtp(squashed)}", bonus))
        inputs["alpha"] = alpha
    meaning = (f"A Gaussian with these spreads has H = {fmt(h)} nats; squashed into (−1, 1) by tanh "
               f"it has {fmt(squashed)}. Differential entropy can be negative.")
    notes = ("SAC squashes u into a = tanh(u), so log π(a|s) = log N(u; μ, σ²) − Σᵢ ln(1 − tanh² uᵢ). "
             "Forget that correction and the entropy SAC tunes α against is wrong, worst near ±1.",)
    return Derivation("entropy", "Entropy of a diagonal Gaussian policy", inputs, tuple(steps),
                      "entropy", meaning, notes=notes)
