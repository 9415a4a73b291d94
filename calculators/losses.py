"""The losses the algorithms descend, worked over a small batch (chapters 0, 4, 6).

    ppo_batch       PPO's whole loss over a minibatch: ratios from log-probabilities, the
                    advantages normalised over the batch, −mean L_CLIP + c_v·½ mean (V − R̂)²
                    − c_H·mean H
    reward_to_go    Ĝt = rt + γ(1 − donet)·Ĝt+1 over a rollout that crosses episode ends,
                    bootstrapped with V(s_T) after its last step
    policy_gradient REINFORCE's loss −mean(log π(a|s)·(Ĝ − V(s))) with those returns
    twin_td         the twin critics' TD loss for one sample: one target y from the *target*
                    critics' min, and both online critics' squared errors to it
    polyak          the target networks' step φ′ ← τφ + (1 − τ)φ′

Plain floats (the inputs are a handful of numbers); every value that leaves the float range is
an error naming an input, never ∞ or nan.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp
from calculators.policy import clip_value

#: What the library adds to the spread before dividing by it (algorithms/ppo.py).
NORM_EPS = 1e-8


def _mean(values: Sequence[float], what: str, sources: dict) -> float:
    return checks.total(what, values, sources) / len(values)


def normalised(values: Sequence[float], sources: dict | None = None) -> tuple[float, float,
                                                                             list[float]]:
    """(mean, spread, (A − mean) / (spread + 1e−8)): the spread is the population standard
    deviation, as ``jnp.std`` computes it."""
    sources = sources or {"adv": list(values)}
    mean = _mean(values, "mean(A)", sources)
    spread = math.sqrt(_mean([(a - mean) * (a - mean) for a in values], "var(A)", sources))
    return mean, spread, checks.all_fit("a normalised advantage",
                                        ((a - mean) / (spread + NORM_EPS) for a in values),
                                        sources)


def ppo_batch(logp_new: Sequence[float], logp_old: Sequence[float], adv: Sequence[float],
              value: Sequence[float], ret: Sequence[float], entropy: Sequence[float] | None = None,
              eps: float = 0.2, vf_coef: float = 0.5, ent_coef: float = 0.0,
              raw: bool = False) -> Derivation:
    """PPO's loss over a minibatch, the number its SGD descends (``raw``: the advantages as
    given, not normalised over the batch)."""
    logp_new = checks.vector("logp_new", logp_new)
    logp_old = checks.vector("logp_old", logp_old)
    adv = checks.vector("adv", adv)
    value = checks.vector("value", value)
    ret = checks.vector("ret", ret)
    entropy = [0.0] * len(adv) if entropy is None else checks.vector("entropy", entropy)
    checks.same_length(("logp_new", "logp_old", "adv", "value", "ret", "entropy"), logp_new,
                       logp_old, adv, value, ret, entropy)
    eps = checks.epsilon("eps", eps)
    for name, x in (("vf_coef", vf_coef), ("ent_coef", ent_coef)):
        if checks.finite(name, x) < 0:
            raise checks.CalcInputError(name, f"a loss weight must be ≥ 0 (got {x:g})")
    sources = {"logp_new": logp_new, "logp_old": logp_old, "adv": adv, "value": value,
               "ret": ret, "entropy": entropy, "vf_coef": vf_coef, "ent_coef": ent_coef}
    log_ratios = checks.all_fit("log πnew − log πold", (a - b for a, b in
                                                        zip(logp_new, logp_old, strict=True)),
                                sources)
    if max(log_ratios) > 709:
        raise checks.beyond_range("r = exp(log πnew − log πold)", sources)
    ratios = [math.exp(x) for x in log_ratios]
    if raw:
        mean, spread, a_hat = 0.0, 1.0, list(adv)
    else:
        mean, spread, a_hat = normalised(adv, sources)
    terms = checks.all_fit("min(r·Â, clip(r)·Â)", (min(r * a, clip_value(r, eps) * a)
                                                     for r, a in zip(ratios, a_hat, strict=True)),
                           sources)
    policy_loss = -_mean(terms, "mean L_CLIP", sources) + 0.0
    value_loss = 0.5 * _mean([(v - r) * (v - r) for v, r in zip(value, ret, strict=True)],
                             "½ mean (V − R̂)²", sources)
    mean_entropy = _mean(entropy, "mean H", sources)
    total = checks.total("L", (policy_loss, vf_coef * value_loss, -ent_coef * mean_entropy),
                         sources)
    steps = [
        Step("ratios", "the ratios", "r = exp(log πnew − log πold)", "", tuple(ratios)),
    ]
    if not raw:
        steps += [
            Step("adv_mean", "the advantages' mean", "mean(Â)", "", mean),
            Step("adv_std", "their spread", "std(Â)", "", spread),
            Step("adv_norm", "normalised advantages", "(Â − mean) / (std + 1e−8)", "",
                 tuple(a_hat)),
        ]
    steps += [
        Step("l_clip", "clipped objective per sample", "min(r·Â, clip(r, 1−ε, 1+ε)·Â)", "",
             tuple(terms)),
        Step("policy_loss", "policy loss (descended)", "−mean L_CLIP", "", policy_loss),
        Step("value_loss", "value loss", "½ mean (V(s) − R̂)²", "", value_loss),
        Step("entropy", "mean entropy", "mean H(π(·|s))", "", mean_entropy),
        Step("total", "PPO's loss", "L = −L_CLIP + c_v·½(V − R̂)² − c_H·H",
             f"{fmtp(policy_loss)} + {fmt(vf_coef)} × {fmtp(value_loss)} − {fmt(ent_coef)} × "
             f"{fmtp(mean_entropy)}", total),
    ]
    meaning = (f"SGD descends L = {fmt(total)}: lowering −L_CLIP raises the clipped objective, "
               f"the value term pulls V toward R̂"
               + (", and the entropy term pays for spread." if ent_coef else
                  "; with c_H = 0 entropy earns nothing.")
               + ("" if raw else " The advantages were normalised over this batch first, so "
                  "ε bites the same whatever the rewards' scale."))
    inputs = {"logp_new": tuple(logp_new), "logp_old": tuple(logp_old), "adv": tuple(adv),
              "value": tuple(value), "ret": tuple(ret), "entropy": tuple(entropy), "eps": eps,
              "vf_coef": vf_coef, "ent_coef": ent_coef, "raw": raw}
    return Derivation("ppo-batch", "PPO's loss over a minibatch", inputs, tuple(steps), "total",
                      meaning)


def reward_to_go(rewards: Sequence[float], dones: Sequence[float], gamma: float,
                 last_value: float = 0.0) -> list[float]:
    """Ĝt = rt + γ(1 − donet)·Ĝt+1 backward in time, starting from Ĝ_T = V(s_T)."""
    out = [0.0] * len(rewards)
    running = last_value
    for t in reversed(range(len(rewards))):
        running = rewards[t] + gamma * (1.0 - dones[t]) * running
        out[t] = running
    return out


def _dones(param: str, dones: Sequence[float]) -> list[float]:
    out = checks.vector(param, dones)
    if any(d not in (0.0, 1.0) for d in out):
        raise checks.CalcInputError(param, "each entry is 1 (the episode ended after that step) "
                                    "or 0")
    return out


def policy_gradient(rewards: Sequence[float], logp: Sequence[float],
                    dones: Sequence[float] | None = None, values: Sequence[float] | None = None,
                    gamma: float = 0.99, last_value: float = 0.0) -> Derivation:
    """REINFORCE over one rollout: the reward-to-go Ĝt (no bootstrap across an episode end, V(s_T)
    after the last step), the advantage Ĝt − V(st), and the loss −mean(log π(at|st)·Ât) whose
    gradient is −ĝ."""
    rewards = checks.vector("rewards", rewards)
    logp = checks.vector("logp", logp)
    dones = [0.0] * len(rewards) if dones is None else _dones("dones", dones)
    values = [0.0] * len(rewards) if values is None else checks.vector("values", values)
    checks.same_length(("rewards", "logp", "dones", "values"), rewards, logp, dones, values)
    gamma = checks.unit_interval("gamma", gamma)
    last_value = checks.finite("last_value", last_value)
    sources = {"rewards": rewards, "logp": logp, "values": values, "last_value": last_value}
    returns = checks.all_fit("a reward-to-go Ĝt", reward_to_go(rewards, dones, gamma, last_value),
                             sources)
    advantages = checks.all_fit("Ĝt − V(st)", (g - v for g, v in zip(returns, values,
                                                                     strict=True)), sources)
    weighted = checks.all_fit("log π·Â", (lp * a for lp, a in zip(logp, advantages,
                                                                    strict=True)), sources)
    loss = -_mean(weighted, "mean log π·Â", sources) + 0.0
    n = len(rewards)
    steps: list[Step] = []
    for t in reversed(range(n)):
        later = fmtp(returns[t + 1]) if t + 1 < n else f"{fmtp(last_value)} (V(s_T))"
        steps.append(Step(f"return_{t}", f"reward-to-go at t = {t}",
                          f"Ĝ{t} = r{t} + γ(1 − done{t})·Ĝ{t + 1}",
                          f"{fmt(rewards[t])} + {fmtp(gamma)} × {fmtp(1 - dones[t])} × {later}",
                          returns[t]))
    steps += [
        Step("returns", "rewards-to-go", "Ĝt", "by t", tuple(returns)),
        Step("advantages", "advantages (baseline subtracted)", "Ât = Ĝt − V(st)", "by t",
             tuple(advantages)),
        Step("weighted", "log π weighted by the advantage", "log π(at|st)·Ât", "by t",
             tuple(weighted)),
        Step("loss", "REINFORCE's loss", "−mean(log π(a|s)·Â)", "", loss),
    ]
    meaning = ("Descending this loss raises log π of actions that did better than V(s) expected "
               "(Â > 0) and lowers the others; the baseline changes no expectation, only the "
               "noise.")
    inputs = {"rewards": tuple(rewards), "logp": tuple(logp), "dones": tuple(dones),
              "values": tuple(values), "gamma": gamma, "last_value": last_value}
    return Derivation("pg-loss", "REINFORCE: reward-to-go, baseline, loss", inputs,
                      tuple(steps), "loss", meaning)


def twin_td(r: float, q1: float, q2: float, q1_next: float, q2_next: float,
            gamma: float = 0.99, done: bool = False) -> Derivation:
    """The twin critics' TD loss for one sample: y = r + γ(1 − done)·min(Q′1, Q′2)(s′, a′) from the
    *target* critics, then (Q1(s, a) − y)² + (Q2(s, a) − y)²."""
    r = checks.finite("r", r)
    q1, q2 = checks.finite("q1", q1), checks.finite("q2", q2)
    q1_next, q2_next = checks.finite("q1_next", q1_next), checks.finite("q2_next", q2_next)
    gamma = checks.unit_interval("gamma", gamma)
    sources = {"r": r, "q1": q1, "q2": q2, "q1_next": q1_next, "q2_next": q2_next}
    low = min(q1_next, q2_next)
    mask = 0.0 if done else 1.0
    y = checks.fits("y", r + gamma * mask * low, sources)
    e1 = checks.fits("Q1 − y", q1 - y, sources)
    e2 = checks.fits("Q2 − y", q2 - y, sources)
    l1 = checks.fits("(Q1 − y)²", e1 * e1, sources)
    l2 = checks.fits("(Q2 − y)²", e2 * e2, sources)
    loss = checks.fits("loss", l1 + l2, sources)
    steps = (
        Step("min_next", "the target critics' smaller value", "min(Q′1, Q′2)(s′, a′)",
             f"min({fmt(q1_next)}, {fmt(q2_next)})", low),
        Step("target", "the shared target", "y = r + γ(1 − done)·min Q′",
             f"{fmt(r)} + {fmtp(gamma)} × {fmt(mask)} × {fmtp(low)}", y),
        Step("loss_1", "first critic's squared error", "(Q1(s, a) − y)²",
             f"({fmt(q1)} − {fmtp(y)})²", l1),
        Step("loss_2", "second critic's squared error", "(Q2(s, a) − y)²",
             f"({fmt(q2)} − {fmtp(y)})²", l2),
        Step("loss", "the critics' loss", "(Q1 − y)² + (Q2 − y)²", f"{fmt(l1)} + {fmtp(l2)}",
             loss),
    )
    meaning = (f"Both critics regress on one y = {fmt(y)}, built from the target critics' "
               "smaller value: neither critic's optimism reaches the target, and the target "
               "moves only as fast as the target networks trail the online ones.")
    inputs = {"r": r, "q1": q1, "q2": q2, "q1_next": q1_next, "q2_next": q2_next,
              "gamma": gamma, "done": done}
    return Derivation("twin-td", "Twin critics' TD loss (one sample)", inputs, steps, "loss",
                      meaning)


def polyak(target: Sequence[float], online: Sequence[float], tau: float = 0.005) -> Derivation:
    """One Polyak step of target weights toward the online ones: φ′ ← τφ + (1 − τ)φ′."""
    target = checks.vector("target", target)
    online = checks.vector("online", online)
    checks.same_length(("target", "online"), target, online)
    tau = checks.unit_interval("tau", tau)
    sources = {"target": target, "online": online}
    new = checks.all_fit("τφ + (1 − τ)φ′", (tau * o + (1 - tau) * t
                                           for t, o in zip(target, online, strict=True)),
                         sources)
    moved = checks.all_fit("the move", (checks.settled(n - t, n, t)
                                        for n, t in zip(new, target, strict=True)), sources)
    # about 1/τ updates; a τ so small that 1/τ leaves the float range never moves the target
    horizon = 1 / tau if tau > 1 / 1.7976931348623157e308 else math.inf
    steps = (
        Step("new_target", "the target weights after the step", "φ′ ← τφ + (1 − τ)φ′",
             f"{fmt(tau)} × {fmtp(tuple(online))} + {fmtp(1 - tau)} × {fmtp(tuple(target))}",
             tuple(new)),
        Step("moved", "how far each moved", "τ·(φ − φ′)", "", tuple(moved)),
        Step("horizon", "updates the target averages over", "about 1/τ", f"1 / {fmtp(tau)}",
             horizon if math.isfinite(horizon) else 0.0,
             display=fmt(horizon) if math.isfinite(horizon) else "never moves"),
    )
    if tau == 1:
        meaning = "τ = 1 copies the online weights: a hard update, and the target chases itself."
    elif not math.isfinite(horizon):
        meaning = "τ = 0 freezes the target: the TD target never learns anything new."
    else:
        meaning = (f"Each step moves the target a fraction τ = {fmt(tau)} of the way to the online "
                   f"weights, so it is an average of them over about {fmt(horizon)} updates: "
                   "the TD target drifts slowly instead of chasing itself.")
    inputs = {"target": tuple(target), "online": tuple(online), "tau": tau}
    return Derivation("polyak", "Polyak averaging of target weights", inputs, steps,
                      "new_target", meaning)
