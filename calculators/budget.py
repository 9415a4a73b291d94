"""What a step and a sample budget buy: a first-order step's promise, wall-clock races and replay.

Chapter 0's step along the gradient on a return of known curvature, and chapters 1 and 8's
arithmetic of samples: how long a run takes at a given rate, and how many times a stored
transition is used. Standard library only, like the rest of ``calculators``.
"""

from __future__ import annotations

from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp


def first_order_step(grad: Sequence[float], alpha: float, curvature: float) -> Derivation:
    """The step Δθ = α·g on a return that bends down with curvature h along it.

    Along the step, J(θ + Δθ) = J(θ) + gᵀΔθ − ½h‖Δθ‖². With Δθ = αg the linear model promises
    α‖g‖², the true gain is α‖g‖²(1 − ½hα), the best step size is α = 1/h and the gain is gone
    at α = 2/h: past it the step makes the policy worse. Neither depends on g.
    """
    grad = checks.vector("grad", grad)
    alpha = checks.positive("alpha", alpha)
    h = checks.positive("curvature", curvature)
    sources = {"grad": grad, "alpha": alpha, "curvature": h}
    g2 = checks.total("‖g‖²", (x * x for x in grad), sources)
    if g2 == 0:
        raise checks.CalcInputError("grad", "g must not be the zero vector")
    step = checks.all_fit("Δθ = α·g", (alpha * x for x in grad), sources)
    promised = checks.fits("α‖g‖²", alpha * g2, sources)
    true = checks.fits("α‖g‖²(1 − ½hα)", promised * (1 - 0.5 * h * alpha), sources)
    kept = 1 - 0.5 * h * alpha
    best, zero = 1 / h, 2 / h
    if true <= 0:
        verdict = "worse than before"
    elif kept >= 0.8:
        verdict = "promise held"
    else:
        verdict = "gained less than promised"
    steps = (
        Step("step", "the step", "Δθ = α·g", f"{fmt(alpha)} × {fmtp(tuple(grad))}", tuple(step)),
        Step("grad_sq", "squared gradient length", "‖g‖²", " + ".join(f"{fmtp(x)}²" for x in grad),
             g2),
        Step("promised", "gain the linear model promises", "gᵀΔθ = α‖g‖²",
             f"{fmt(alpha)} × {fmtp(g2)}", promised),
        Step("true", "true gain on the curved return", "α‖g‖² − ½h·α²‖g‖²",
             f"{fmt(promised)} × (1 − ½ × {fmtp(h)} × {fmtp(alpha)})", true),
        Step("kept", "share of the promise kept", "1 − ½hα", f"1 − ½ × {fmtp(h)} × {fmtp(alpha)}",
             kept),
        Step("best_alpha", "best step size", "α* = 1/h", f"1 / {fmtp(h)}", best),
        Step("zero_alpha", "largest step that still gains", "α = 2/h", f"2 / {fmtp(h)}", zero),
        Step("verdict", "verdict", "kept ≥ 0.8: held; true gain ≤ 0: worse", "", verdict),
    )
    meaning = (f"α = {fmt(alpha)} promises {fmt(promised)} and gains {fmt(true)}: {verdict}. On "
               f"this return any α beyond 2/h = {fmt(zero)} loses ground, whatever g is.")
    return Derivation("first-order-step", "One gradient step on a curved return",
                      {"grad": tuple(grad), "alpha": alpha, "curvature": h}, steps, "true", meaning)


def race(steps_a: float, rate_a: float, steps_b: float, rate_b: float, name_a: str = "A",
         name_b: str = "B") -> Derivation:
    """Two runs against the clock: each needs ``steps`` env steps and collects ``rate`` a second.

    Wall-clock time is steps / rate; the one with fewer samples may still finish last.
    """
    steps_a, steps_b = checks.positive("steps_a", steps_a), checks.positive("steps_b", steps_b)
    rate_a, rate_b = checks.positive("rate_a", rate_a), checks.positive("rate_b", rate_b)
    sources = {"steps_a": steps_a, "rate_a": rate_a, "steps_b": steps_b, "rate_b": rate_b}
    time_a = checks.fits(f"t_{name_a}", steps_a / rate_a, sources)
    time_b = checks.fits(f"t_{name_b}", steps_b / rate_b, sources)
    faster = name_a if time_a < time_b else name_b
    ratio = checks.fits("the ratio of times", max(time_a, time_b) / min(time_a, time_b), sources)
    steps = (
        Step("time_a", f"{name_a}'s wall-clock time (s)", "t = steps / rate",
             f"{fmt(steps_a)} / {fmtp(rate_a)}", time_a),
        Step("time_b", f"{name_b}'s wall-clock time (s)", "t = steps / rate",
             f"{fmt(steps_b)} / {fmtp(rate_b)}", time_b),
        Step("sample_ratio", f"samples {name_a} needs per sample of {name_b}", "steps_a / steps_b",
             f"{fmt(steps_a)} / {fmtp(steps_b)}", steps_a / steps_b),
        Step("faster", "finishes first", "smaller t", "", faster),
        Step("speedup", "how many times sooner", "t_slow / t_fast", "", ratio),
    )
    meaning = (f"{name_a} takes {fmt(time_a)} s, {name_b} {fmt(time_b)} s: {faster} finishes "
               f"{fmt(ratio)}× sooner. Samples and seconds are different budgets.")
    return Derivation("race", "Two runs against the clock",
                      {"steps_a": steps_a, "rate_a": rate_a, "steps_b": steps_b, "rate_b": rate_b},
                      steps, "speedup", meaning)


def replay_use(updates_per_step: float, batch_size: float, epochs: float) -> Derivation:
    """How many gradient uses one transition gets: SAC-style replay against PPO's epochs.

    Off-policy: each env step adds one transition and draws U minibatches of B from the buffer,
    so once it is full a transition is drawn U·B times on average, whatever the buffer's size
    (it stays N steps and is picked with chance U·B/N on each). PPO uses each sample once per
    epoch, K times, and throws it away.
    """
    u = checks.positive("updates_per_step", updates_per_step)
    b = checks.positive("batch_size", batch_size)
    k = checks.positive("epochs", epochs)
    sources = {"updates_per_step": u, "batch_size": b, "epochs": k}
    uses = checks.fits("U·B", u * b, sources)
    steps = (
        Step("replay_uses", "uses of a transition with replay", "U·B",
             f"{fmt(u)} × {fmtp(b)}", uses),
        Step("onpolicy_uses", "uses of a sample on-policy", "K epochs", "", k),
        Step("ratio", "replay uses per on-policy use", "U·B / K", f"{fmt(uses)} / {fmtp(k)}",
             uses / k),
    )
    meaning = (f"With replay a transition feeds {fmt(uses)} minibatch gradients; on-policy it feeds "
               f"{fmt(k)}, then it is gone: {fmt(uses / k)}× the use from each sample.")
    return Derivation("replay-use", "How often one sample is used",
                      {"updates_per_step": u, "batch_size": b, "epochs": k}, steps, "replay_uses",
                      meaning)


def robot_time(steps: float, seconds_per_step: float) -> Derivation:
    """Hours of robot time for a run: steps × seconds per step / 3600."""
    steps = checks.positive("steps", steps)
    seconds = checks.positive("seconds_per_step", seconds_per_step)
    total = checks.fits("steps × seconds", steps * seconds, {"steps": steps, "seconds": seconds})
    hours = total / 3600
    steps_out = (
        Step("seconds", "robot time in seconds", "steps × seconds per step",
             f"{fmt(steps)} × {fmtp(seconds)}", total),
        Step("hours", "robot time in hours", "seconds / 3600", f"{fmt(total)} / 3600", hours),
        Step("days", "in days of nonstop running", "hours / 24", f"{fmt(hours)} / 24", hours / 24),
    )
    return Derivation("robot-time", "Robot time for a run", {"steps": steps,
                      "seconds_per_step": seconds}, steps_out, "hours",
                      f"{fmt(steps)} steps at {fmt(seconds)} s each is {fmt(hours)} hours of robot.")

