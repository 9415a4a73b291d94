"""KL divergence and entropy, term by term (chapters 2, 3 and 7): categorical and Gaussian."""

from __future__ import annotations

import math
from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp

LN2 = math.log(2.0)


def softmax(logits: Sequence[float], temperature: float = 1.0) -> list[float]:
    """softmax(z / T), computed stably by subtracting the max."""
    scaled = [z / temperature for z in logits]
    top = max(scaled)
    exps = [math.exp(z - top) for z in scaled]
    total = math.fsum(exps)
    return [e / total for e in exps]


def _softmax_steps(param: str, logits: Sequence[float], temperature: float,
                   name: str) -> tuple[list[float], list[Step]]:
    logits = checks.vector(param, logits, min_len=2)
    temperature = checks.positive("temperature", temperature)
    probs = softmax(logits, temperature)
    step = Step(f"{name}_probs", f"{name} = softmax(z / T)", "pᵢ = exp(zᵢ/T) / Σⱼ exp(zⱼ/T)",
                f"z = {fmt(tuple(logits))}, T = {fmt(temperature)}", tuple(probs))
    return probs, [step]


def categorical_kl(p: Sequence[float], q: Sequence[float]) -> float:
    """KL(p‖q) = Σ pᵢ ln(pᵢ/qᵢ) in nats, with 0·ln 0 = 0 and ∞ where q = 0 < p."""
    total = 0.0
    for pi, qi in zip(p, q, strict=True):
        if pi == 0:
            continue
        if qi == 0:
            return math.inf
        total += pi * math.log(pi / qi)
    return max(total, 0.0)


def categorical_entropy(p: Sequence[float]) -> float:
    """H(p) = −Σ pᵢ ln pᵢ in nats."""
    return -math.fsum(pi * math.log(pi) for pi in p if pi > 0)


def _kl_terms(a: Sequence[float], b: Sequence[float], scale: float, an: str,
              bn: str, key: str) -> list[Step]:
    unit_log = "log₂" if scale != 1.0 else "ln"
    steps = []
    for i, (ai, bi) in enumerate(zip(a, b, strict=True), 1):
        if ai == 0:
            value, sub = 0.0, f"0 · {unit_log}(0/{fmt(bi)}) = 0 by convention"
        elif bi == 0:
            value, sub = math.inf, f"{fmt(ai)} · {unit_log}({fmt(ai)}/0)"
        else:
            value = ai * math.log(ai / bi) / scale
            sub = f"{fmt(ai)} · {unit_log}({fmt(ai)} / {fmtp(bi)})"
        steps.append(Step(f"{key}_term_{i}", f"term {i}", f"{an}{i} {unit_log}({an}{i}/{bn}{i})",
                          sub, value))
    return steps


def kl(p: Sequence[float] | None = None, q: Sequence[float] | None = None, *,
       logits_p: Sequence[float] | None = None, logits_q: Sequence[float] | None = None,
       temperature: float = 1.0, bits: bool = False, normalize: bool = False) -> Derivation:
    """KL(p‖q) term by term, and KL(q‖p) beside it to show that KL is not symmetric."""
    steps: list[Step] = []
    if logits_p is not None or logits_q is not None:
        if p is not None or q is not None:
            raise checks.CalcInputError("p", "give probabilities or logits, not both")
        if logits_p is None or logits_q is None:
            raise checks.CalcInputError("logits_p", "--logits-p and --logits-q go together")
        p, sp = _softmax_steps("logits_p", logits_p, temperature, "p")
        q, sq = _softmax_steps("logits_q", logits_q, temperature, "q")
        checks.same_length(("logits_p", "logits_q"), p, q)
        steps += sp + sq
        inputs = {"logits_p": tuple(logits_p), "logits_q": tuple(logits_q),
                  "temperature": temperature}
    else:
        if p is None or q is None:
            raise checks.CalcInputError("p" if p is None else "q", "--p and --q go together")
        p = checks.probabilities("p", p, normalize)
        q = checks.probabilities("q", q, normalize)
        checks.same_length(("p", "q"), p, q)
        inputs = {"p": tuple(p), "q": tuple(q)}
    unit = "bits" if bits else "nats"
    scale = LN2 if bits else 1.0
    forward = categorical_kl(p, q) / scale
    backward = categorical_kl(q, p) / scale
    steps += _kl_terms(p, q, scale, "p", "q", "pq")
    steps.append(Step("kl_pq", f"KL(p‖q) in {unit}", "Σᵢ pᵢ log(pᵢ/qᵢ)", "sum of the terms above",
                      forward))
    steps += _kl_terms(q, p, scale, "q", "p", "qp")
    steps.append(Step("kl_qp", f"KL(q‖p) in {unit}", "Σᵢ qᵢ log(qᵢ/pᵢ)", "sum of the terms above",
                      backward))
    gap = forward - backward if math.isfinite(forward) and math.isfinite(backward) else math.inf
    steps.append(Step("asymmetry", "KL(p‖q) − KL(q‖p)", "not 0 in general", "", gap))
    if forward == 0:
        meaning = "p and q are the same distribution, so both divergences are 0."
    elif math.isinf(forward):
        meaning = "q gives probability 0 to an action p can take: KL(p‖q) is infinite."
    else:
        meaning = (f"KL(p‖q) = {fmt(forward)} {unit} but KL(q‖p) = {fmt(backward)} {unit}: the "
                   "direction matters, so say which one a trust region caps (TRPO caps KL(πold‖πnew)).")
    return Derivation("kl", "KL divergence, term by term", inputs | {"units": unit},
                      tuple(steps), "kl_pq", meaning)


def gaussian_kl_1d(mu1: float, sigma1: float, mu2: float, sigma2: float) -> float:
    """KL(N(μ1,σ1²) ‖ N(μ2,σ2²)) = ln(σ2/σ1) + (σ1² + (μ1−μ2)²)/(2σ2²) − ½ in nats."""
    return math.log(sigma2 / sigma1) + (sigma1 ** 2 + (mu1 - mu2) ** 2) / (2 * sigma2 ** 2) - 0.5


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
    steps = []
    for i, (m1, s1, m2, s2) in enumerate(zip(mu1, sigma1, mu2, sigma2, strict=True), 1):
        steps.append(Step(
            f"dim_{i}", f"dimension {i}", "ln(σ2/σ1) + (σ1² + (μ1−μ2)²)/(2σ2²) − ½",
            f"ln({fmt(s2)}/{fmt(s1)}) + ({fmt(s1)}² + ({fmt(m1)}−{fmt(m2)})²)/(2·{fmt(s2)}²) − ½",
            gaussian_kl_1d(m1, s1, m2, s2) / scale))
        steps.append(Step(
            f"rdim_{i}", f"dimension {i}, reversed", "ln(σ1/σ2) + (σ2² + (μ2−μ1)²)/(2σ1²) − ½",
            f"ln({fmt(s1)}/{fmt(s2)}) + ({fmt(s2)}² + ({fmt(m2)}−{fmt(m1)})²)/(2·{fmt(s1)}²) − ½",
            gaussian_kl_1d(m2, s2, m1, s1) / scale))
    forward = math.fsum(s.value for s in steps if s.key.startswith("dim_"))
    backward = math.fsum(s.value for s in steps if s.key.startswith("rdim_"))
    steps.append(Step("kl_pq", f"KL(p‖q) in {unit}", "Σ over dimensions", "", max(forward, 0.0)))
    steps.append(Step("kl_qp", f"KL(q‖p) in {unit}", "Σ over dimensions", "", max(backward, 0.0)))
    meaning = (f"KL(p‖q) = {fmt(forward)} {unit}, KL(q‖p) = {fmt(backward)} {unit}: equal only when "
               "the two spreads match; a narrower q is punished harder where p spreads.")
    inputs = {"p": f"N(μ={fmt(tuple(mu1))}, σ={fmt(tuple(sigma1))})",
              "q": f"N(μ={fmt(tuple(mu2))}, σ={fmt(tuple(sigma2))})", "units": unit}
    return Derivation("kl", "KL divergence between diagonal Gaussians", inputs, tuple(steps),
                      "kl_pq", meaning)


def entropy(p: Sequence[float] | None = None, *, logits: Sequence[float] | None = None,
            temperature: float = 1.0, alpha: float | None = None, normalize: bool = False,
            bits: bool = False) -> Derivation:
    """H = −Σ pᵢ log pᵢ term by term, ln n as the ceiling, and SAC's bonus αH."""
    steps: list[Step] = []
    if logits is not None:
        if p is not None:
            raise checks.CalcInputError("p", "give probabilities or logits, not both")
        p, steps = _softmax_steps("logits", logits, temperature, "p")
        inputs: dict = {"logits": tuple(logits), "temperature": temperature}
    else:
        if p is None:
            raise checks.CalcInputError("p", "give --p or --logits")
        p = checks.probabilities("p", p, normalize)
        inputs = {"p": tuple(p)}
    scale = LN2 if bits else 1.0
    unit = "bits" if bits else "nats"
    log = "log₂" if bits else "ln"
    for i, pi in enumerate(p, 1):
        value = -pi * math.log(pi) / scale if pi > 0 else 0.0
        sub = f"−{fmt(pi)} · {log} {fmt(pi)}" if pi > 0 else "0 by convention"
        steps.append(Step(f"term_{i}", f"term {i}", f"−p{i} {log} p{i}", sub, value))
    h = categorical_entropy(p) / scale
    n = len(p)
    h_max = math.log(n) / scale
    steps.append(Step("entropy", f"entropy H in {unit}", f"H = −Σᵢ pᵢ {log} pᵢ",
                      "sum of the terms above", h))
    steps.append(Step("max_entropy", "largest possible H", f"{log} n", f"{log} {n}", h_max))
    steps.append(Step("normalised", "normalised entropy", f"H / {log} n",
                      f"{fmt(h)} / {fmtp(h_max)}", h / h_max))
    if alpha is not None:
        alpha = checks.finite("alpha", alpha)
        if alpha < 0:
            raise checks.CalcInputError("alpha", f"the temperature α must be ≥ 0 (got {alpha:g})")
        steps.append(Step("bonus", "entropy bonus", "α·H", f"{fmt(alpha)} × {fmtp(h)}", alpha * h))
        inputs["alpha"] = alpha
    share = h / h_max
    if share > 0.9:
        shape = "close to uniform: the policy is still exploring widely"
    elif share < 0.5:
        shape = "peaked: the policy has nearly committed to one action"
    else:
        shape = "between peaked and uniform"
    meaning = f"H = {fmt(h)} {unit} of at most {fmt(h_max)} ({100 * share:.1f}%): {shape}."
    if alpha is not None:
        meaning += f" SAC pays it α·H = {fmt(alpha * h)} per step."
    return Derivation("entropy", "Entropy of a categorical policy", inputs | {"units": unit},
                      tuple(steps), "entropy", meaning)


def _log1m_tanh_sq(u: float) -> float:
    """ln(1 − tanh²u), computed stably as 2(ln 2 − u − softplus(−2u))."""
    x = -2.0 * u
    softplus = max(x, 0.0) + math.log1p(math.exp(-abs(x)))
    return 2.0 * (LN2 - u - softplus)


def squashed_entropy_1d(mu: float, sigma: float, points: int = 801) -> float:
    """Entropy of a = tanh(u), u ~ N(μ, σ²): H(u) + E[ln(1 − tanh²u)], by Simpson's rule over ±8σ."""
    lo, hi = mu - 8 * sigma, mu + 8 * sigma
    n = points - 1 if (points - 1) % 2 == 0 else points
    h = (hi - lo) / n
    total = 0.0
    for k in range(n + 1):
        u = lo + k * h
        weight = 1 if k in (0, n) else (4 if k % 2 else 2)
        density = math.exp(-0.5 * ((u - mu) / sigma) ** 2) / (sigma * math.sqrt(2 * math.pi))
        total += weight * density * _log1m_tanh_sq(u)
    expectation = total * h / 3
    return 0.5 * math.log(2 * math.pi * math.e * sigma ** 2) + expectation


def entropy_gaussian(sigma: Sequence[float], mu: Sequence[float] | None = None,
                     alpha: float | None = None) -> Derivation:
    """Differential entropy of a diagonal Gaussian, and of its tanh-squashed version (SAC's policy)."""
    sigma = [checks.positive("gaussian", s) for s in checks.vector("gaussian", sigma)]
    mu = [0.0] * len(sigma) if mu is None else checks.vector("mu", mu)
    checks.same_length(("gaussian", "mu"), sigma, mu)
    steps = []
    for i, s in enumerate(sigma, 1):
        steps.append(Step(f"dim_{i}", f"dimension {i}", "½ ln(2πe σ²)", f"½ ln(2πe · {fmt(s)}²)",
                          0.5 * math.log(2 * math.pi * math.e * s * s)))
    h = math.fsum(s.value for s in steps)
    steps.append(Step("entropy", "Gaussian entropy (nats)", "H = Σᵢ ½ ln(2πe σᵢ²)",
                      "sum of the dimensions", h))
    squashed = math.fsum(squashed_entropy_1d(m, s) for m, s in zip(mu, sigma, strict=True))
    steps.append(Step("squashed_entropy", "after a = tanh(u)",
                      "H(u) + E[Σᵢ ln(1 − tanh² uᵢ)]", f"μ = {fmt(tuple(mu))}, numerical",
                      squashed))
    inputs: dict = {"sigma": tuple(sigma), "mu": tuple(mu)}
    if alpha is not None:
        alpha = checks.finite("alpha", alpha)
        if alpha < 0:
            raise checks.CalcInputError("alpha", f"the temperature α must be ≥ 0 (got {alpha:g})")
        steps.append(Step("bonus", "entropy bonus of the squashed policy", "α·H(tanh u)",
                          f"{fmt(alpha)} × {fmtp(squashed)}", alpha * squashed))
        inputs["alpha"] = alpha
    meaning = (f"A Gaussian with these spreads has H = {fmt(h)} nats; squashed into (−1, 1) by tanh "
               f"it has {fmt(squashed)}. Differential entropy can be negative.")
    notes = ("SAC squashes u into a = tanh(u), so log π(a|s) = log N(u; μ, σ²) − Σᵢ ln(1 − tanh² uᵢ). "
             "Forget that correction and the entropy SAC tunes α against is wrong, worst near ±1.",)
    return Derivation("entropy", "Entropy of a diagonal Gaussian policy", inputs, tuple(steps),
                      "entropy", meaning, notes=notes)
