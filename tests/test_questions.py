"""Questions with fresh numbers (calculators.questions): on 200 seeded draws of every template the
right option is the calculator's value (and a closed form worked here by hand), every distractor
shows another value, and every distractor's explanation starts with the mistake it matches."""

import math
import re
from collections import Counter

import pytest

import calculators as calc
from calculators.questions import TEMPLATES, draw
from chapters.loader import load_chapters

DRAWS = 200


def _gae0(rewards, values, gamma, lam):
    nxt = list(values[1:]) + [0.0]
    deltas = [r + gamma * v1 - v0 for r, v0, v1 in zip(rewards, values, nxt, strict=True)]
    return sum((gamma * lam) ** k * d for k, d in enumerate(deltas))


def _clip(r, adv, eps):
    return min(r * adv, min(max(r, 1 - eps), 1 + eps) * adv)


def _log_normal(u, mu, sigma):
    return -0.5 * ((u - mu) / sigma) ** 2 - math.log(sigma) - 0.5 * math.log(2 * math.pi)


# template -> (the calculator's answer, the same answer worked by hand), from the drawn params
ANSWERS = {
    "step-promise": (lambda p: calc.first_order_step(p["grad"], p["alpha"], 1.0).value("promised"),
                     lambda p: p["alpha"] * sum(g * g for g in p["grad"])),
    "safe-step": (lambda p: calc.first_order_step(p["grad"], 1.0, p["curvature"]).value("zero_alpha"),
                  lambda p: 2 / p["curvature"]),
    "wall-clock": (lambda p: calc.race(p["steps_a"], p["rate_a"], p["steps_b"], p["rate_b"], "PPO",
                                       "SAC").value("speedup"),
                   lambda p: max(p["steps_a"] / p["rate_a"], p["steps_b"] / p["rate_b"])
                   / min(p["steps_a"] / p["rate_a"], p["steps_b"] / p["rate_b"])),
    "replay-reuse": (lambda p: calc.replay_use(p["updates_per_step"], p["batch_size"],
                                               p["epochs"]).value("replay_uses"),
                     lambda p: p["updates_per_step"] * p["batch_size"]),
    "npg-step-size": (lambda p: calc.npg([list(r) for r in p["fisher"]], p["grad"],
                                         p["delta"]).value("max_step"),
                      lambda p: math.sqrt(2 * p["delta"] / (p["grad"][0] ** 2 / p["fisher"][0][0]
                                                           + p["grad"][1] ** 2 / p["fisher"][1][1]))),
    "vanilla-kl": (lambda p: calc.npg([list(r) for r in p["fisher"]], p["grad"],
                                      alpha=p["alpha"]).value("vanilla_kl"),
                   lambda p: 0.5 * p["alpha"] ** 2 * (p["fisher"][0][0] * p["grad"][0] ** 2
                                                      + p["fisher"][1][1] * p["grad"][1] ** 2)),
    "kl-old-new": (lambda p: calc.kl(list(p["p"]), list(p["q"])).value("kl_pq"),
                   lambda p: sum(a * math.log(a / b) for a, b in zip(p["p"], p["q"], strict=True))),
    "importance-weight": (lambda p: calc.ratio(p["new"], p["old"]).value("ratio"),
                          lambda p: p["new"] / p["old"]),
    "clip-loss": (lambda p: calc.clip(p["r"], p["adv"], p["eps"]).value("loss"),
                  lambda p: _clip(p["r"], p["adv"], p["eps"])),
    "bad-action-loss": (lambda p: calc.clip(p["r"], p["adv"], p["eps"]).value("loss"),
                        lambda p: _clip(p["r"], p["adv"], p["eps"])),
    "loss-and-slope": (lambda p: (calc.clip(p["r"], p["adv"], p["eps"]).value("loss"),
                                  calc.clip(p["r"], p["adv"], p["eps"]).value("grad")),
                       lambda p: (_clip(p["r"], p["adv"], p["eps"]),
                                  p["adv"] if p["r"] * p["adv"] < _clip(p["r"], p["adv"], p["eps"])
                                  + 1e-12 else 0.0)),
    "gae-advantage": (lambda p: calc.returns(list(p["rewards"]), list(p["values"]), p["gamma"],
                                             p["lam"]).value("adv_0"),
                      lambda p: _gae0(p["rewards"], p["values"], p["gamma"], p["lam"])),
    "ppo-total": (lambda p: calc.ppo_loss(p["r"], p["adv"], p["value"], p["ret"], p["eps"],
                                          p["entropy"], p["vf_coef"], p["ent_coef"]).value("total"),
                  lambda p: (-_clip(p["r"], p["adv"], p["eps"])
                             + p["vf_coef"] * 0.5 * (p["value"] - p["ret"]) ** 2
                             - p["ent_coef"] * p["entropy"])),
    "td3-target": (lambda p: calc.td3_target(p["r"], p["gamma"], p["q1"], p["q2"],
                                             p["done"]).value("target"),
                   lambda p: p["r"] + p["gamma"] * (1 - p["done"]) * min(p["q1"], p["q2"])),
    "critic-gradient": (lambda p: tuple(calc.action_grad(p["action"], p["target"],
                                                         p["curvature"]).value("analytic")),
                        lambda p: tuple(k * (t - a) for a, t, k in zip(
                            p["action"], p["target"], p["curvature"], strict=True))),
    "smoothed-action": (lambda p: calc.td3_target(0, 0.99, 1, 1, mu_next=p["mu_next"],
                                                  noise=p["noise"], noise_clip=p["noise_clip"],
                                                  z=p["z"]).value("target_action"),
                        lambda p: min(max(p["mu_next"] + min(max(p["noise"] * p["z"], -p["noise_clip"]),
                                                             p["noise_clip"]), -1), 1)),
    "entropy-bonus": (lambda p: calc.entropy(list(p["p"]), alpha=p["alpha"]).value("bonus"),
                      lambda p: -p["alpha"] * sum(x * math.log(x) for x in p["p"])),
    "sac-target": (lambda p: calc.sac_target(p["r"], p["gamma"], p["q1"], p["q2"], p["alpha"],
                                             p["logp"]).value("target"),
                   lambda p: p["r"] + p["gamma"] * (min(p["q1"], p["q2"]) - p["alpha"] * p["logp"])),
    "alpha-step": (lambda p: calc.alpha_step(p["alpha"], p["logp"], p["dim"], lr=p["lr"]).value(),
                   # ∂L/∂log α = −(log π − dim); one descent step on log α
                   lambda p: p["alpha"] * math.exp(p["lr"] * (p["logp"] - p["dim"]))),
    "squash-logp": (lambda p: calc.squash(p["u"], p["mu"], p["sigma"]).value("log_pi"),
                    lambda p: (_log_normal(p["u"], p["mu"], p["sigma"])
                               - math.log(1 - math.tanh(p["u"]) ** 2))),
    "map-cell": (lambda p: (calc.placement(p["algorithm"]).value("data").removesuffix("-policy"),
                            calc.placement(p["algorithm"]).value("policy")),
                 lambda p: {"DDPG": ("off", "deterministic"), "TD3": ("off", "deterministic"),
                            "SAC": ("off", "stochastic")}.get(p["algorithm"], ("on", "stochastic"))),
    "robot-hours": (lambda p: (calc.robot_time(p["steps_ppo"], p["seconds_per_step"]).value("hours")
                               - calc.robot_time(p["steps_sac"], p["seconds_per_step"]).value("hours")),
                    lambda p: (p["steps_ppo"] - p["steps_sac"]) * p["seconds_per_step"] / 3600),
    "clip-fraction": (lambda p: calc.ratio_batch(list(p["r"]), p["eps"]).value("clip_fraction"),
                      lambda p: sum(abs(r - 1) > p["eps"] + 1e-9 for r in p["r"]) / len(p["r"])),
    "approx-kl": (lambda p: calc.ratio_batch(list(p["r"]), p["eps"], p["target_kl"]).value(),
                  lambda p: sum((r - 1) - math.log(r) for r in p["r"]) / len(p["r"])),
}

_NUMBER = re.compile(r"−?[0-9]+(?:\.[0-9]+)?")


def _numbers(text: str) -> list[float]:
    return [float(t.replace("−", "-")) for t in _NUMBER.findall(text)]


#: A number as ``fmt`` writes it, scientific notation (1.11e−16) included.
_SCIENTIFIC = re.compile(r"−?[0-9]+(?:\.[0-9]+)?(?:e−?[0-9]+)?")


def _scientific(text: str) -> list[float]:
    return [float(t.replace("−", "-")) for t in _SCIENTIFIC.findall(text)]


def _close(a, b) -> bool:
    if isinstance(a, tuple | list) or isinstance(b, tuple | list):
        return all(_close(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


def test_every_template_has_its_answer_check():
    assert set(ANSWERS) == set(TEMPLATES)


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_the_answer_is_the_calculators_and_every_mistake_is_named(name):
    by_calculator, by_hand = ANSWERS[name]
    for seed in range(DRAWS):
        q = draw(name, seed)
        right = q.choices[q.correct]
        expected = by_calculator(q.params)
        value = right.value[-1] if name == "wall-clock" else right.value
        assert _close(value, expected) or math.isclose(value, expected, abs_tol=1e-12), (seed, right)
        assert _close(expected, by_hand(q.params)), (seed, q.params)
        # the option shows that value, to four significant digits
        shown = _numbers(right.text)
        for got, want in zip(shown, [v for v in _flat(expected)], strict=False):
            assert math.isclose(got, want, rel_tol=6e-4, abs_tol=1e-9), (seed, right.text, expected)
        assert right.mistake == "" and right.why.startswith("Right")
        texts = [c.text for c in q.choices]
        assert len(set(texts)) == len(texts) and 3 <= len(texts) <= 4, (seed, texts)
        for text in (q.prompt, *texts, *(c.why for c in q.choices)):  # no float dust of a 0
            assert not [x for x in _scientific(text) if 0 < abs(x) < 1e-12], (seed, text)
        for wrong in q.choices:
            if wrong is right:
                continue
            assert wrong.mistake and wrong.why.startswith(f"{wrong.mistake}: "), (seed, wrong)
            assert wrong.text != right.text


def _flat(value):
    if isinstance(value, tuple | list):
        for v in value:
            yield from _flat(v)
    elif not isinstance(value, str | bool):
        yield value


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_no_position_or_length_tells_a_drawn_answer(name):
    """Over 200 draws the right option sits in each slot about as often as chance says, and it is
    the strictly longest or the strictly shortest option no more often than chance allows."""
    at, fair = Counter(), Counter()
    longest = shortest = 0
    for seed in range(DRAWS):
        q = draw(name, seed)
        at[q.correct] += 1
        for slot in range(len(q.choices)):
            fair[slot] += 1 / len(q.choices)
        lengths = [len(c.text) for c in q.choices]
        mine, others = lengths[q.correct], lengths[:q.correct] + lengths[q.correct + 1:]
        longest += mine > max(others)
        shortest += mine < min(others)
    for slot, expected in fair.items():  # within three standard deviations of a fair shuffle
        assert abs(at[slot] - expected) <= 3 * math.sqrt(expected) + 1, (slot, at, fair)
    assert longest <= 0.4 * DRAWS and shortest <= 0.4 * DRAWS, (longest, shortest)


# an option's headline value: its first number, scientific notation (2e6, 1.5e−5) included
_HEADLINE = re.compile(r"(?<![\w.−])−?[0-9]+(?:\.[0-9]+)?(?:e−?[0-9]+)?")
#: No value rank may hold the right answer in more than this share of the draws.
RANK_SHARE = 0.5


def _headline(text: str) -> float | None:
    m = _HEADLINE.search(text)
    return None if m is None else float(m.group(0).replace("−", "-"))


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_no_value_rank_tells_a_drawn_answer(name):
    """Over 200 draws the right value is not kept at one rank among the values on offer: counted
    from the smallest up (how many options show less) and from the largest down (how many show
    more), no rank holds the answer in more than half of the draws. An option's value is the first
    number it shows (a pair's or a vector's first component); options that show the right value
    again count on neither side; templates whose options show no numbers are skipped.

    The bound: by chance one rank of a four-option question holds the answer in a quarter of the
    draws (a third with three options), give or take 3% over 200 draws. Half is far beyond that, so
    a template that passes has mistakes on both sides of its answer, yet it leaves room for the
    templates whose usual slips mostly err one way; a learner who always bets on "the smallest"
    (or "the second largest") is right at most every second time."""
    from_below, from_above = Counter(), Counter()
    for seed in range(DRAWS):
        q = draw(name, seed)
        values = [_headline(c.text) for c in q.choices]
        if all(v is None for v in values):
            return
        assert None not in values, (seed, [c.text for c in q.choices])
        mine = values[q.correct]
        from_below[sum(v < mine for v in values)] += 1
        from_above[sum(v > mine for v in values)] += 1
    for end, ranks in (("from the smallest", from_below), ("from the largest", from_above)):
        rank, held = ranks.most_common(1)[0]
        assert held <= RANK_SHARE * DRAWS, (end, rank, held, dict(ranks))


def test_an_attempt_is_reproducible_and_the_next_one_is_new():
    for name in TEMPLATES:
        assert draw(name, 11, 3) == draw(name, 11, 3)
        prompts = {draw(name, 11, attempt).prompt for attempt in range(20)}
        assert len(prompts) >= 5, name  # new numbers on (almost) every attempt
    assert draw("clip-loss", 1, 0, salt="a") != draw("clip-loss", 1, 0, salt="b")


def test_every_chapter_has_two_fresh_questions_and_every_template_is_used():
    chapters = load_chapters()
    used = set()
    for ch in chapters:
        assert len(ch.fresh) >= 2, ch.slug
        for f in ch.fresh:
            assert TEMPLATES[f.template].chapter == ch.id, (ch.slug, f.template)
            used.add(f.template)
            q = f.draw(seed=5, attempt=0)
            assert q.fresh and q.id == f.id and len(q.options) >= 3
    assert used == set(TEMPLATES)
    ids = [q.id for ch in chapters for q in (*ch.quiz, *ch.fresh)]
    assert len(ids) == len(set(ids))


def test_the_early_stop_verdict_is_no_giveaway():
    # the approx-kl question asks for the estimate and whether the epochs stop: the right answer
    # says "yes" about as often as "no", so the verdict alone tells nothing
    said = Counter()
    for seed in range(DRAWS):
        q = draw("approx-kl", seed)
        right = q.choices[q.correct].text
        said["yes" if right.endswith("stop? yes") else "no"] += 1
        assert (q.params["target_kl"] < q.working.value("approx_kl")) == right.endswith("yes")
    assert 0.35 * DRAWS <= said["yes"] <= 0.65 * DRAWS, said
