"""The probability ratio and PPO's clipped surrogate (chapters 3 to 5), worked step by step.

The scalar functions ``clipped_objective`` and ``clipped_objective_grad`` are the single
definition of L_CLIP for one sample; the JAX PPO loss is tested against them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, Table, fmt, fmtp

DEFAULT_EPS = 0.2
#: A ratio beyond this factor (or below its inverse) is called extreme: a few such samples
#: dominate an importance-sampled average.
EXTREME_RATIO = 10.0
#: exp(x) overflows a float beyond this x.
LOG_FLOAT_MAX = math.log(1.7976931348623157e308)


def clip_value(r: float, eps: float) -> float:
    """clip(r, 1−ε, 1+ε)."""
    return min(max(r, 1.0 - eps), 1.0 + eps)


def clipped_objective(r: float, adv: float, eps: float = DEFAULT_EPS) -> float:
    """L = min(r·A, clip(r, 1−ε, 1+ε)·A) for one sample."""
    return min(r * adv, clip_value(r, eps) * adv)


def _at(r: float, edge: float) -> bool:
    return math.isclose(r, edge, rel_tol=1e-9, abs_tol=1e-12)


def kink(r: float, adv: float, eps: float) -> bool:
    """True where L is not differentiable in r: r = 1+ε with A > 0, or r = 1−ε with A < 0."""
    return (adv > 0 and _at(r, 1 + eps)) or (adv < 0 and _at(r, 1 - eps))


def clipped_objective_grad(r: float, adv: float, eps: float = DEFAULT_EPS) -> float:
    """∂L/∂r: A where the unclipped term r·A is the one the min keeps, else 0.

    At a kink (see ``kink``) the two one-sided slopes differ: A on the band's side and 0 beyond.
    This returns the band-side slope A there; callers that care test ``kink`` first.
    """
    if adv == 0:
        return 0.0
    if kink(r, adv, eps):
        return adv
    if adv > 0:
        return adv if r < 1 + eps else 0.0
    return adv if r > 1 - eps else 0.0


def _picked(r: float, adv: float, eps: float) -> str:
    unclipped, clipped = r * adv, clip_value(r, eps) * adv
    if math.isclose(unclipped, clipped, rel_tol=1e-12, abs_tol=1e-15):
        return "both (equal)"
    return "unclipped" if unclipped < clipped else "clipped"


def _gradient_label(r: float, adv: float, eps: float) -> str:
    """The lecture's gradient column: yes, edge, no — flat, or yes — punished!"""
    if adv == 0:
        return "no — A = 0"
    if kink(r, adv, eps):
        return "edge"
    grad = clipped_objective_grad(r, adv, eps)
    if grad == 0:
        return "no — flat"
    outside = r > 1 + eps or r < 1 - eps
    return "yes — punished!" if outside else "yes"


def ratio(new: float | None = None, old: float | None = None, *, logp_new: float | None = None,
          logp_old: float | None = None, eps: float = DEFAULT_EPS) -> Derivation:
    """r = πnew(a|s) / πold(a|s), from probabilities or log-probabilities, against the band."""
    eps = checks.epsilon("eps", eps)
    if new is not None or old is not None:
        if logp_new is not None or logp_old is not None:
            raise checks.CalcInputError("new", "give probabilities or log-probabilities, not both")
        if new is None or old is None:
            raise checks.CalcInputError("old" if old is None else "new",
                                        "--new and --old go together")
        new = checks.finite("new", new)
        old = checks.finite("old", old)
        if not 0 < new <= 1:
            raise checks.CalcInputError("new", f"a probability must lie in (0, 1] (got {new:g})")
        if not 0 < old <= 1:
            raise checks.CalcInputError("old", f"a probability must lie in (0, 1] (got {old:g})")
        r = checks.fits("r = πnew/πold", new / old, {"old": old})
        first = Step("ratio", "probability ratio", "r = πnew(a|s) / πold(a|s)",
                     f"{fmt(new)} / {fmtp(old)}", r)
        inputs = {"new": new, "old": old, "eps": eps}
        steps = [first]
    else:
        if logp_new is None or logp_old is None:
            raise checks.CalcInputError("new", "give --new and --old, or --logp-new and --logp-old")
        logp_new = checks.finite("logp_new", logp_new)
        logp_old = checks.finite("logp_old", logp_old)
        logs = {"logp_new": logp_new, "logp_old": logp_old}
        diff = checks.fits("log πnew − log πold", logp_new - logp_old, logs)
        if diff > LOG_FLOAT_MAX:
            raise checks.beyond_range("r = exp(log πnew − log πold)", logs)
        r = math.exp(diff)
        steps = [
            Step("log_ratio", "log-ratio", "log r = log πnew − log πold",
                 f"{fmt(logp_new)} − {fmtp(logp_old)}", diff),
            Step("ratio", "probability ratio", "r = exp(log r)", f"exp({fmt(diff)})", r),
        ]
        inputs = {"logp_new": logp_new, "logp_old": logp_old, "eps": eps}
    lower, upper = 1 - eps, 1 + eps
    inside = lower <= r <= upper
    steps += [
        Step("lower", "lower edge of the band", "1 − ε", f"1 − {fmtp(eps)}", lower),
        Step("upper", "upper edge of the band", "1 + ε", f"1 + {fmtp(eps)}", upper),
        Step("inside", "inside the band?", "1 − ε ≤ r ≤ 1 + ε",
             f"{fmt(lower)} ≤ {fmt(r)} ≤ {fmt(upper)}", inside),
        Step("weight", "weight relative to an on-policy sample", "r", "", r,
             display=f"{fmt(r)}×"),
    ]
    if inside:
        meaning = (f"r = {fmt(r)} is inside [{fmt(lower)}, {fmt(upper)}]: the new policy is close "
                   f"to the old one here, and the sample counts {fmt(r)} times its honest weight.")
    elif r >= EXTREME_RATIO or r <= 1 / EXTREME_RATIO:
        meaning = (f"r = {fmt(r)}: this one sample counts {fmt(r)} times its honest weight; a few "
                   "like it swamp the importance-sampled estimate. This is why the step needs a leash.")
    else:
        side = "above" if r > upper else "below"
        meaning = (f"r = {fmt(r)} is {side} the band [{fmt(lower)}, {fmt(upper)}]: the sample counts "
                   f"{fmt(r)} times its honest weight, and PPO's clip would stop rewarding a "
                   "further move.")
    return Derivation("ratio", "Importance ratio", inputs, tuple(steps), "ratio", meaning)


def clip(r: float, adv: float, eps: float = DEFAULT_EPS) -> Derivation:
    """L_CLIP for one sample: min(r·A, clip(r, 1−ε, 1+ε)·A), which term won, and ∂L/∂r."""
    r = checks.positive("r", r)
    adv = checks.finite("adv", adv)
    eps = checks.epsilon("eps", eps)
    lo, hi = 1 - eps, 1 + eps
    cr = clip_value(r, eps)
    unclipped = checks.fits("r·A", r * adv, {"r": r, "adv": adv})
    clipped = checks.fits("clip(r, 1−ε, 1+ε)·A", cr * adv, {"adv": adv})
    loss = min(unclipped, clipped)
    picked = _picked(r, adv, eps)
    grad = clipped_objective_grad(r, adv, eps)
    at_kink = kink(r, adv, eps)
    flat = grad == 0 and not at_kink
    grad_display = (f"{fmt(adv)} inside the band, 0 beyond (edge)" if at_kink else fmt(grad))
    steps = (
        Step("unclipped", "unclipped term", "r·A", f"{fmt(r)} × {fmtp(adv)}", unclipped),
        Step("clipped_ratio", "clipped ratio", "clip(r, 1−ε, 1+ε)",
             f"clip({fmt(r)}, {fmt(lo)}, {fmt(hi)})", cr),
        Step("clipped", "clipped term", "clip(r, 1−ε, 1+ε)·A", f"{fmt(cr)} × {fmtp(adv)}", clipped),
        Step("loss", "the objective", "L = min(r·A, clip(r)·A)",
             f"min({fmt(unclipped)}, {fmt(clipped)})", loss),
        Step("picked", "term the min kept", "argmin", f"{fmt(unclipped)} vs {fmtp(clipped)}", picked),
        Step("grad", "gradient of L in r", "∂L/∂r", "A if r·A is kept, else 0", grad,
             display=grad_display),
        Step("flat", "flat (zero gradient)?", "∂L/∂r = 0", "", flat),
    )
    if adv == 0:
        meaning = "A = 0: the sample carries no signal, so L = 0 and nothing moves."
    elif at_kink:
        meaning = (f"r sits on the edge {fmt(r)}: moving r further out earns nothing more, "
                   "moving it back inside still changes L.")
    elif flat:
        where = f"r > 1+ε = {fmt(hi)}" if adv > 0 else f"r < 1−ε = {fmt(lo)}"
        meaning = (f"Flat: with A {'>' if adv > 0 else '<'} 0 and {where} the clipped term wins, "
                   "so the gradient is 0 and SGD stops pushing this ratio further.")
    elif r > hi or r < lo:
        meaning = ("Punished: the ratio moved the wrong way for this advantage, the min keeps the "
                   f"unclipped r·A = {fmt(unclipped)}, and its gradient {fmt(grad)} pulls r back.")
    else:
        meaning = (f"Inside the band: both terms agree, L = r·A = {fmt(loss)}, and the gradient "
                   f"{fmt(grad)} still moves r.")
    return Derivation("clip", "PPO clipped objective (one sample)", {"r": r, "adv": adv, "eps": eps},
                      steps, "loss", meaning)


def clip_table(rs: Sequence[float], adv: float, eps: float = DEFAULT_EPS,
               places: int = 2) -> Derivation:
    """The clip worked at several ratios, as one table shaped like the lecture's chapter 5 tables."""
    if not rs:
        raise checks.CalcInputError("r", "needs at least one ratio")
    rows = [clip(r, adv, eps) for r in rs]
    adv_v, eps_v = rows[0].inputs["adv"], rows[0].inputs["eps"]
    cells, values = [], []
    for d in rows:
        r, picked = d.inputs["r"], d.value("picked")
        outside = r > 1 + eps or r < 1 - eps
        loss_cell = fmt(d.value("loss"), places)
        if outside and not picked.startswith("both"):
            loss_cell += f" ({picked})"
        label = _gradient_label(r, d.inputs["adv"], d.inputs["eps"])
        cells.append((fmt(r, places), fmt(d.value("unclipped"), places),
                      fmt(d.value("clipped_ratio"), places), fmt(d.value("clipped"), places),
                      loss_cell, label))
        values.append((r, d.value("unclipped"), d.value("clipped_ratio"), d.value("clipped"),
                       d.value("loss"), label))
    sign = "+" if adv_v > 0 else ""
    # the rows on a kink: the lecture's "edge", where the two one-sided slopes of L differ
    kinks = tuple(i for i, d in enumerate(rows) if kink(d.inputs["r"], adv_v, eps_v))
    table = Table(
        title=f"A = {sign}{fmt(adv_v)}, ε = {fmt(eps_v)}, band [{fmt(1 - eps_v)}, {fmt(1 + eps_v)}]",
        columns=("ratio r", "r·A (unclipped)", "clip(r)", "clip(r)·A", "min → L", "gradient?"),
        rows=tuple(cells), values=tuple(values), highlight=kinks,
    )
    flat_rs = [fmt(d.inputs["r"]) for d in rows if d.value("flat")]
    steps = tuple(
        Step(f"loss_{i}", f"L at r = {fmt(d.inputs['r'])}", "min(r·A, clip(r)·A)",
             f"min({fmt(d.value('unclipped'))}, {fmt(d.value('clipped'))})", d.value("loss"))
        for i, d in enumerate(rows)
    ) + (Step("flat_ratios", "ratios where L is flat", "∂L/∂r = 0", "", tuple(
        d.inputs["r"] for d in rows if d.value("flat")), display=", ".join(flat_rs) or "none"),)
    if adv_v > 0:
        meaning = (f"A good action: L rises with r until r = 1+ε = {fmt(1 + eps_v)}, then the clip "
                   "freezes it; pushing r higher earns nothing.")
    elif adv_v < 0:
        meaning = (f"A bad action: L is flat below r = 1−ε = {fmt(1 - eps_v)}, but above the band "
                   "the min keeps the unclipped term, so a mistake is still punished.")
    else:
        meaning = "A = 0: every row is 0 and flat."
    return Derivation("clip", "PPO clipped objective, swept over r",
                      {"r": tuple(d.inputs["r"] for d in rows), "adv": adv_v, "eps": eps_v},
                      steps, "flat_ratios", meaning, tables=(table,), children=tuple(rows))


def ppo_loss(r: float, adv: float, value: float, ret: float, eps: float = DEFAULT_EPS,
             entropy: float = 0.0, vf_coef: float = 0.5, ent_coef: float = 0.0) -> Derivation:
    """PPO's whole loss for one sample, the quantity SGD descends:

    L = −L_CLIP + c_v·½(V(s) − R̂)² − c_H·H(π(·|s)).
    """
    d = clip(r, adv, eps)
    value = checks.finite("value", value)
    ret = checks.finite("ret", ret)
    entropy = checks.finite("entropy", entropy)
    vf_coef = checks.finite("vf_coef", vf_coef)
    ent_coef = checks.finite("ent_coef", ent_coef)
    for name, x in (("vf_coef", vf_coef), ("ent_coef", ent_coef)):
        if x < 0:
            raise checks.CalcInputError(name, f"a loss weight must be ≥ 0 (got {x:g})")
    sources = {"value": value, "ret": ret, "vf_coef": vf_coef, "ent_coef": ent_coef,
               "entropy": entropy, "r": r, "adv": adv}
    l_clip = d.value("loss")
    error = checks.fits("V − R̂", value - ret, sources)
    value_loss = checks.fits("½(V − R̂)²", 0.5 * error * error, sources)
    weighted_value = checks.fits("c_v·½(V − R̂)²", vf_coef * value_loss, sources)
    bonus = checks.fits("c_H·H", ent_coef * entropy, sources)
    total = checks.total("L", (-l_clip, weighted_value, -bonus), sources)
    steps = (
        Step("l_clip", "clipped objective", "L_CLIP = min(r·A, clip(r)·A)",
             f"min({fmt(d.value('unclipped'))}, {fmt(d.value('clipped'))})", l_clip),
        Step("policy_loss", "policy loss (descended)", "−L_CLIP", f"−{fmtp(l_clip)}", -l_clip + 0.0),
        Step("value_error", "critic's error", "V(s) − R̂", f"{fmt(value)} − {fmtp(ret)}", error),
        Step("value_loss", "value loss", "½(V(s) − R̂)²", f"½ × {fmtp(error)}²", value_loss),
        Step("weighted_value", "weighted value loss", "c_v·½(V − R̂)²",
             f"{fmt(vf_coef)} × {fmtp(value_loss)}", weighted_value),
        Step("entropy_bonus", "entropy bonus (subtracted)", "c_H·H", f"{fmt(ent_coef)} × {fmtp(entropy)}",
             bonus),
        Step("total", "PPO's loss", "L = −L_CLIP + c_v·½(V − R̂)² − c_H·H",
             f"{fmtp(-l_clip + 0.0)} + {fmtp(weighted_value)} − {fmtp(bonus)}", total),
    )
    meaning = (f"SGD descends L = {fmt(total)}: lowering it raises L_CLIP, pulls V(s) = {fmt(value)} "
               f"toward the return R̂ = {fmt(ret)}"
               + (f" and pays {fmt(bonus)} for entropy." if ent_coef else "; with c_H = 0 entropy "
                  "earns nothing."))
    inputs = {"r": d.inputs["r"], "adv": d.inputs["adv"], "eps": d.inputs["eps"], "value": value,
              "ret": ret, "entropy": entropy, "vf_coef": vf_coef, "ent_coef": ent_coef}
    return Derivation("ppo-loss", "PPO's whole loss (one sample)", inputs, steps, "total", meaning)


def ratio_batch(rs: Sequence[float], eps: float = DEFAULT_EPS,
                target_kl: float | None = None) -> Derivation:
    """A minibatch's ratios as PPO watches them: the clip fraction and the approximate KL.

    clip fraction = mean(|r − 1| > ε); approximate KL(πold‖πnew) = mean((r − 1) − ln r), which is
    ≥ 0 for every sample (the estimator PPO's early stop compares with ``target_kl``).
    """
    rs = [checks.positive("r", x) for x in checks.vector("r", rs)]
    eps = checks.epsilon("eps", eps)
    if target_kl is not None:
        target_kl = checks.positive("target_kl", target_kl)
    n = len(rs)
    outside = [abs(x - 1) > eps and not (_at(x, 1 + eps) or _at(x, 1 - eps)) for x in rs]
    # (r − 1) − ln r loses every digit to cancellation near r = 1: −log1p(x) + x is exact there
    terms = [(x - 1) - math.log1p(x - 1) if abs(x - 1) < 0.5 else (x - 1) - math.log(x) for x in rs]
    sources = {"r": rs}
    kl_est = checks.total("mean((r − 1) − ln r)", terms, sources) / n
    frac = sum(outside) / n
    steps = [
        Step("outside", "ratios outside the band", f"|r − 1| > ε = {fmt(eps)}",
             ", ".join(fmt(x) for x, o in zip(rs, outside, strict=True) if o) or "none", sum(outside)),
        Step("clip_fraction", "clip fraction", "mean(|r − 1| > ε)", f"{sum(outside)} / {n}", frac),
        Step("approx_kl", "approximate KL(πold‖πnew)", "mean((r − 1) − ln r)",
             f"({' + '.join(fmt(t) for t in terms)}) / {n}" if n > 1 else fmt(terms[0]), kl_est),
    ]
    inputs: dict = {"r": tuple(rs), "eps": eps}
    if target_kl is not None:
        stop = kl_est > target_kl
        steps.append(Step("stop", "stop the epochs early?", "approx KL > target_kl",
                          f"{fmt(kl_est)} > {fmt(target_kl)}", stop))
        inputs["target_kl"] = target_kl
        verdict = (" Above target_kl: PPO stops this update's epochs here." if stop else
                   " Below target_kl: the epochs go on.")
    else:
        verdict = ""
    meaning = (f"{fmt(100 * frac, digits=3)}% of the ratios left the band, although the clip gave "
               f"them no slope; the batch's estimated KL is {fmt(kl_est)}.{verdict}")
    return Derivation("ratios", "A minibatch of ratios: clip fraction and KL", inputs, tuple(steps),
                      "approx_kl", meaning)
