"""Bellman targets of TD3 and SAC with the twin-critic min, line by line (chapters 6 and 7)."""

from __future__ import annotations

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp


def _common(r: float, gamma: float, q1: float, q2: float) -> tuple[float, float, float, float]:
    return (checks.finite("r", r), checks.unit_interval("gamma", gamma),
            checks.finite("q1", q1), checks.finite("q2", q2))


def td3_target(r: float, gamma: float, q1: float, q2: float, done: bool = False, *,
               mu_next: float | None = None, noise: float = 0.2, noise_clip: float = 0.5,
               z: float = 0.0, low: float = -1.0, high: float = 1.0) -> Derivation:
    """y = r + γ(1 − d)·min(Q1′(s′, ã), Q2′(s′, ã)), with ã the smoothed target action if given."""
    r, gamma, q1, q2 = _common(r, gamma, q1, q2)
    steps: list[Step] = []
    inputs: dict = {"r": r, "gamma": gamma, "q1": q1, "q2": q2, "done": bool(done)}
    if mu_next is not None:
        mu_next = checks.finite("mu_next", mu_next)
        noise = checks.finite("noise", noise)
        noise_clip = checks.finite("noise_clip", noise_clip)
        z = checks.finite("z", z)
        low, high = checks.finite("low", low), checks.finite("high", high)
        if noise < 0:
            raise checks.CalcInputError("noise", f"the noise scale σ must be ≥ 0 (got {noise:g})")
        if noise_clip <= 0:
            raise checks.CalcInputError("noise_clip", f"the noise clip c must be > 0 (got {noise_clip:g})")
        if not low < high:
            raise checks.CalcInputError("low", f"--low must be below --high (got {low:g}, {high:g})")
        raw = checks.fits("ε = σ·z", noise * z, {"noise": noise, "z": z})
        clipped = min(max(raw, -noise_clip), noise_clip)
        action = min(max(checks.settled(mu_next + clipped, mu_next, clipped), low), high)
        steps += [
            Step("noise", "target-policy noise", "ε = σ·z, z ~ N(0, 1)", f"{fmt(noise)} × {fmtp(z)}", raw),
            Step("clipped_noise", "clipped noise", "clip(ε, −c, c)",
                 f"clip({fmt(raw)}, −{fmt(noise_clip)}, {fmt(noise_clip)})", clipped),
            Step("target_action", "smoothed target action", "ã = clip(μ′(s′) + clip(ε), low, high)",
                 f"clip({fmt(mu_next)} + {fmtp(clipped)}, {fmt(low)}, {fmt(high)})", action),
        ]
        inputs |= {"mu_next": mu_next, "noise": noise, "noise_clip": noise_clip, "z": z,
                   "low": low, "high": high}
    min_q = min(q1, q2)
    not_done = 0.0 if done else 1.0
    sources = {"r": r, "q1": q1, "q2": q2}
    bootstrap, bootstrap_q1 = gamma * not_done * min_q, gamma * not_done * q1
    target = checks.settled(checks.fits("y = r + γ(1 − d)·min Q′", r + bootstrap, sources),
                            r, bootstrap)
    single = checks.settled(checks.fits("r + γ(1 − d)·Q1′", r + bootstrap_q1, sources),
                            r, bootstrap_q1)
    gap = checks.settled(checks.fits("DDPG − TD3", single - target, sources), single, target)
    steps += [
        Step("min_q", "twin-critic minimum", "min(Q1′(s′,ã), Q2′(s′,ã))", f"min({fmt(q1)}, {fmt(q2)})",
             min_q),
        Step("not_done", "bootstrap mask", "1 − d", "1 − 1" if done else "1 − 0", not_done),
        Step("target", "TD3 target", "y = r + γ(1 − d)·min Q′",
             f"{fmt(r)} + {fmtp(gamma)} × {fmtp(not_done)} × {fmtp(min_q)}", target),
        Step("single_target", "DDPG's target with Q1′ alone", "r + γ(1 − d)·Q1′",
             f"{fmt(r)} + {fmtp(gamma)} × {fmtp(not_done)} × {fmtp(q1)}", single),
        Step("gap", "how much the min lowers the target", "DDPG − TD3", f"{fmt(single)} − {fmtp(target)}",
             gap),
    ]
    if done:
        meaning = "s′ is terminal (done = 1): nothing is bootstrapped, the target is the reward alone."
    else:
        meaning = (f"Taking the smaller critic lowers the target by {fmt(gap)}: an error "
                   "that makes one critic too optimistic is not copied into the target.")
    return Derivation("td3-target", "TD3 Bellman target", inputs, tuple(steps), "target", meaning)


def sac_target(r: float, gamma: float, q1: float, q2: float, alpha: float, logp: float,
               done: bool = False) -> Derivation:
    """y = r + γ(1 − d)·(min(Q1′, Q2′)(s′, a′) − α log π(a′|s′)), a′ ~ π(·|s′)."""
    r, gamma, q1, q2 = _common(r, gamma, q1, q2)
    alpha = checks.finite("alpha", alpha)
    if alpha < 0:
        raise checks.CalcInputError("alpha", f"the temperature α must be ≥ 0 (got {alpha:g})")
    logp = checks.finite("logp", logp)
    min_q = min(q1, q2)
    sources = {"r": r, "q1": q1, "q2": q2, "alpha": alpha, "logp": logp}
    bonus = checks.fits("−α log π(a′|s′)", -alpha * logp, {"alpha": alpha, "logp": logp}) + 0.0
    soft = checks.settled(checks.fits("V(s′) = min Q′ − α log π(a′|s′)", min_q + bonus, sources),
                          min_q, bonus)
    not_done = 0.0 if done else 1.0
    bootstrap = gamma * not_done * soft
    target = checks.settled(checks.fits("y = r + γ(1 − d)·V(s′)", r + bootstrap, sources),
                            r, bootstrap)
    steps = (
        Step("min_q", "twin-critic minimum", "min(Q1′(s′,a′), Q2′(s′,a′))",
             f"min({fmt(q1)}, {fmt(q2)})", min_q),
        Step("entropy_term", "entropy term", "−α log π(a′|s′)", f"−{fmt(alpha)} × {fmtp(logp)}", bonus),
        Step("soft_value", "soft value of s′", "V(s′) = min Q′ − α log π(a′|s′)",
             f"{fmt(min_q)} + {fmtp(bonus)}", soft),
        Step("not_done", "bootstrap mask", "1 − d", "1 − 1" if done else "1 − 0", not_done),
        Step("target", "SAC target", "y = r + γ(1 − d)·V(s′)",
             f"{fmt(r)} + {fmtp(gamma)} × {fmtp(not_done)} × {fmtp(soft)}", target),
    )
    if done:
        meaning = "s′ is terminal (done = 1): the target is the reward alone, with no entropy bonus."
    else:
        sign = "raises" if bonus > 0 else "lowers"
        meaning = (f"The entropy term {sign} the target by γ·{fmt(abs(bonus))}: a next action the "
                   "policy finds unlikely (low log π) is worth more, which keeps the policy spread.")
    inputs = {"r": r, "gamma": gamma, "q1": q1, "q2": q2, "alpha": alpha, "logp": logp,
              "done": bool(done)}
    return Derivation("sac-target", "SAC soft Bellman target", inputs, steps, "target", meaning)
