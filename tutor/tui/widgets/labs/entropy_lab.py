"""Chapter 7 lab: compute an entropy by hand, then confirm that a hotter softmax has higher entropy.

The distribution, the logits and the two temperatures are drawn each time the lab is made
(``draw_case``), never the ones the chapter works.
"""

from __future__ import annotations

import math
import random

import calculators as calc
from calculators.derivation import fmt
from tutor.tui.widgets.labs._common import Task, TaskLab, close, number_check

#: Answers within this distance of H (in nats) count as right.
TOLERANCE = 0.005
#: What the chapter works: the lab draws around these.
TEXT_DISTRIBUTIONS = ((0.9, 0.05, 0.05), (0.34, 0.33, 0.33))
TEXT_LOGITS, TEXT_TEMPERATURES = (1.0, 2.0, 3.0), (0.5, 2.0)
TEMPERATURE_CHOICES = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0)


def draw_case(rng: random.Random) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, float]]:
    """(p over three actions, three logits, two temperatures), none of them the chapter's."""
    while True:
        first = rng.choice([x / 20 for x in range(6, 17)])
        second = rng.choice([x / 20 for x in range(1, 20) if x / 20 < 1 - first - 0.04])
        p = (first, second, round(1 - first - second, 10))
        logits = tuple(float(z) for z in rng.sample(range(-2, 5), 3))
        temps = tuple(rng.sample(TEMPERATURE_CHOICES, 2))
        if p not in TEXT_DISTRIBUTIONS and (logits, temps) != (TEXT_LOGITS, TEXT_TEMPERATURES):
            return p, logits, temps


def entropy_diagnosis(p: tuple[float, ...]):
    """The hint for a wrong H: bits for nats, a lost minus sign, unweighted logs, a missing term."""
    d = calc.entropy(list(p))
    h = d.value("entropy")
    terms = [d.value(f"term_{i + 1}") for i in range(len(p))]

    def diagnose(value: float) -> str | None:
        if close(value, h / math.log(2), TOLERANCE):
            return "that is in bits (log₂); use the natural log ln for nats."
        if close(value, h / math.log(10), TOLERANCE):
            return "that uses log₁₀; use the natural log ln."
        if close(value, -h, TOLERANCE):
            return "the sign: H = −Σ pᵢ ln pᵢ is never negative."
        if close(value, -math.fsum(math.log(x) for x in p), TOLERANCE):
            return "weight each −ln pᵢ by its probability pᵢ before adding."
        for i, term in enumerate(terms):
            if close(value, h - term, TOLERANCE):
                return f"a term is missing: add −p{i + 1} ln p{i + 1} = {fmt(term)} too."
        return (f"add the terms −pᵢ ln pᵢ; the first is −{fmt(p[0])} · ln {fmt(p[0])} = "
                f"{fmt(terms[0])}.")

    return diagnose


def temperature_check(text: str, logits: tuple[float, ...] = TEXT_LOGITS,
                      temperatures: tuple[float, float] = TEXT_TEMPERATURES) -> tuple[bool, str]:
    """Which of the two temperatures gives the higher entropy (answer 1 or 2, or the T itself)."""
    hs = [calc.entropy(logits=list(logits), temperature=t).value("entropy") for t in temperatures]
    right = hs.index(max(hs))
    typed = text.strip().replace(",", ".")
    choice = None
    if typed in ("1", "2"):
        choice = int(typed) - 1
    else:
        for i, t in enumerate(temperatures):
            if typed in (fmt(t), str(t), f"T={fmt(t)}", f"t={fmt(t)}"):
                choice = i
    facts = (f"H(T = {fmt(temperatures[0])}) = {fmt(hs[0])}, "
             f"H(T = {fmt(temperatures[1])}) = {fmt(hs[1])}")
    if choice is None:
        return False, "type 1 or 2."
    if choice == right:
        return True, f"{facts}: hotter is flatter, so higher entropy."
    return False, (f"a low temperature sharpens softmax(z/T) towards the best logit, so it lowers "
                   f"H: {facts}.")


class EntropyLab(TaskLab):
    """H = −Σ p ln p by hand, then which temperature spreads a softmax more."""

    slug = "entropy"
    title = "entropy by hand"

    def __init__(self, seed: int | None = None, **kwargs) -> None:
        self.p, self.logits, self.temperatures = draw_case(random.Random(seed))
        super().__init__(**kwargs)

    def make_tasks(self) -> list[Task]:
        p, logits, temps = self.p, self.logits, self.temperatures
        h = calc.entropy(list(p)).value("entropy")
        t0, t1 = temps
        return [
            Task("entropy", f"A policy over three actions has p = {fmt(p)}.\n"
                 f"Compute its entropy H = −Σ pᵢ ln pᵢ in nats (within ±{fmt(TOLERANCE)}).",
                 "H ≈", number_check(h, TOLERANCE, entropy_diagnosis(p)),
                 lambda: calc.entropy(list(p))),
            Task("hotter", f"Logits z = {fmt(logits)} go through softmax(z / T).\n"
                 f"Which temperature gives the higher entropy: 1) T = {fmt(t0)} or "
                 f"2) T = {fmt(t1)}? Type 1 or 2.",
                 "answer", lambda text: temperature_check(text, logits, temps),
                 lambda: calc.entropy(logits=list(logits), temperature=max(temps))),
        ]
