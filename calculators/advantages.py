"""Discounted returns, TD errors and GAE advantages, worked backward in time (actor-critic basics)."""

from __future__ import annotations

from collections.abc import Sequence

from calculators import checks
from calculators.derivation import Derivation, Step, fmt, fmtp


def gae(rewards: Sequence[float], values: Sequence[float], gamma: float, lam: float,
        last_value: float = 0.0) -> tuple[list[float], list[float]]:
    """(δ, Â) for one trajectory: δt = rt + γV(st+1) − V(st), Ât = δt + γλÂt+1."""
    n = len(rewards)
    next_values = list(values[1:]) + [last_value]
    deltas = [rewards[t] + gamma * next_values[t] - values[t] for t in range(n)]
    advantages = [0.0] * n
    running = 0.0
    for t in reversed(range(n)):
        running = deltas[t] + gamma * lam * running
        advantages[t] = running
    return deltas, advantages


def gae_episodes(rewards: Sequence[float], values: Sequence[float], next_values: Sequence[float],
                 terminated: Sequence[float], truncated: Sequence[float], gamma: float,
                 lam: float) -> tuple[list[float], list[float]]:
    """(δ, Â) for a stretch of steps that may cross episode ends, backward in time.

    ``next_values[t]`` is V(s_{t+1}) of the state step t reached (at a time-limit cut, the last
    state of the episode, not the next episode's first). A termination ends the return, so
    nothing is bootstrapped; a truncation only ends the stretch of the recursion:

        δt = rt + γ(1 − termt)·V(st+1) − V(st),   Ât = δt + γλ(1 − termt)(1 − trunct)·Ât+1
    """
    n = len(rewards)
    deltas = [rewards[t] + gamma * (1.0 - terminated[t]) * next_values[t] - values[t]
              for t in range(n)]
    advantages = [0.0] * n
    running = 0.0
    for t in reversed(range(n)):
        running = deltas[t] + gamma * lam * (1.0 - terminated[t]) * (1.0 - truncated[t]) * running
        advantages[t] = running
    return deltas, advantages


def returns(rewards: Sequence[float], values: Sequence[float] | None = None, gamma: float = 0.99,
            lam: float = 0.95, last_value: float = 0.0) -> Derivation:
    """Rewards-to-go, TD errors and GAE(γ, λ) advantages, one step back in time per line.

    ``last_value`` is V(s_T), the bootstrap after the last reward (0 when the episode ended).
    """
    rewards = checks.vector("rewards", rewards)
    gamma = checks.unit_interval("gamma", gamma)
    lam = checks.unit_interval("lam", lam)
    last_value = checks.finite("last_value", last_value)
    notes: tuple[str, ...] = ()
    if values is None:
        values = [0.0] * len(rewards)
        notes = ("no --values given: V = 0 everywhere, so δt = rt + 0 and Â is a (γλ)-discounted "
                 "reward-to-go",)
    values = checks.vector("values", values)
    checks.same_length(("rewards", "values"), rewards, values)
    n = len(rewards)
    deltas, advantages = gae(rewards, values, gamma, lam, last_value)
    rtg = [0.0] * n
    running = last_value
    for t in reversed(range(n)):
        running = rewards[t] + gamma * running
        rtg[t] = running
    sources = {"rewards": rewards, "values": values, "last_value": last_value}
    checks.all_fit("a return-to-go Gt", rtg, sources)
    checks.all_fit("a TD error δt", deltas, sources)
    checks.all_fit("a GAE advantage Ât", advantages, sources)
    steps: list[Step] = []
    for t in reversed(range(n)):
        v_next = values[t + 1] if t + 1 < n else last_value
        nxt = f"V(s{t + 1})" if t + 1 < n else f"V(s{n}) = last value"
        steps.append(Step(f"return_{t}", f"return-to-go at t = {t}", f"G{t} = r{t} + γ·G{t + 1}",
                          f"{fmt(rewards[t])} + {fmtp(gamma)} × "
                          f"{fmtp(rtg[t + 1] if t + 1 < n else last_value)}", rtg[t]))
        steps.append(Step(f"delta_{t}", f"TD error at t = {t}", f"δ{t} = r{t} + γ·{nxt} − V(s{t})",
                          f"{fmt(rewards[t])} + {fmtp(gamma)} × {fmtp(v_next)} − {fmtp(values[t])}",
                          deltas[t]))
        later = fmtp(advantages[t + 1]) if t + 1 < n else "0"
        steps.append(Step(f"adv_{t}", f"GAE advantage at t = {t}", f"Â{t} = δ{t} + γλ·Â{t + 1}",
                          f"{fmt(deltas[t])} + {fmtp(gamma)} × {fmtp(lam)} × {later}",
                          advantages[t]))
    targets = checks.all_fit("a value target Ât + V(st)",
                             (a + v for a, v in zip(advantages, values, strict=True)), sources)
    steps += [
        Step("returns", "discounted returns-to-go", "Gt", "by t", tuple(rtg)),
        Step("deltas", "TD errors", "δt", "by t", tuple(deltas)),
        Step("advantages", "GAE advantages", "Ât", "by t", tuple(advantages)),
        Step("value_targets", "value targets (λ-returns)", "Ât + V(st)", "by t", tuple(targets)),
    ]
    meaning = (f"λ = {fmt(lam)} blends one-step TD errors (λ = 0, low variance, biased by V) with "
               "full Monte-Carlo returns (λ = 1, unbiased, noisy); positive Â marks actions better "
               "than the critic expected.")
    inputs = {"rewards": tuple(rewards), "values": tuple(values), "gamma": gamma, "lam": lam,
              "last_value": last_value}
    return Derivation("returns", "Returns, TD errors and GAE", inputs, tuple(steps), "advantages",
                      meaning, notes=notes)
