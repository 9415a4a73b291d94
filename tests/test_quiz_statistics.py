"""The questions with fresh numbers give nothing away, over 200 seeded draws of each template.

- the answer is shown as the smallest value on offer in at least 10% of the draws, and as the
  largest in at least 10%: a template's slips fall on both sides of its answer;
- no option can be ruled out by a sanity rule alone (a negative KL, entropy or step, a probability
  or share outside [0, 1], an importance weight ≤ 0, an action outside the box the prompt names, an
  L_CLIP whose sign is not the advantage's, a "times sooner" below 1): the rules are written here,
  from what each prompt asks, not taken from the templates;
- every number an option shows is written by the display rule, ``calculators.fmt``, as the
  chapters and ``tutor calc`` write it: no padding such as 0.4000, 60.000× or 100000.0.

The length ranks of the written questions are checked in tests/test_chapters.py."""

import math
import re
from functools import cache

import pytest

import calculators as calc
from calculators.questions import TEMPLATES, draw
from chapters.loader import load_chapters

DRAWS = 200
#: The answer is the smallest (and, apart, the largest) value on offer in at least this share.
EXTREME_SHARE = 0.10

# a number as an option shows it: −1.5, 0.02, 2.5e8, 1.593e−5
_NUMBER = re.compile(r"(?<![\w.−])−?[0-9]+(?:\.[0-9]+)?(?:e−?[0-9]+)?")


def _value(token: str) -> float:
    return float(token.replace("−", "-"))


def _headline(text: str) -> float | None:
    """The first number an option shows: the value (or a pair's first component) it claims."""
    m = _NUMBER.search(text)
    return None if m is None else _value(m.group(0))


@cache
def _draws(name: str):
    return [draw(name, seed) for seed in range(DRAWS)]


def _any(value, params):
    return True


# What a learner can rule out on sight, by what the prompt asks for (the headline value only).
SANE = {
    "step-promise": lambda v, p: v >= 0,  # a step along g promises gᵀ(αg) = α‖g‖² ≥ 0
    "safe-step": lambda v, p: v > 0,  # a step size
    "wall-clock": lambda v, p: v >= 1,  # how many times sooner the run that finishes first is
    "replay-reuse": lambda v, p: v > 0,  # a count of draws, on average
    "npg-step-size": lambda v, p: v > 0,  # β = √(…)
    "vanilla-kl": lambda v, p: v >= 0,  # a KL
    "kl-old-new": lambda v, p: v >= 0,  # a KL
    "importance-weight": lambda v, p: v > 0,  # a ratio of probabilities
    "clip-loss": lambda v, p: v * p["adv"] > 0,  # r > 0, so both terms have A's sign
    "bad-action-loss": lambda v, p: v * p["adv"] > 0,
    "loss-and-slope": lambda v, p: v * p["adv"] > 0,
    "gae-advantage": _any,
    "ppo-total": _any,
    "td3-target": _any,
    "critic-gradient": _any,
    "smoothed-action": lambda v, p: -1 <= v <= 1,  # the prompt says actions lie in [−1, 1]
    "entropy-bonus": lambda v, p: v >= 0,  # α > 0 times an entropy of a discrete policy
    "sac-target": _any,
    "alpha-step": lambda v, p: v > 0,  # α = exp(log α)
    "squash-logp": _any,  # a density on (−1, 1) can exceed 1: log π of either sign
    "map-cell": None,  # words, not numbers
    "robot-hours": lambda v, p: v > 0,  # SAC needs fewer steps at the same seconds per step
    "clip-fraction": lambda v, p: 0 <= v <= 1,  # a share
    "approx-kl": lambda v, p: v >= 0,  # mean((r − 1) − ln r): every term is ≥ 0
}


def test_every_template_has_its_sanity_rule():
    assert set(SANE) == set(TEMPLATES)


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_the_answer_is_the_smallest_and_the_largest_value_often_enough(name):
    if SANE[name] is None:
        pytest.skip("options without numbers")
    smallest = largest = 0
    for q in _draws(name):
        values = [_headline(c.text) for c in q.choices]
        mine = values[q.correct]
        others = values[:q.correct] + values[q.correct + 1:]
        smallest += min(others) > mine or (min(others) == mine and max(others) > mine)
        largest += max(others) < mine or (max(others) == mine and min(others) < mine)
    assert smallest >= EXTREME_SHARE * DRAWS, (name, "smallest", smallest)
    assert largest >= EXTREME_SHARE * DRAWS, (name, "largest", largest)


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_no_option_is_ruled_out_by_a_sanity_rule(name):
    rule = SANE[name]
    if rule is None:
        pytest.skip("options without numbers")
    for seed, q in enumerate(_draws(name)):
        for c in q.choices:
            value = _headline(c.text)
            assert value is not None and rule(value, q.params), (seed, c.text, c.mistake, q.params)


def test_the_sanity_rules_catch_the_old_tells():
    # the options the templates once offered: a negative KL, a weight ≤ 0, a share of 2, an action
    # past the box, an L of the wrong sign, a run "0.2× sooner"
    assert not SANE["kl-old-new"](-0.511, {})
    assert not SANE["approx-kl"](-0.03, {})
    assert not SANE["importance-weight"](-0.4, {})
    assert not SANE["clip-fraction"](2, {})
    assert not SANE["smoothed-action"](1.3, {})
    assert not SANE["bad-action-loss"](2.4, {"adv": -2})
    assert not SANE["wall-clock"](0.2, {})


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_every_option_is_written_by_the_display_rule(name):
    """fmt writes a number once and for all: formatting what it wrote changes nothing, so a number
    padded with zeros (0.4000, 60.000, 100000.0) or cut to other digits is caught."""
    for seed, q in enumerate(_draws(name)):
        for c in q.choices:
            for token in _NUMBER.findall(c.text):
                assert calc.fmt(_value(token)) == token, (seed, c.text)


def test_the_display_rule_check_catches_padding():
    for padded in ("0.4000", "60.000", "100000.0", "0.50"):
        assert calc.fmt(_value(padded)) != padded
    for clean in ("0.4", "60", "100000", "0.5", "1.593e−5", "−0.08944"):
        assert calc.fmt(_value(clean)) == clean


def test_written_options_follow_the_display_rule_too():
    for ch in load_chapters():
        for q in ch.quiz:
            for o in q.options:
                for token in _NUMBER.findall(o.text):
                    assert calc.fmt(_value(token)) == token, (ch.slug, q.id, o.text)


def _kl(p, q):
    return sum(a * math.log(a / b) for a, b in zip(p, q, strict=True))


def _pairs(params):
    """(πold, πnew) of each action."""
    return zip(params["p"], params["q"], strict=True)


# The slips that replaced the options a sanity rule removed, worked by hand from the drawn inputs:
# template -> mistake -> its value.
SLIPS = {
    "kl-old-new": {
        "Wrong KL direction": lambda p: _kl(p["q"], p["p"]),
        "Bits, not nats": lambda p: _kl(p["p"], p["q"]) / math.log(2),
        "One action's term only": lambda p: max(a * math.log(a / b) for a, b in _pairs(p)),
        "log₁₀, not ln": lambda p: _kl(p["p"], p["q"]) / math.log(10),
        "The quadratic estimate": lambda p: 0.5 * sum((b - a) ** 2 / a for a, b in _pairs(p)),
        "Logs not weighted by πold": lambda p: sum(math.log(a / b) for a, b in _pairs(p)),
    },
    "importance-weight": {
        "Inverted ratio": lambda p: p["old"] / p["new"],
        "Difference, not ratio": lambda p: p["new"] - p["old"],
        "πold left out": lambda p: p["new"],
        "Log-probabilities divided": lambda p: math.log(p["new"]) / math.log(p["old"]),
        "πnew left out": lambda p: 1 / p["old"],
        "Probabilities used as log-probabilities": lambda p: math.exp(p["new"] - p["old"]),
    },
    "approx-kl": {
        "ln r left out": lambda p: sum(r - 1 for r in p["r"]) / len(p["r"]),
        "Sum, not mean": lambda p: sum((r - 1) - math.log(r) for r in p["r"]),
        "Sign of ln r flipped": lambda p: sum((r - 1) + math.log(r) for r in p["r"]) / len(p["r"]),
        "(r − 1) left out": lambda p: -sum(math.log(r) for r in p["r"]) / len(p["r"]),
        "The formula on the mean ratio": lambda p: (sum(p["r"]) / len(p["r"]) - 1
                                                    - math.log(sum(p["r"]) / len(p["r"]))),
        "Mean distance from 1": lambda p: sum(abs(r - 1) for r in p["r"]) / len(p["r"]),
        "A ½ in front": lambda p: sum((r - 1) - math.log(r) for r in p["r"]) / len(p["r"]) / 2,
        "log₁₀ r, not ln r": lambda p: sum((r - 1) - math.log10(r) for r in p["r"]) / len(p["r"]),
        "log₂ r, not ln r": lambda p: sum((r - 1) - math.log2(r) for r in p["r"]) / len(p["r"]),
    },
}


@pytest.mark.parametrize("name", sorted(SLIPS))
def test_the_new_distractors_are_the_slips_they_name(name):
    for seed, q in enumerate(_draws(name)):
        for c in q.choices:
            if c.mistake:
                want = SLIPS[name][c.mistake](q.params)
                assert _headline(c.text) == pytest.approx(want, rel=6e-4, abs=1e-9), (seed, c)
