"""Quiz questions with fresh numbers: templates whose numbers are drawn anew on every attempt.

A template draws its inputs from a seeded ``random.Random``, works the right answer with a
calculator, and works each wrong option as a typical mistake would (no clip, the wrong KL
direction, bits instead of nats, ...), so a wrong pick is explained by the mistake it matches:
the explanation of a wrong option starts with the mistake's name. Every number is written by
``fmt``, the display rule of the whole tutor. Options whose shown values coincide are dropped (a
mistake that happens to give the right number is no mistake), and so is a mistake whose value a
learner could rule out on sight (a negative KL, a share above 1): it would test nothing. The
options are shuffled by the same generator, so no position tells the answer. Nor does the order
of the values: a template offers slips that overshoot as well as ones that fall short, and the
generator picks which to show so that the answer is now the smallest, now the largest, now in
between.

    >>> q = draw("clip-loss", seed=7, attempt=0)
    >>> q.choices[q.correct].mistake
    ''

The same (template, seed, attempt, salt) always gives the same question: the tutor keeps the
seed and each question's attempt number in the progress file, so a restart shows the question
as it was and a retry draws new numbers. Standard library only.
"""

from __future__ import annotations

import math
import random
import re
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

from calculators.derivation import Derivation, fmt, fmtp


class Choice(NamedTuple):
    """One option: its text, the explanation shown after an answer, and the mistake it matches
    ("" for the right answer)."""

    text: str
    why: str
    mistake: str = ""
    value: Any = None


class Drawn(NamedTuple):
    """One question made from drawn numbers."""

    template: str
    prompt: str
    choices: tuple[Choice, ...]
    correct: int
    params: dict[str, Any]  # the drawn inputs, by the calculator's names
    working: Derivation  # the calculator's derivation of the right answer


class Template(NamedTuple):
    name: str
    chapter: int
    title: str  # what it asks, in a few words
    make: Callable[[random.Random], Drawn | None]  # None: these numbers cannot make a fair question


#: Redraws before a template gives up (each try keeps drawing from the same generator).
MAX_TRIES = 200


def _line(d: Derivation, key: str) -> str:
    """One step as a line of working: formula = numbers = value."""
    s = d.step(key)
    parts = [s.formula] if s.formula else []
    if s.working:
        parts.append(s.working)
    parts.append(s.display)
    return " = ".join(parts)


#: An option's headline value: its first number, scientific notation (2e6, 1.5e−5) included.
_VALUE = re.compile(r"(?<![\w.−])−?[0-9]+(?:\.[0-9]+)?(?:e−?[0-9]+)?")


def _headline(text: str) -> float | None:
    """The first number an option shows (the first component of a pair or a vector), or None."""
    m = _VALUE.search(text)
    return None if m is None else float(m.group(0).replace("−", "-"))


#: Below this size a nonzero number in an option is what float rounding left of a 0 (Σ ln(πold/πnew)
#: of a swap, 1.11e−16): the questions draw their numbers on coarse grids, so no value they mean
#: comes near it.
ROUNDING_RESIDUE = 1e-12


def _residue(text: str) -> bool:
    """Whether an option shows a rounding residue (``ROUNDING_RESIDUE``) where its value is 0."""
    return any(0 < abs(float(m.group(0).replace("−", "-"))) < ROUNDING_RESIDUE
               for m in _VALUE.finditer(text))


#: How much likelier the answer is to be shown as the smallest or the largest value than at a
#: rank in between, where the numbers allow both extremes. An extreme needs every shown mistake on one side of
#: the answer, which the numbers allow less often than a rank in between; the extra weight keeps
#: "it is never the smallest" from being a tell.
EXTREME_WEIGHT = 2
#: The share of draws redrawn when the numbers leave the answer only one possible rank (every
#: mistake on one side of it, say, so that it could only be shown as the smallest): such numbers
#: are common for some templates, and keeping them all would make that rank a good bet.
FORCED_REDRAW = 0.5


def _spread(rng: random.Random, right: str, wrong: Sequence[Choice],
            n: int = 3) -> list[Choice] | None:
    """Up to ``n`` of the wrong options, so that the right value's rank among the shown values is
    drawn at random: k mistakes below it and the rest above it, k drawn over what the mistakes on
    offer allow (where both extremes, k = 0 and k = all, are possible, each is ``EXTREME_WEIGHT``
    times as likely as a rank in between). None, in ``FORCED_REDRAW`` of the cases, when only one rank is possible. Mistakes
    that show the right value first (the right L with the wrong slope) are always kept; each side
    keeps its mistakes in the template's order (the most telling first). Options without numbers
    are kept in order."""
    mine = _headline(right)
    values = [_headline(c.text) for c in wrong]
    if mine is None or any(v is None for v in values):
        return list(wrong[:n])
    level = [c for c, v in zip(wrong, values, strict=True) if v == mine][:n]
    below = [c for c, v in zip(wrong, values, strict=True) if v < mine]
    above = [c for c, v in zip(wrong, values, strict=True) if v > mine]
    m = min(n - len(level), len(below) + len(above))
    ks = range(max(0, m - len(above)), min(m, len(below)) + 1)
    if m and len(ks) == 1 and rng.random() < FORCED_REDRAW:
        return None
    both = ks[0] == 0 and ks[-1] == m  # weighting one extreme alone would favour it
    weights = [EXTREME_WEIGHT if both and k in (0, m) else 1 for k in ks]
    k = rng.choices(ks, weights)[0]
    return level + below[:k] + above[:m - k]


def _question(rng: random.Random, name: str, prompt: str, right: Choice,
              wrong: Sequence[Choice], params: dict[str, Any], working: Derivation,
              min_wrong: int = 2, sane: Callable[[float], bool] | None = None) -> Drawn | None:
    """Shuffle the right option among up to three wrong ones that show a different value; None
    when fewer than ``min_wrong`` distinct mistakes remain (the caller draws new numbers). Which
    mistakes are shown is drawn so that the right value is now the smallest, now the largest, now
    in between: a template should offer mistakes on both sides of the answer.

    Every option is written by the templates with ``fmt``, the display rule of the whole tutor,
    so an option reads exactly as the chapters and ``tutor calc`` show that value. ``sane`` says
    which headline values a learner could rule out on sight (a negative KL, a probability above
    1, ...): a mistake that fails it is never shown, since it would tell nothing about the idea.
    Nor is one whose number is float rounding's residue of a 0 (``ROUNDING_RESIDUE``)."""
    assert sane is None or sane(_headline(right.text)), (name, right.text)
    if _residue(right.text):
        return None  # the caller draws new numbers
    shown, kept = {right.text}, []
    for choice in wrong:
        if choice.text in shown or _residue(choice.text):
            continue  # a residue of 0 would read as a strange number, or as a second 0
        if sane is not None and not sane(_headline(choice.text)):
            continue
        shown.add(choice.text)
        kept.append(choice)
    if len(kept) < min_wrong:
        return None
    shown_wrong = _spread(rng, right.text, kept)
    if shown_wrong is None:
        return None
    choices = [right, *shown_wrong]
    rng.shuffle(choices)
    return Drawn(name, prompt, tuple(choices), choices.index(right), params, working)


def _mistake(name: str, text: str, explanation: str, value: Any = None) -> Choice:
    return Choice(text, f"{name}: {explanation}", name, value)


def _grid(lo: float, hi: float, step: float) -> list[float]:
    n = round((hi - lo) / step)
    return [round(lo + i * step, 10) for i in range(n + 1)]


# --- chapter 0: one step along the gradient ------------------------------------------------------

def _step_promise(rng: random.Random) -> Drawn | None:
    from calculators.budget import first_order_step

    g = (rng.choice([-2, -1.5, -1, -0.5, 0.5, 1, 1.5, 2]), rng.choice([-1.5, -1, -0.5, 0.5, 1, 1.5]))
    alpha = rng.choice([0.05, 0.1, 0.2, 0.25, 0.5])
    d = first_order_step(g, alpha, curvature=1.0)
    promised, g2 = d.value("promised"), d.value("grad_sq")
    norm = math.sqrt(g2)
    prompt = (f"A vanilla policy-gradient step θ′ = θ + α∇θJ with ∇θJ = g = {fmt(g)} and "
              f"α = {fmt(alpha)}. By how much does the linear (first-order) model promise J will "
              "rise?")
    right = Choice(fmt(promised), f"Right: the model predicts gᵀΔθ with Δθ = αg, so "
                   f"{_line(d, 'promised')}. How much of it is real depends on the curvature.",
                   value=promised)
    wrong = [
        _mistake("Length, not squared length", fmt(alpha * norm),
                 f"α‖g‖ = {fmt(alpha)} × {fmt(norm)} is how far θ moves; the gain is gᵀΔθ = α‖g‖² "
                 f"= {fmt(promised)}."),
        _mistake("α left out", fmt(g2), f"‖g‖² = {fmt(g2)} is the slope of J along g squared; "
                 f"the step is α = {fmt(alpha)} times as long, so the gain is {fmt(promised)}."),
        _mistake("Components summed", fmt(alpha * (g[0] + g[1])),
                 f"α(g₁ + g₂) ignores that each component moves θ by αgᵢ and gains gᵢ·αgᵢ: "
                 f"α(g₁² + g₂²) = {fmt(promised)}."),
        _mistake("The step's squared length", fmt(alpha ** 2 * g2),
                 f"‖Δθ‖² = α²‖g‖² = {fmt(alpha ** 2 * g2)} is how far θ moves, squared; the gain "
                 f"multiplies the step by the slope g, not by itself: gᵀΔθ = α‖g‖² = {fmt(promised)}."),
        _mistake("Square of the sum", fmt(alpha * (g[0] + g[1]) ** 2),
                 f"α(g₁ + g₂)² squares the sum of the components; the gain sums their squares: "
                 f"α(g₁² + g₂²) = {fmt(promised)}."),
        _mistake("The slope, not the gain", fmt(norm),
                 f"‖g‖ = {fmt(norm)} is how steeply J rises along g, per unit of distance; the step "
                 f"covers α‖g‖ of it, so the gain is ‖g‖ × α‖g‖ = {fmt(promised)}."),
        _mistake("One component only", fmt(alpha * g[0] ** 2),
                 f"αg₁² = {fmt(alpha * g[0] ** 2)} is the gain along θ₁ alone; θ₂ moves too, by αg₂, "
                 f"and adds αg₂²: α(g₁² + g₂²) = {fmt(promised)}."),
    ]
    # a step along the gradient never promises a loss: gᵀ(αg) = α‖g‖² ≥ 0
    return _question(rng, "step-promise", prompt, right, wrong, {"grad": g, "alpha": alpha}, d,
                     sane=lambda v: v >= 0)


def _safe_step(rng: random.Random) -> Drawn | None:
    from calculators.budget import first_order_step

    h = rng.choice([0.5, 0.8, 1.25, 2, 2.5, 4, 5, 8])
    g = (rng.choice([0.5, 1, 2, 3]), rng.choice([-1, -0.5, 0.5, 1, 2]))
    d = first_order_step(g, 1 / h, h)
    zero, best, g2 = d.value("zero_alpha"), d.value("best_alpha"), d.value("grad_sq")
    prompt = (f"Along the gradient g = {fmt(g)} the return bends down with curvature h = {fmt(h)}: "
              "J(θ + αg) = J(θ) + α‖g‖² − ½h·α²‖g‖². Beyond which step size α does a step leave "
              "the policy worse than where it started?")
    right = Choice(f"α = {fmt(zero)}", f"Right: the gain α‖g‖²(1 − ½hα) is positive only while "
                   f"α < 2/h; {_line(d, 'zero_alpha')}. ‖g‖² scales the gain, not where it ends.",
                   value=zero)
    wrong = [
        _mistake("The best step, not the last safe one", f"α = {fmt(best)}",
                 f"1/h = {fmt(best)} is where the gain peaks; it falls back to zero only at "
                 f"2/h = {fmt(zero)}."),
        _mistake("Divided by ‖g‖²", f"α = {fmt(2 / (h * g2))}",
                 f"‖g‖² = {fmt(g2)} multiplies every term of the gain, so it cancels: the zero is "
                 f"at 2/h = {fmt(zero)}."),
        _mistake("The ½ moved to the other side", f"α = {fmt(1 / (2 * h))}",
                 f"1 − ½hα = 0 gives α = 1/(½h) = 2/h = {fmt(zero)}; 1/(2h) multiplies by the ½ "
                 "where the equation divides by it."),
        _mistake("Curvature inverted", f"α = {fmt(h / 2)}",
                 f"a sharper bend (larger h) must shorten the safe step, so it is 2/h = {fmt(zero)}, "
                 "not h/2."),
        _mistake("Step length, not step size", f"α = {fmt(2 * math.sqrt(g2) / h)}",
                 f"2‖g‖/h = {fmt(2 * math.sqrt(g2) / h)} is how far θ has moved at the zero, "
                 f"‖Δθ‖ = α‖g‖; the step size α itself is 2/h = {fmt(zero)}."),
        _mistake("Multiplied by ‖g‖²", f"α = {fmt(2 * g2 / h)}",
                 f"a steeper slope does not buy a longer step: ‖g‖² = {fmt(g2)} multiplies both the "
                 f"gain and the loss from the bend, so it cancels and the zero stays at 2/h = "
                 f"{fmt(zero)}."),
    ]
    return _question(rng, "safe-step", prompt, right, wrong, {"grad": g, "curvature": h}, d,
                     sane=lambda v: v > 0)


# --- chapter 1: samples and seconds --------------------------------------------------------------

def _wall_clock(rng: random.Random) -> Drawn | None:
    from calculators.budget import race

    n_ppo = rng.choice([1_000_000, 2_000_000, 3_000_000, 5_000_000])
    r_ppo = rng.choice([2_000, 4_000, 5_000, 10_000, 20_000])
    n_sac = rng.choice([100_000, 150_000, 200_000, 300_000, 500_000])
    r_sac = rng.choice([25, 50, 100, 200, 400])
    d = race(n_ppo, r_ppo, n_sac, r_sac, "PPO", "SAC")
    faster, speedup = d.value("faster"), d.value("speedup")
    if speedup < 2:  # a near tie teaches little, and leaves no slip that falls short of it
        return None
    slower = "SAC" if faster == "PPO" else "PPO"
    prompt = (f"In a fast simulator PPO needs {n_ppo:,} env steps and its parallel envs collect "
              f"{r_ppo:,} steps a second; SAC needs only {n_sac:,} steps but, updating its "
              f"networks after each one, manages {r_sac:,} a second. Which run finishes first, "
              "and how many times sooner?")
    t_ppo, t_sac = d.value("time_a"), d.value("time_b")
    facts = (f"PPO takes {n_ppo:,} / {r_ppo:,} = {fmt(t_ppo)} s, SAC {n_sac:,} / {r_sac:,} = "
             f"{fmt(t_sac)} s")
    right = Choice(f"{faster}, {fmt(speedup)}× sooner",
                   f"Right: time is steps / rate. {facts}.", value=(faster, speedup))
    fewer = "SAC" if n_sac < n_ppo else "PPO"
    sample_ratio = max(n_ppo, n_sac) / min(n_ppo, n_sac)
    by_product = (n_ppo * r_ppo, n_sac * r_sac)
    prod_winner = "PPO" if by_product[0] < by_product[1] else "SAC"
    busier = "PPO" if r_ppo > r_sac else "SAC"
    rate_ratio = max(r_ppo, r_sac) / min(r_ppo, r_sac)
    wrong = [
        _mistake("Samples, not seconds", f"{fewer}, {fmt(sample_ratio)}× sooner",
                 f"{fewer} needs {fmt(sample_ratio)}× fewer samples, but the clock counts seconds: "
                 f"{facts}."),
        _mistake("Multiplied by the rate", f"{prod_winner}, {fmt(max(by_product) / min(by_product))}× sooner",
                 f"steps × rate has no meaning as a time; divide: {facts}."),
        _mistake("Winner swapped", f"{slower}, {fmt(speedup)}× sooner",
                 f"the ratio is right but it belongs to {faster}: {facts}."),
        _mistake("Rates, not times", f"{busier}, {fmt(rate_ratio)}× sooner",
                 f"{busier} collects steps {fmt(rate_ratio)}× as fast, but the runs need different "
                 f"numbers of steps; time is steps / rate: {facts}."),
        _mistake("Extra time, not times as long", f"{faster}, {fmt(speedup - 1)}× sooner",
                 f"the slower run takes {fmt(speedup - 1)}× the faster one's time on top of it, so "
                 f"{fmt(speedup)}× as long in all: {facts}."),
        _mistake("Ratios subtracted", f"{faster}, {fmt(abs(sample_ratio - rate_ratio))}× sooner",
                 f"one run needs {fmt(sample_ratio)}× the steps, the other runs {fmt(rate_ratio)}× "
                 f"as fast; factors divide, they do not subtract: {facts}."),
    ]
    params = {"steps_a": n_ppo, "rate_a": r_ppo, "steps_b": n_sac, "rate_b": r_sac}
    # the run that finishes first is at least 1× sooner: a factor below 1 rules itself out
    return _question(rng, "wall-clock", prompt, right, wrong, params, d, sane=lambda v: v >= 1)


def _replay_reuse(rng: random.Random) -> Drawn | None:
    from calculators.budget import replay_use

    u = rng.choice([1, 2, 4])
    b = rng.choice([64, 100, 128, 256, 512])
    k = rng.choice([4, 5, 10, 20])
    n = rng.choice([50_000, 100_000, 200_000, 500_000])
    d = replay_use(u, b, k)
    uses = d.value("replay_uses")
    prompt = (f"An off-policy learner makes {u} gradient update{'s' if u > 1 else ''} per env step, "
              f"each on a minibatch of {b} transitions drawn uniformly from a full replay buffer of "
              f"{n:,}. On average, how many minibatches is one stored transition drawn into? "
              f"(PPO, for comparison, uses each sample {k} times.)")
    right = Choice(fmt(uses), f"Right: it stays {n:,} steps and is drawn with chance "
                   f"{u * b}/{n:,} each step, so {_line(d, 'replay_uses')}, whatever the "
                   "buffer's size.", value=uses)
    wrong = [
        _mistake("The chance per step, not the total", fmt(u * b / n),
                 f"{u * b}/{n:,} = {fmt(u * b / n)} is the chance on one step; over the "
                 f"{n:,} steps it stays, that adds up to U·B = {fmt(uses)}."),
        _mistake("The buffer's size", fmt(n), f"a transition stays {n:,} steps, but on each it "
                 f"is drawn only with chance {u * b}/{n:,}: U·B = {fmt(uses)} in all."),
        _mistake("Batch size left out", fmt(u), f"each update draws {b} transitions, not one: "
                 f"U·B = {fmt(uses)}."),
        _mistake("PPO's count", fmt(k), f"{k} is PPO's epochs; with replay it is U·B = {fmt(uses)}."),
        _mistake("Every update counted", fmt(u * n),
                 f"in the {n:,} steps it stays the learner makes {u * n:,} updates, but each "
                 f"minibatch holds only {b} of the {n:,} transitions: U·B = {fmt(uses)}."),
        _mistake("Minibatches per pass over the buffer", fmt(n / b),
                 f"{n:,} / {b} = {fmt(n / b)} minibatches would cover the buffer once, as an epoch "
                 f"would; replay draws at random, {u * b} transitions a step, so each is drawn "
                 f"U·B = {fmt(uses)} times."),
    ]
    return _question(rng, "replay-reuse", prompt, right, wrong,
                     {"updates_per_step": u, "batch_size": b, "epochs": k}, d)


# --- chapter 2: the natural gradient -------------------------------------------------------------

def _fisher_draw(rng: random.Random) -> tuple[tuple[float, float], tuple[float, float]]:
    a, b = rng.sample([0.25, 0.5, 1.0, 2.0, 4.0], 2)
    g = (rng.choice([0.5, 1.0, 1.5, 2.0]), rng.choice([-1.0, -0.5, 0.5, 1.0, 2.0]))
    return (a, b), g


def _npg_step_size(rng: random.Random) -> Drawn | None:
    from calculators.natural_gradient import npg

    (a, b), g = _fisher_draw(rng)
    delta = rng.choice([0.005, 0.01, 0.02, 0.05])
    if (a, b, g, delta) == (4.0, 0.5, (1.0, 1.0), 0.01):  # chapter 2's example
        return None
    d = npg([[a, 0.0], [0.0, b]], g, delta)
    beta, gng = d.value("max_step"), d.value("g_finv_g")
    gfg = g[0] ** 2 * a + g[1] ** 2 * b
    g2 = g[0] ** 2 + g[1] ** 2
    prompt = (f"F = diag({fmt(a)}, {fmt(b)}), g = {fmt(g)} and a KL budget δ = {fmt(delta)}. "
              "What step size β makes TRPO's step βF⁻¹g spend exactly δ?")
    right = Choice(f"β = {fmt(beta)}", f"Right: ½β²·gᵀF⁻¹g = δ, with gᵀF⁻¹g = {fmt(gng)}; "
                   f"{_line(d, 'max_step')}.", value=beta)
    wrong = [
        _mistake("gᵀFg, not gᵀF⁻¹g", f"β = {fmt(math.sqrt(2 * delta / gfg))}",
                 f"the step is βF⁻¹g, so its KL is ½β²(F⁻¹g)ᵀF(F⁻¹g) = ½β²·gᵀF⁻¹g = "
                 f"½β² × {fmt(gng)}, not gᵀFg = {fmt(gfg)}."),
        _mistake("The 2 dropped", f"β = {fmt(math.sqrt(delta / gng))}",
                 f"the KL is ½ΔᵀFΔ, so ½β²·{fmt(gng)} = δ gives β = √(2δ / {fmt(gng)}) = {fmt(beta)}."),
        _mistake("No square root", f"β = {fmt(2 * delta / gng)}",
                 f"β enters the KL squared: β² = 2δ / gᵀF⁻¹g, so β = {fmt(beta)}."),
        _mistake("F left out", f"β = {fmt(math.sqrt(2 * delta / g2))}",
                 f"‖g‖² = {fmt(g2)} measures the step as if every direction cost the same; TRPO "
                 f"measures it with F: β = √(2δ / gᵀF⁻¹g) = √(2δ / {fmt(gng)}) = {fmt(beta)}."),
        _mistake("Root of the top only", f"β = {fmt(math.sqrt(2 * delta) / gng)}",
                 f"√(2δ) / gᵀF⁻¹g takes the root of 2δ but not of gᵀF⁻¹g = {fmt(gng)}; the root "
                 f"covers the whole fraction: β = √(2δ / {fmt(gng)}) = {fmt(beta)}."),
        _mistake("The 2 taken out of the root", f"β = {fmt(2 * math.sqrt(delta / gng))}",
                 f"√(2δ / x) is √2·√(δ / x), not 2·√(δ / x): β = √(2δ / {fmt(gng)}) = {fmt(beta)}."),
    ]
    return _question(rng, "npg-step-size", prompt, right, wrong,
                     {"fisher": ((a, 0.0), (0.0, b)), "grad": g, "delta": delta}, d)


def _vanilla_kl(rng: random.Random) -> Drawn | None:
    from calculators.natural_gradient import npg

    (a, b), g = _fisher_draw(rng)
    alpha = rng.choice([0.05, 0.1, 0.2, 0.25])
    d = npg([[a, 0.0], [0.0, b]], g, alpha=alpha)
    kl = d.value("vanilla_kl")
    gfg = g[0] ** 2 * a + g[1] ** 2 * b
    g2 = g[0] ** 2 + g[1] ** 2
    prompt = (f"F = diag({fmt(a)}, {fmt(b)}) and g = {fmt(g)}. A vanilla step Δθ = αg with "
              f"α = {fmt(alpha)}: what KL does the estimate ½ΔθᵀFΔθ put on it?")
    right = Choice(f"KL ≈ {fmt(kl)}", f"Right: ½α²·gᵀFg with gᵀFg = {fmt(gfg)}; "
                   f"{_line(d, 'vanilla_kl')}.", value=kl)
    wrong = [
        _mistake("F⁻¹ in place of F", f"KL ≈ {fmt(d.value('natural_kl'))}",
                 f"½α²·gᵀF⁻¹g is the KL of the natural step αF⁻¹g; the vanilla step αg costs "
                 f"½α²·gᵀFg = {fmt(kl)}."),
        _mistake("The ½ dropped", f"KL ≈ {fmt(alpha ** 2 * gfg)}",
                 f"the quadratic estimate is ½ΔθᵀFΔθ: {fmt(kl)}."),
        _mistake("α not squared", f"KL ≈ {fmt(0.5 * alpha * gfg)}",
                 f"Δθ = αg appears twice in ΔθᵀFΔθ, so the KL carries α² = {fmt(alpha ** 2)}: "
                 f"{fmt(kl)}."),
        _mistake("F left out", f"KL ≈ {fmt(0.5 * alpha ** 2 * g2)}",
                 f"½α²‖g‖² = {fmt(0.5 * alpha ** 2 * g2)} treats every parameter direction alike; "
                 f"the KL weights them by F: ½α²·gᵀFg = {fmt(kl)}."),
        _mistake("A step of length α", f"KL ≈ {fmt(0.5 * alpha ** 2 * gfg / g2)}",
                 f"½α²·gᵀFg/‖g‖² is the KL of a step of length α along g; the step αg is ‖g‖ = "
                 f"{fmt(math.sqrt(g2))} times as long, so its KL is ½α²·gᵀFg = {fmt(kl)}."),
        _mistake("One parameter's term only", f"KL ≈ {fmt(0.5 * alpha ** 2 * a * g[0] ** 2)}",
                 f"½α²·F₁₁g₁² = {fmt(0.5 * alpha ** 2 * a * g[0] ** 2)} counts the move of θ₁ alone; "
                 f"θ₂ moves too and adds ½α²·F₂₂g₂²: {fmt(kl)}."),
    ]
    return _question(rng, "vanilla-kl", prompt, right, wrong,
                     {"fisher": ((a, 0.0), (0.0, b)), "grad": g, "alpha": alpha}, d,
                     sane=lambda v: v >= 0)


# --- chapter 3: KL and importance weights --------------------------------------------------------

def _kl_old_new(rng: random.Random) -> Drawn | None:
    from calculators.information import kl

    p, q = rng.sample(_grid(0.1, 0.9, 0.05), 2)
    if (p, q) == (0.5, 0.9):  # chapter 3's example
        return None
    old, new = (p, round(1 - p, 10)), (q, round(1 - q, 10))
    d = kl(list(old), list(new))
    bits = kl(list(old), list(new), bits=True)
    value = d.value("kl_pq")
    unweighted = math.fsum(math.log(a / b) for a, b in zip(old, new, strict=True))
    terms = (d.value("pq_term_1"), d.value("pq_term_2"))
    fell, gained = max(terms), min(terms)  # the action whose probability fell has the positive term
    quadratic = 0.5 * math.fsum((b - a) ** 2 / a for a, b in zip(old, new, strict=True))
    prompt = (f"A two-action policy moves from πold = {fmt(old)} to πnew = {fmt(new)}. What is "
              "DKL(πold ‖ πnew), the divergence TRPO caps, in nats?")
    right = Choice(fmt(value), f"Right: Σ πold·ln(πold/πnew) = {fmt(d.value('pq_term_1'))} + "
                   f"{fmtp(d.value('pq_term_2'))} = {fmt(value)} nats.", value=value)
    wrong = [
        _mistake("Wrong KL direction", fmt(d.value("kl_qp")),
                 f"that is DKL(πnew ‖ πold), weighted by the new probabilities; TRPO's cap weights "
                 f"by πold: {fmt(value)}."),
        _mistake("Bits, not nats", fmt(bits.value("kl_pq")),
                 f"log₂ gives bits; nats use ln, and {fmt(bits.value('kl_pq'))} bits = {fmt(value)} "
                 "nats."),
        _mistake("One action's term only", fmt(fell),
                 f"πold·ln(πold/πnew) = {fmt(fell)} for the action that lost probability is only "
                 f"one term; the other action's term, {fmt(gained)}, counts too: {fmt(value)}."),
        _mistake("log₁₀, not ln", fmt(value / math.log(10)),
                 f"a calculator's log key is base 10; the KL in nats uses ln: {fmt(value)}."),
        _mistake("The quadratic estimate", fmt(quadratic),
                 f"½Σ(πnew − πold)²/πold = {fmt(quadratic)} is the KL's second-order estimate, the "
                 f"½ΔᵀFΔ of Chapter 2, close only for small moves; the KL itself is "
                 f"{fmt(value)}."),
        _mistake("Logs not weighted by πold", fmt(unweighted),
                 f"Σ ln(πold/πnew) = {fmt(unweighted)} counts every action equally; the KL weights "
                 f"each log-ratio by πold: {fmt(value)}."),
    ]
    # a KL is never negative: an option below 0 would rule itself out
    return _question(rng, "kl-old-new", prompt, right, wrong, {"p": old, "q": new}, d,
                     sane=lambda v: v >= 0)


def _importance_weight(rng: random.Random) -> Drawn | None:
    from calculators.policy import ratio

    old, new = rng.sample([0.02, 0.04, 0.05, 0.1, 0.2, 0.25, 0.3, 0.4, 0.5, 0.6, 0.75, 0.8, 0.9], 2)
    if (new, old) in ((0.9, 0.5), (0.99, 0.05)):  # chapter 3's examples
        return None
    d = ratio(new, old)
    r = d.value("ratio")
    prompt = (f"An action had probability {fmt(old)} under πold; the updated policy gives it "
              f"{fmt(new)}. By what factor does importance sampling reweight that sample?")
    right = Choice(f"{fmt(r)}×", f"Right: the weight is r = πnew/πold; {_line(d, 'ratio')}.", value=r)
    wrong = [
        _mistake("Inverted ratio", f"{fmt(old / new)}×",
                 f"πold/πnew undoes the correction; the sample was drawn from πold, so it is "
                 f"reweighted by πnew/πold = {fmt(r)}."),
        _mistake("Difference, not ratio", f"{fmt(new - old)}×",
                 f"importance sampling multiplies by the ratio of the densities: {fmt(r)}."),
        _mistake("πold left out", f"{fmt(new)}×",
                 f"πnew = {fmt(new)} says how often the new policy picks the action, but the sample "
                 f"was drawn {fmt(old)} of the time: the weight is πnew/πold = {fmt(r)}."),
        _mistake("Log-probabilities divided", f"{fmt(math.log(new) / math.log(old))}×",
                 f"ln πnew / ln πold = {fmt(math.log(new) / math.log(old))} divides the logs; in log "
                 f"space a ratio is a difference, r = exp(ln πnew − ln πold) = {fmt(r)}."),
        _mistake("πnew left out", f"{fmt(1 / old)}×",
                 f"1/πold = {fmt(1 / old)} undoes how often πold picked the action but forgets how "
                 f"often πnew picks it: the weight is πnew/πold = {fmt(r)}."),
        _mistake("Probabilities used as log-probabilities", f"{fmt(math.exp(new - old))}×",
                 f"the weight is exp(log πnew − log πold); exp(πnew − πold) = "
                 f"{fmt(math.exp(new - old))} subtracts the probabilities themselves: {fmt(r)}."),
    ]
    # a weight is a ratio of probabilities: never 0 or below
    return _question(rng, "importance-weight", prompt, right, wrong, {"new": new, "old": old}, d,
                     sane=lambda v: v > 0)


# --- chapters 4 and 5: the clip, GAE and the whole loss ------------------------------------------

_EPS = [0.1, 0.15, 0.2, 0.25, 0.3]
_RATIOS = _grid(0.5, 1.6, 0.05)


def _clip_mistakes(d: Derivation, prefix: str = "L = ") -> list[Choice]:
    """The usual slips in L_CLIP, most telling first; those that give the right value drop out."""
    from calculators.policy import clip

    r, adv, eps = d.inputs["r"], d.inputs["adv"], d.inputs["eps"]
    unclipped, clipped, loss = d.value("unclipped"), d.value("clipped"), d.value("loss")
    cr = d.value("clipped_ratio")
    lo, hi = 1 - eps, 1 + eps
    band = f"[{fmt(lo)}, {fmt(hi)}]"
    inverted = clip(1 / r, adv, eps).value("loss")
    out = [
        _mistake("No clip", f"{prefix}{fmt(unclipped)}",
                 f"r·A = {fmt(r)} × {fmtp(adv)} = {fmt(unclipped)} is the unclipped term; PPO "
                 f"keeps min(r·A, clip(r, {fmt(lo)}, {fmt(hi)})·A) = {fmt(loss)}."),
        _mistake("No min: the clipped term alone", f"{prefix}{fmt(clipped)}",
                 f"clip(r)·A = {fmt(cr)} × {fmtp(adv)} = {fmt(clipped)}, but the min keeps the "
                 f"smaller of it and r·A = {fmt(unclipped)}: {fmt(loss)}."),
        _mistake("Max, not min", f"{prefix}{fmt(max(unclipped, clipped))}",
                 f"PPO takes the pessimistic min of {fmt(unclipped)} and {fmt(clipped)}: {fmt(loss)}."),
    ]
    if lo <= r <= hi:
        edge = hi if r >= 1 else lo
        out.append(_mistake("Clipped inside the band", f"{prefix}{fmt(edge * adv)}",
                            f"r = {fmt(r)} lies inside {band}, so clip leaves it alone and both "
                            f"terms are r·A = {fmt(loss)}."))
    else:
        edge = lo if cr == hi else hi
        out.append(_mistake("Wrong edge", f"{prefix}{fmt(min(unclipped, edge * adv))}",
                            f"a ratio {'above' if r > hi else 'below'} the band is pinned to the "
                            f"nearer edge {fmt(cr)}, not {fmt(edge)}: L = {fmt(loss)}."))
    out += [
        _mistake("Not multiplied by A", f"{prefix}{fmt(min(r, cr))}",
                 f"clip(r) = {fmt(cr)} is a ratio; each term is a ratio times A = {fmt(adv)}: "
                 f"L = {fmt(loss)}."),
        _mistake("The ratio's change, not the ratio",
                 f"{prefix}{fmt(min((r - 1) * adv, (cr - 1) * adv) + 0.0)}",
                 f"(r − 1)·A measures how far the ratio moved; L_CLIP multiplies the ratio itself: "
                 f"min({fmt(r)} × {fmtp(adv)}, {fmt(cr)} × {fmtp(adv)}) = {fmt(loss)}."),
        _mistake("Clipped ratio taken as 1", f"{prefix}{fmt(min(unclipped, adv))}",
                 f"clip(r, {fmt(lo)}, {fmt(hi)}) leaves a ratio inside {band} alone and moves one "
                 f"outside only to the nearer edge, never to 1: L = {fmt(loss)}."),
        _mistake("Ratio upside down", f"{prefix}{fmt(inverted)}",
                 f"πold/πnew = {fmt(1 / r)} gives L = {fmt(inverted)}; the ratio is "
                 f"r = πnew/πold = {fmt(r)}, and L = {fmt(loss)}."),
    ]
    return out


def _same_sign(adv: float) -> Callable[[float], bool]:
    """Both terms of L_CLIP are a positive ratio times A, so L has the sign of A: an option with
    the other sign rules itself out."""
    return lambda value: value * adv > 0


def _kept(d: Derivation) -> str:
    picked = d.value("picked")
    return "where both terms agree" if picked.startswith("both") else f"the {picked} term"


def _clip_loss(rng: random.Random) -> Drawn | None:
    from calculators.policy import clip, kink

    eps = rng.choice(_EPS)
    adv = rng.choice([-3, -2, -1.5, -1, -0.5, 0.5, 1, 1.5, 2, 3])
    r = rng.choice(_RATIOS)
    if kink(r, adv, eps) or (r, abs(adv), eps) in ((1.5, 2, 0.2), (2.0, 2, 0.2), (1.8, 2, 0.2)):
        return None
    d = clip(r, adv, eps)
    prompt = (f"PPO with ε = {fmt(eps)}: a sample has advantage A = {fmt(adv)} and ratio "
              f"r = {fmt(r)}. What is its LCLIP = min(r·A, clip(r, 1−ε, 1+ε)·A)?")
    right = Choice(f"L = {fmt(d.value('loss'))}", f"Right: {_line(d, 'loss')}, {_kept(d)}.",
                   value=d.value("loss"))
    return _question(rng, "clip-loss", prompt, right, _clip_mistakes(d),
                     {"r": r, "adv": adv, "eps": eps}, d, sane=_same_sign(adv))


def _bad_action_loss(rng: random.Random) -> Drawn | None:
    from calculators.policy import clip, kink

    eps = rng.choice(_EPS)
    adv = rng.choice([-3, -2.5, -2, -1.5, -1, -0.5])
    # below, inside or above the band: above it the unclipped term is kept, and every usual slip
    # gives a larger L, so that case is drawn less often lest "the smallest" tell the answer
    side = rng.choice(["below", "below", "inside", "inside", "inside", "above"])
    r = rng.choice([x for x in _grid(0.4, 1.8, 0.1)
                    if side == ("below" if x < 1 - eps else "above" if x > 1 + eps else "inside")])
    if kink(r, adv, eps) or (r, adv, eps) in ((1.0, -2, 0.2), (0.8, -2, 0.2), (0.5, -2, 0.2),
                                              (1.5, -2, 0.2)):
        return None
    d = clip(r, adv, eps)
    where = ("above the band" if r > 1 + eps else "below the band" if r < 1 - eps
             else "inside the band")
    prompt = (f"A bad action: A = {fmt(adv)}, ε = {fmt(eps)}, and the update left its ratio at "
              f"r = {fmt(r)}. What does the min keep, L = ?")
    against = " (a move against A is never clipped away)" if r > 1 + eps else ""
    right = Choice(f"L = {fmt(d.value('loss'))}", f"Right: r is {where}; {_line(d, 'loss')}, "
                   f"{_kept(d)}{against}.", value=d.value("loss"))
    wrong = _clip_mistakes(d)
    return _question(rng, "bad-action-loss", prompt, right, wrong,
                     {"r": r, "adv": adv, "eps": eps}, d, sane=_same_sign(adv))


def _loss_and_slope(rng: random.Random) -> Drawn | None:
    from calculators.policy import clip, kink

    eps = rng.choice(_EPS)
    adv = rng.choice([-2, -1.5, -1, 1, 1.5, 2])
    r = rng.choice(_grid(0.5, 1.6, 0.1))
    if kink(r, adv, eps) or 1 - eps <= r <= 1 + eps:  # outside the band, where the terms differ
        return None
    d = clip(r, adv, eps)
    loss, grad = d.value("loss"), d.value("grad")

    def pair(value: float, slope: float) -> str:
        return f"L = {fmt(value)}, ∂L/∂r = {fmt(slope)}"

    other = adv if grad == 0 else 0.0
    unclipped, clipped = d.value("unclipped"), d.value("clipped")
    cr = d.value("clipped_ratio")
    edge = 1 - eps if cr == 1 + eps else 1 + eps
    prompt = (f"ε = {fmt(eps)}, A = {fmt(adv)}, r = {fmt(r)}. Give the sample's L and its "
              "slope ∂L/∂r (the slope is what pushes r).")
    right = Choice(pair(loss, grad), f"Right: the min keeps the {d.value('picked')} term, "
                   f"{fmt(loss)}; its slope in r is {'A' if grad else '0'} = {fmt(grad)}"
                   f"{', so r is still pushed' if grad else ': flat, r is pushed no further'}.",
                   value=(loss, grad))
    wrong = [
        _mistake("Slope of the other term", pair(loss, other),
                 f"the value is right, but the term the min keeps is the {d.value('picked')} one, "
                 f"whose slope in r is {fmt(grad)}."),
        _mistake("No clip", pair(unclipped, adv),
                 f"r·A and its slope A describe the unclipped surrogate; the min keeps {fmt(loss)} "
                 f"with slope {fmt(grad)}."),
        _mistake("No min: the clipped term alone", pair(clipped, 0.0),
                 f"clip(r)·A = {fmt(clipped)} is flat in r, but the min keeps {fmt(loss)} with "
                 f"slope {fmt(grad)}."),
        _mistake("The ratio's change, not the ratio",
                 pair(min((r - 1) * adv, (cr - 1) * adv) + 0.0, grad),
                 f"(r − 1)·A has the right slope but not the right value: L_CLIP multiplies the "
                 f"ratio itself, L = {fmt(loss)} with slope {fmt(grad)}."),
        _mistake("Wrong edge", pair(min(unclipped, edge * adv), adv if unclipped < edge * adv else 0.0),
                 f"a ratio {'above' if r > 1 else 'below'} the band is pinned to the nearer edge "
                 f"{fmt(cr)}, not {fmt(edge)}: L = {fmt(loss)} with slope {fmt(grad)}."),
        _mistake("Max, not min", pair(max(unclipped, clipped), adv if unclipped > clipped else 0.0),
                 f"PPO keeps the smaller term, the pessimistic one: L = {fmt(loss)} with slope "
                 f"{fmt(grad)}."),
        _mistake("Clipped ratio taken as 1", pair(min(unclipped, adv), adv if unclipped < adv else 0.0),
                 f"a ratio outside the band is moved to the nearer edge {fmt(cr)}, not to 1: "
                 f"L = {fmt(loss)} with slope {fmt(grad)}."),
        _mistake("Not multiplied by A", pair(min(r, cr), 1.0 if r < cr else 0.0),
                 f"min(r, clip(r)) = {fmt(min(r, cr))} compares ratios; each term is a ratio times "
                 f"A = {fmt(adv)}: L = {fmt(loss)} with slope {fmt(grad)}."),
    ]
    return _question(rng, "loss-and-slope", prompt, right, wrong, {"r": r, "adv": adv, "eps": eps}, d,
                     sane=_same_sign(adv))


def _gae_advantage(rng: random.Random) -> Drawn | None:
    from calculators.advantages import returns

    rewards = [rng.choice([0, 0.5, 1, -1]) for _ in range(3)]
    values = [rng.choice(_grid(0.0, 1.0, 0.1)) for _ in range(3)]
    gamma = rng.choice([0.5, 0.8, 0.9])
    lam = rng.choice([0.5, 0.8])
    d = returns(rewards, values, gamma, lam)
    td, mc = returns(rewards, values, gamma, 0.0), returns(rewards, values, gamma, 1.0)
    deltas = d.value("deltas")
    adv = d.value("adv_0")
    no_gamma = deltas[0] + lam * deltas[1] + lam ** 2 * deltas[2]
    flat = deltas[0] + gamma * lam * (deltas[1] + deltas[2])
    shifted = gamma * lam * adv
    prompt = (f"One episode of three steps: rewards {fmt(tuple(rewards))}, critic values "
              f"V(s₀..s₂) = {fmt(tuple(values))}, and it ends after the last reward (V(s₃) = 0). "
              f"With γ = {fmt(gamma)} and λ = {fmt(lam)}, what is GAE's Â₀?")
    right = Choice(f"Â₀ = {fmt(adv)}", f"Right: the TD errors are δ = {fmt(tuple(deltas))}, and "
                   f"Â₀ = δ₀ + γλδ₁ + (γλ)²δ₂ = {fmt(adv)}.", value=adv)
    wrong = [
        _mistake("TD errors the wrong way round", f"Â₀ = {fmt(-adv + 0.0)}",
                 f"a TD error is what happened minus what the critic expected, "
                 f"δₜ = rₜ + γV(sₜ₊₁) − V(sₜ), not V(sₜ) − rₜ − γV(sₜ₊₁): {fmt(adv)}."),
        _mistake("γ left out of the weights", f"Â₀ = {fmt(no_gamma)}",
                 f"each later TD error is discounted by γλ per step, not λ alone: {fmt(adv)}."),
        _mistake("Weights from k = 1", f"Â₀ = {fmt(shifted)}",
                 f"the first TD error counts in full, with weight (γλ)⁰ = 1: Â₀ = δ₀ + γλδ₁ + "
                 f"(γλ)²δ₂ = {fmt(adv)}, not γλδ₀ + (γλ)²δ₁ + (γλ)³δ₂."),
        _mistake("Weights not compounded", f"Â₀ = {fmt(flat)}",
                 f"δ₂ is two steps ahead, so its weight is (γλ)², not γλ: Â₀ = δ₀ + γλδ₁ + "
                 f"(γλ)²δ₂ = {fmt(adv)}."),
        _mistake("λ = 1: the Monte Carlo return", f"Â₀ = {fmt(mc.value('adv_0'))}",
                 f"G₀ − V(s₀) = {fmt(mc.value('adv_0'))} is GAE at λ = 1; λ = {fmt(lam)} fades the "
                 f"later errors faster: {fmt(adv)}."),
        _mistake("λ = 0: the TD error alone", f"Â₀ = {fmt(td.value('adv_0'))}",
                 f"δ₀ = {fmt(deltas[0])} is GAE at λ = 0; at λ = {fmt(lam)} the later errors count "
                 f"too, with weights (γλ)ᵏ: {fmt(adv)}."),
        _mistake("No discount at all", f"Â₀ = {fmt(math.fsum(deltas))}",
                 f"δ₀ + δ₁ + δ₂ = {fmt(math.fsum(deltas))} counts every later error in full; GAE "
                 f"fades them by (γλ)ᵏ: {fmt(adv)}."),
    ]
    return _question(rng, "gae-advantage", prompt, right, wrong,
                     {"rewards": tuple(rewards), "values": tuple(values), "gamma": gamma,
                      "lam": lam}, d)


def _ppo_total(rng: random.Random) -> Drawn | None:
    from calculators.policy import ppo_loss

    eps = rng.choice(_EPS)
    adv = rng.choice([-1, -0.5, 0.5, 1, 2])
    r = rng.choice(_grid(0.7, 1.4, 0.1))
    value, ret = rng.sample(_grid(0.0, 2.0, 0.2), 2)
    entropy = rng.choice([0.3, 0.5, 0.7, 1.0])
    vf_coef = rng.choice([0.5, 1.0])
    ent_coef = rng.choice([0.01, 0.05, 0.1])
    d = ppo_loss(r, adv, value, ret, eps, entropy, vf_coef, ent_coef)
    total, l_clip = d.value("total"), d.value("l_clip")
    wv, bonus, vl = d.value("weighted_value"), d.value("entropy_bonus"), d.value("value_loss")
    clipped = min(max(r, 1 - eps), 1 + eps) * adv
    prompt = (f"One sample: r = {fmt(r)}, A = {fmt(adv)}, ε = {fmt(eps)}; the critic says "
              f"V(s) = {fmt(value)} against the return R̂ = {fmt(ret)}; the policy's entropy is "
              f"H = {fmt(entropy)}. With c_v = {fmt(vf_coef)} and c_H = {fmt(ent_coef)}, what is "
              "PPO's loss L = −LCLIP + c_v·½(V − R̂)² − c_H·H?")
    right = Choice(f"L = {fmt(total)}", f"Right: LCLIP = {fmt(l_clip)}, the value loss "
                   f"½({fmt(value)} − {fmtp(ret)})² = {fmt(vl)}; L = {fmtp(-l_clip)} + "
                   f"{fmtp(wv)} − {fmtp(bonus)} = {fmt(total)}.", value=total)
    wrong = [
        _mistake("Entropy added, not subtracted", f"L = {fmt(-l_clip + wv + bonus)}",
                 f"the bonus rewards entropy, so a loss that is descended subtracts it: {fmt(total)}."),
        _mistake("The ½ dropped", f"L = {fmt(-l_clip + vf_coef * 2 * vl - bonus)}",
                 f"the value loss is ½(V − R̂)² = {fmt(vl)}: {fmt(total)}."),
        _mistake("LCLIP with a plus sign", f"L = {fmt(l_clip + wv - bonus)}",
                 f"SGD descends L and PPO wants LCLIP up, so L carries −LCLIP: {fmt(total)}."),
        _mistake("Value loss subtracted", f"L = {fmt(-l_clip - wv - bonus)}",
                 f"the critic's error is a cost that descent should shrink, so it is added: "
                 f"+c_v·½(V − R̂)² = +{fmt(wv)}: {fmt(total)}."),
        _mistake("No clip in LCLIP", f"L = {fmt(-r * adv + wv - bonus)}",
                 f"the policy term is −min(r·A, clip(r)·A) = {fmtp(-l_clip)}, not −r·A = "
                 f"{fmtp(-r * adv)}: {fmt(total)}."),
        _mistake("Max, not min, in LCLIP", f"L = {fmt(-max(r * adv, clipped) + wv - bonus)}",
                 f"LCLIP keeps the smaller of r·A and clip(r)·A, {fmt(l_clip)}: L = {fmt(total)}."),
        _mistake("c_H left out", f"L = {fmt(-l_clip + wv - entropy)}",
                 f"the entropy enters scaled by c_H = {fmt(ent_coef)}: −c_H·H = −{fmt(bonus)}, "
                 f"not −{fmt(entropy)}: {fmt(total)}."),
    ]
    params = {"r": r, "adv": adv, "value": value, "ret": ret, "eps": eps, "entropy": entropy,
              "vf_coef": vf_coef, "ent_coef": ent_coef}
    return _question(rng, "ppo-total", prompt, right, wrong, params, d)


# --- chapter 6: DDPG and TD3 ---------------------------------------------------------------------

def _td3_target(rng: random.Random) -> Drawn | None:
    from calculators.targets import td3_target

    r = rng.choice([-1, -0.5, 0, 0.5, 1, 2])
    gamma = rng.choice([0.9, 0.95, 0.99])
    # returns of either sign (a task with costs has negative values), so that bootstrapping
    # through the end or leaving γ out does not always raise the target
    sign = rng.choice([1, -1])
    q1, q2 = (sign * q for q in rng.sample([4, 5, 6, 7.5, 8, 9, 10, 11, 12], 2))
    # done = 1 only at a terminal s′; a time-limit cut ends the rollout, not the task, so done = 0
    case = rng.choices(["terminal", "goes on", "cut"], [2, 2, 1])[0]
    done = case == "terminal"
    if (r, gamma, q1, q2, done) == (1, 0.99, 12, 10, False):  # chapter 6's example
        return None
    d = td3_target(r, gamma, q1, q2, done)
    y, low, high = d.value("target"), min(q1, q2), max(q1, q2)
    where = {"terminal": "and s′ is terminal, the task ended there (done = 1)",
             "goes on": "and the episode goes on from s′ (done = 0)",
             "cut": "and the episode's time limit cut it off at s′, which is not terminal"}[case]
    prompt = (f"A transition with reward r = {fmt(r)}, γ = {fmt(gamma)}, {where}; the target "
              f"critics rate the next state Q1′ = {fmt(q1)}, Q2′ = {fmt(q2)}. What is TD3's "
              "target y?")
    cut = (" A time limit stops the rollout, not the task: done = 0 and s′ is bootstrapped."
           if case == "cut" else "")
    right = Choice(f"y = {fmt(y)}", "Right: " + (f"done = 1, nothing is bootstrapped: y = r = {fmt(y)}."
                   if done else f"{_line(d, 'target')}.{cut}"), value=y)
    mean = (q1 + q2) / 2
    if done:
        wrong = [
            _mistake("Bootstrapped through the end", f"y = {fmt(r + gamma * low)}",
                     f"done = 1 means s′ has no future, so nothing is added: y = r = {fmt(y)}."),
            _mistake("Bootstrapped with the max", f"y = {fmt(r + gamma * high)}",
                     f"no critic counts at a terminal s′, least of all the larger: y = {fmt(y)}."),
            _mistake("Bootstrapped without γ", f"y = {fmt(r + low)}",
                     f"s′ is terminal: y = r = {fmt(y)}."),
            _mistake("Target zeroed at the end", "y = 0",
                     f"a terminal s′ is worth 0, but the reward of this last step still counts: "
                     f"y = r = {fmt(y)}."),
            _mistake("Reward discounted", f"y = {fmt(gamma * r)}",
                     f"r is earned on this step, so it is not discounted; only what follows s′ "
                     f"would be, and after a terminal s′ nothing follows: y = r = {fmt(y)}."),
        ]
    else:
        wrong = [
            _mistake("Max, not min", f"y = {fmt(r + gamma * high)}",
                     "the twin critics' min is the cautious estimate that stops overestimation; "
                     f"y = {fmt(y)}."),
            _mistake("γ left out", f"y = {fmt(r + low)}",
                     f"the next state's value is discounted by γ = {fmt(gamma)}: y = {fmt(y)}."),
            _mistake("Average of the critics", f"y = {fmt(r + gamma * mean)}",
                     f"averaging keeps half of the optimistic critic's error; TD3 takes the smaller, "
                     f"{fmt(low)}: y = {fmt(y)}."),
            _mistake("Time-limit cut taken as terminal" if case == "cut" else "Treated as done",
                     f"y = {fmt(r)}",
                     ("s′ was cut off by the time limit, not ended by the task: it still has a "
                      f"future, so done = 0 and the target bootstraps γ·min Q′: y = {fmt(y)}."
                      if case == "cut" else
                      f"the episode goes on, so the target bootstraps γ·min Q′: y = {fmt(y)}.")),
            _mistake("Reward left out", f"y = {fmt(gamma * low)}",
                     f"γ·min Q′ = {fmt(gamma * low)} is the next state's discounted value; the "
                     f"target adds the reward earned on the way, r = {fmt(r)}: y = {fmt(y)}."),
            _mistake("Reward discounted", f"y = {fmt(gamma * (r + low))}",
                     f"γ(r + min Q′) discounts this step's reward too; r is earned now, only s′'s "
                     f"value is discounted: y = r + γ·min Q′ = {fmt(y)}."),
        ]
    return _question(rng, "td3-target", prompt, right, wrong,
                     {"r": r, "gamma": gamma, "q1": q1, "q2": q2, "done": done}, d)


def _critic_gradient(rng: random.Random) -> Drawn | None:
    from calculators.critic import action_grad

    target = (rng.choice(_grid(-0.5, 0.5, 0.1)), rng.choice(_grid(-0.5, 0.5, 0.1)))
    action = (rng.choice(_grid(-0.5, 0.5, 0.1)), rng.choice(_grid(-0.5, 0.5, 0.1)))
    k = (rng.choice([0.5, 1, 2, 3, 4]), rng.choice([0.5, 1, 2, 3, 4]))
    if any(abs(a - t) < 1e-9 for a, t in zip(action, target, strict=True)):
        return None
    d = action_grad(action, target, k)
    g = tuple(d.value("analytic"))

    def vec(xs: Sequence[float]) -> str:
        return "∇aQ = " + fmt(tuple(x + 0.0 for x in xs))

    prompt = (f"A critic Q(s, a) = c − ½Σᵢ kᵢ(aᵢ − a*ᵢ)² with best action a* = {fmt(target)} and "
              f"curvatures k = {fmt(k)}; the actor outputs a = {fmt(action)}. Which way does the "
              "critic tell the actor to move, ∇aQ?")
    right = Choice(vec(g), f"Right: ∂Q/∂aᵢ = kᵢ(a*ᵢ − aᵢ), so ∇aQ = {fmt(g)}; it points from a "
                   "towards a*, steeper along the stiffer axis.", value=g)
    wrong = [
        _mistake("Sign flipped", vec([-x for x in g]),
                 f"kᵢ(aᵢ − a*ᵢ) is the gradient of the shortfall ½Σkᵢ(aᵢ − a*ᵢ)²; Q is c minus it, "
                 f"so ∇aQ = {fmt(g)} points towards a*."),
        _mistake("Curvature left out", vec([t - a for a, t in zip(action, target, strict=True)]),
                 f"a* − a is the direction to the peak, but each axis is scaled by its kᵢ: {fmt(g)}."),
        _mistake("The ½ kept", vec([0.5 * x for x in g]),
                 f"the derivative of ½kᵢ(aᵢ − a*ᵢ)² is kᵢ(aᵢ − a*ᵢ): the ½ cancels the square's 2, "
                 f"so ∇aQ = {fmt(g)}."),
        _mistake("The square's 2 kept", vec([2 * x for x in g]),
                 f"2kᵢ(a*ᵢ − aᵢ) drops the ½ in front of the square; that ½ cancels the square's "
                 f"2: ∇aQ = {fmt(g)}."),
        _mistake("Curvatures swapped", vec([k[1] * (target[0] - action[0]), k[0] * (target[1] - action[1])]),
                 f"each axis is scaled by its own curvature, k₁ = {fmt(k[0])} on the first and "
                 f"k₂ = {fmt(k[1])} on the second: ∇aQ = {fmt(g)}."),
    ]
    return _question(rng, "critic-gradient", prompt, right, wrong,
                     {"action": action, "target": target, "curvature": k}, d)


def _smoothed_action(rng: random.Random) -> Drawn | None:
    from calculators.targets import td3_target

    mu = rng.choice(_grid(-0.9, 0.9, 0.1))
    sigma = rng.choice([0.1, 0.2, 0.3])
    c = rng.choice([0.2, 0.3, 0.5])
    z = rng.choice([-2.5, -2, -1.5, -1, -0.5, 0.5, 1, 1.5, 2, 2.5])
    d = td3_target(0.0, 0.99, 1.0, 1.0, mu_next=mu, noise=sigma, noise_clip=c, z=z)
    # sums like −0.3 + 0.3 leave float dust (5.6e−17); the shown values are rounded to 12 places
    a, raw, clipped = (round(d.value(k), 12) + 0.0 for k in ("target_action", "noise",
                                                              "clipped_noise"))
    prompt = (f"TD3's target policy smoothing with σ = {fmt(sigma)}, noise clip c = {fmt(c)} and "
              f"actions in [−1, 1]: the target actor says μ′(s′) = {fmt(mu)} and the normal draw is "
              f"z = {fmt(z)}. Which action ã goes into the target critics?")
    right = Choice(f"ã = {fmt(a)}", f"Right: ε = σz = {fmt(raw)}, clipped to {fmt(clipped)}; "
                   f"{_line(d, 'target_action')}.", value=a)
    wrong = [
        _mistake("Noise not clipped", f"ã = {fmt(round(min(max(mu + raw, -1.0), 1.0), 12))}",
                 f"the noise is clipped to ±c = ±{fmt(c)} first, so the target stays near μ′: "
                 f"ã = {fmt(a)}."),
        _mistake("σ and c swapped",
                 f"ã = {fmt(round(min(max(mu + min(max(c * z, -sigma), sigma), -1.0), 1.0), 12) + 0.0)}",
                 f"σ = {fmt(sigma)} scales the draw and c = {fmt(c)} bounds the result, not the "
                 f"other way round: clip({fmt(sigma)} × {fmtp(z)}, −{fmt(c)}, {fmt(c)}) = "
                 f"{fmt(clipped)}, so ã = {fmt(a)}."),
        _mistake("Noise left out", f"ã = {fmt(mu)}",
                 f"μ′(s′) alone is DDPG's target action; TD3 adds clipped noise: ã = {fmt(a)}."),
        _mistake("z taken as the noise",
                 f"ã = {fmt(round(min(max(mu + min(max(z, -c), c), -1.0), 1.0), 12) + 0.0)}",
                 f"z is a standard normal draw; the noise is σz = {fmt(raw)}: ã = {fmt(a)}."),
        _mistake("Clip read in units of σ",
                 f"ã = {fmt(round(min(max(mu + sigma * min(max(z, -c), c), -1.0), 1.0), 12) + 0.0)}",
                 f"c = {fmt(c)} bounds the noise σz itself, not the draw z: clip({fmt(raw)}, "
                 f"−{fmt(c)}, {fmt(c)}) = {fmt(clipped)}, so ã = {fmt(a)}."),
        _mistake("Variance, not standard deviation",
                 f"ã = {fmt(round(min(max(mu + min(max(sigma ** 2 * z, -c), c), -1.0), 1.0), 12) + 0.0)}",
                 f"σ = {fmt(sigma)} is the noise's standard deviation, so the noise is σz = "
                 f"{fmt(raw)}, not σ²z: ã = {fmt(a)}."),
    ]
    # the prompt says actions lie in [−1, 1]: an option outside rules itself out
    return _question(rng, "smoothed-action", prompt, right, wrong,
                     {"mu_next": mu, "noise": sigma, "noise_clip": c, "z": z}, d,
                     sane=lambda v: -1 <= v <= 1)


# --- chapter 7: SAC ------------------------------------------------------------------------------

def _entropy_bonus(rng: random.Random) -> Drawn | None:
    from calculators.information import entropy

    first = rng.choice(_grid(0.2, 0.8, 0.05))
    second = rng.choice([x for x in _grid(0.05, 0.75, 0.05) if x < 1 - first - 1e-9])
    p = (first, second, round(1 - first - second, 10))
    alpha = rng.choice([0.05, 0.1, 0.2, 0.5, 1.0])
    if sorted(p) in ([0.05, 0.05, 0.9], [0.33, 0.33, 0.34]):
        return None
    d = entropy(list(p), alpha=alpha)
    bits = entropy(list(p), alpha=alpha, bits=True)
    h, bonus = d.value("entropy"), d.value("bonus")
    unweighted = -alpha * math.fsum(math.log(x) for x in p)
    top = max(p)
    prompt = (f"A policy over three actions p = {fmt(p)} and SAC's temperature α = {fmt(alpha)}. "
              "What entropy bonus α·H does it earn per step (H in nats)?")
    right = Choice(f"αH = {fmt(bonus)}", f"Right: H = −Σ pᵢ ln pᵢ = {fmt(h)} nats, so "
                   f"{_line(d, 'bonus')}.", value=bonus)
    wrong = [
        _mistake("Bits, not nats", f"αH = {fmt(bits.value('bonus'))}",
                 f"log₂ gives H = {fmt(bits.value('entropy'))} bits; SAC's H uses ln: "
                 f"{fmt(h)} nats, αH = {fmt(bonus)}."),
        _mistake("α left out", f"αH = {fmt(h)}", f"{fmt(h)} is H itself; the bonus is α·H = {fmt(bonus)}."),
        _mistake("Logs not weighted by p", f"αH = {fmt(unweighted)}",
                 f"−Σ ln pᵢ counts every action equally; entropy weights each −ln pᵢ by pᵢ: "
                 f"αH = {fmt(bonus)}."),
        _mistake("log₁₀, not ln", f"αH = {fmt(bonus / math.log(10))}",
                 f"a calculator's log key is base 10 and gives H = {fmt(h / math.log(10))}; SAC's "
                 f"H uses ln: {fmt(h)} nats, αH = {fmt(bonus)}."),
        _mistake("Averaged over the actions", f"αH = {fmt(bonus / len(p))}",
                 f"the weights pᵢ already make H an average, E[−ln p]; dividing the sum by "
                 f"{len(p)} again gives {fmt(h / len(p))}: αH = {fmt(bonus)}."),
        _mistake("One action's term only", f"αH = {fmt(-alpha * top * math.log(top))}",
                 f"−p ln p for the likeliest action, p = {fmt(top)}, is one term of H; entropy sums "
                 f"them over all three actions: H = {fmt(h)}, αH = {fmt(bonus)}."),
        _mistake("Divided by α", f"αH = {fmt(h / alpha)}",
                 f"α divides Q inside the soft policy π ∝ exp(Q/α), but the bonus is α times H: "
                 f"{fmt(alpha)} × {fmt(h)} = {fmt(bonus)}."),
    ]
    return _question(rng, "entropy-bonus", prompt, right, wrong, {"p": p, "alpha": alpha}, d)


def _sac_target(rng: random.Random) -> Drawn | None:
    from calculators.targets import sac_target

    r = rng.choice([-1, 0, 0.5, 1, 2])
    gamma = rng.choice([0.9, 0.95, 0.99])
    q1, q2 = rng.sample([4, 5, 6, 8, 9, 10, 12], 2)
    alpha = rng.choice([0.05, 0.1, 0.2, 0.5])
    logp = rng.choice([-2.5, -2, -1.5, -1, -0.5, 0.5, 1, 1.5, 2])
    if (r, gamma, q1, q2, alpha, logp) == (1, 0.99, 12, 10, 0.2, -1.5):  # chapter 7's example
        return None
    d = sac_target(r, gamma, q1, q2, alpha, logp)
    y, low, high = d.value("target"), min(q1, q2), max(q1, q2)
    prompt = (f"SAC's soft target for r = {fmt(r)}, γ = {fmt(gamma)}, target critics Q1′ = {fmt(q1)} "
              f"and Q2′ = {fmt(q2)} at a fresh a′ ~ π(·|s′) with log π(a′|s′) = {fmt(logp)}, and "
              f"α = {fmt(alpha)}. What is y?")
    right = Choice(f"y = {fmt(y)}", f"Right: the soft value is min Q′ − α log π = {fmt(low)} − "
                   f"{fmt(alpha)} × {fmtp(logp)} = {fmt(d.value('soft_value'))}; "
                   f"{_line(d, 'target')}.", value=y)
    wrong = [
        _mistake("Entropy term's sign", f"y = {fmt(r + gamma * (low + alpha * logp))}",
                 f"the bonus is −α log π: an unlikely a′ (low log π) raises the target; y = {fmt(y)}."),
        _mistake("No entropy term", f"y = {fmt(r + gamma * low)}",
                 f"that is TD3's target; SAC's soft value adds −α log π(a′|s′): y = {fmt(y)}."),
        _mistake("Max, not min", f"y = {fmt(r + gamma * (high - alpha * logp))}",
                 f"SAC, like TD3, takes the smaller critic: y = {fmt(y)}."),
        _mistake("Reward left out", f"y = {fmt(gamma * d.value('soft_value'))}",
                 f"γ·V(s′) = {fmt(gamma * d.value('soft_value'))} is the next state's discounted "
                 f"soft value; the target adds the reward r = {fmt(r)}: y = {fmt(y)}."),
        _mistake("γ left out", f"y = {fmt(r + d.value('soft_value'))}",
                 f"the soft value of s′, {fmt(d.value('soft_value'))}, is discounted by "
                 f"γ = {fmt(gamma)}: y = {fmt(y)}."),
        _mistake("Bonus not discounted", f"y = {fmt(r + gamma * low - alpha * logp)}",
                 f"−α log π(a′|s′) is the entropy bonus of the next step, part of s′'s soft value, "
                 f"so γ discounts it with min Q′: y = {fmt(y)}."),
        _mistake("Reward discounted", f"y = {fmt(gamma * (r + d.value('soft_value')))}",
                 f"r is earned on this step, so it is not discounted; only s′'s soft value is: "
                 f"y = {fmt(y)}."),
    ]
    return _question(rng, "sac-target", prompt, right, wrong,
                     {"r": r, "gamma": gamma, "q1": q1, "q2": q2, "alpha": alpha, "logp": logp}, d)


def _alpha_step(rng: random.Random) -> Drawn | None:
    from calculators.temperature import alpha_step

    alpha = rng.choice([0.05, 0.1, 0.2, 0.5, 1.0])
    dim = rng.choice([1, 2, 3, 6])
    # log π on either side of dim(A) (H below or above its target), so α rises as often as it
    # falls: otherwise the answer is always the option just above the overshooting slips
    logp = dim + rng.choice([-4, -3, -2, -1, -0.5, 0.5, 1, 2, 3])
    lr = rng.choice([0.05, 0.1, 0.2])
    d = alpha_step(alpha, logp, dim, lr=lr)
    new, grad = d.value("new_alpha"), d.value("grad")
    if new == alpha:
        return None

    def moved(x: float) -> str:
        if x == alpha:
            return f"α stays at {fmt(x)}"
        return f"α {'rises' if x > alpha else 'falls'} to {fmt(x)}"

    flipped = alpha * math.exp(lr * grad)
    plus_dim = alpha * math.exp(-lr * -(logp + dim))
    on_alpha = alpha - lr * grad
    no_lr = alpha * math.exp(-grad)
    plus_logp = alpha * math.exp(-lr * (logp + dim))
    per_dim = alpha * math.exp(-lr * grad / dim)
    prompt = (f"SAC learns α by descending L = −log α·(log π(a|s) + H̄) in log α, with the target "
              f"entropy H̄ = −dim(A). The action has {dim} dimension{'s' if dim > 1 else ''}, a "
              f"sampled action has log π = {fmt(logp)}, α = {fmt(alpha)} and the step size on log α "
              f"is η = {fmt(lr)}. Where is α after one step?")
    right = Choice(moved(new), f"Right: H ≈ −log π = {fmt(-logp + 0.0)} against H̄ = {fmt(-dim)}; "
                   f"∂L/∂log α = −(log π + H̄) = {fmt(grad)}, log α ← ln {fmt(alpha)} − "
                   f"{fmt(lr)} × {fmtp(grad)}, so α = {fmt(new)}.", value=new)
    wrong = [
        _mistake("Gradient ascended", moved(flipped),
                 f"descending L moves log α against its gradient {fmt(grad)}: α = {fmt(new)}."),
        _mistake("Target entropy +dim", moved(plus_dim),
                 f"the usual target is H̄ = −dim(A) = {fmt(-dim)}, not +{dim}: α = {fmt(new)}."),
        _mistake("Step on α, not log α", moved(on_alpha),
                 f"SAC steps log α, so α = exp(log α) stays positive: α = {fmt(new)}."),
        _mistake("Entropy taken as +log π", moved(plus_logp),
                 f"the entropy estimate is H ≈ −log π = {fmt(-logp + 0.0)}, not {fmt(logp)}: the "
                 f"gradient is H − H̄ = {fmt(grad)}, and α = {fmt(new)}."),
        _mistake("Step size left out", moved(no_lr),
                 f"log α moves by η = {fmt(lr)} times its gradient {fmt(grad)}, not by the whole "
                 f"gradient: α = {fmt(new)}."),
        _mistake("Averaged over the action's dimensions", moved(per_dim),
                 f"log π(a|s) and H̄ = −dim(A) already cover the whole action; the gradient "
                 f"−(log π + H̄) = {fmt(grad)} is not divided by dim(A) = {dim}: α = {fmt(new)}."),
    ]
    # α = exp(log α) is positive: an α at or below 0 rules itself out
    return _question(rng, "alpha-step", prompt, right, wrong,
                     {"alpha": alpha, "logp": logp, "dim": dim, "lr": lr}, d, sane=lambda v: v > 0)


def _squash_logp(rng: random.Random) -> Drawn | None:
    from calculators.temperature import squash

    mu = rng.choice([-1, -0.5, 0, 0.5, 1])
    sigma = rng.choice([0.5, 0.8, 1, 1.5])
    u = rng.choice([x for x in _grid(-2.5, 2.5, 0.5) if x != 0])
    d = squash(u, mu, sigma)
    log_pi, log_n, corr = d.value("log_pi"), d.value("log_gaussian"), d.value("log_jacobian")
    prompt = (f"SAC samples u ~ N(μ = {fmt(mu)}, σ = {fmt(sigma)}) and acts a = tanh(u). For "
              f"u = {fmt(u)}, log N(u; μ, σ²) = {fmt(log_n)}. What is log π(a), the log-probability "
              "SAC's losses use?")
    right = Choice(f"log π(a) = {fmt(log_pi)}", f"Right: ln(1 − tanh²u) = {fmt(corr)}, and "
                   f"{_line(d, 'log_pi')}.", value=log_pi)
    wrong = [
        _mistake("Correction forgotten", f"log π(a) = {fmt(log_n)}",
                 f"log N(u) is the density of u; tanh squeezes it, so log π(a) subtracts "
                 f"ln(1 − tanh²u) = {fmt(corr)}: {fmt(log_pi)}."),
        _mistake("Correction's sign", f"log π(a) = {fmt(log_n + corr)}",
                 f"1 − tanh²u < 1, so the density of a is higher than that of u: log π(a) = "
                 f"{fmt(log_pi)}."),
        _mistake("Squashed the log-density", f"log π(a) = {fmt(math.tanh(log_n))}",
                 f"tanh acts on the sample, not on its log-density: {fmt(log_pi)}."),
        _mistake("tanh not squared", f"log π(a) = {fmt(log_n - math.log(1 - math.tanh(u)))}",
                 f"the slope of tanh is 1 − tanh²u, not 1 − tanh u: log π(a) = log N(u) − "
                 f"ln(1 − tanh²u) = {fmt(log_pi)}."),
        _mistake("The entropy estimate, −log π", f"log π(a) = {fmt(-log_pi + 0.0)}",
                 f"−log π(a) = {fmt(-log_pi + 0.0)} is the one-sample entropy estimate SAC's bonus "
                 f"uses; log π(a) itself is {fmt(log_pi)}."),
        _mistake("Divided in log space", f"log π(a) = {fmt(log_n / (1 - math.tanh(u) ** 2))}",
                 f"the density is divided by the slope, π(a) = N(u) / (1 − tanh²u); in logs that "
                 f"division is a subtraction: {fmt(log_n)} − ({fmt(corr)}) = {fmt(log_pi)}."),
        _mistake("tanh² u read as tanh(u²)", f"log π(a) = {fmt(log_n - math.log(1 - math.tanh(u * u)))}",
                 f"tanh² u is (tanh u)², here {fmt(math.tanh(u) ** 2)}, not tanh({fmt(u * u)}): "
                 f"log π(a) = log N(u) − ln(1 − tanh² u) = {fmt(log_pi)}."),
        _mistake("The density, not its log", f"log π(a) = {fmt(math.exp(log_pi))}",
                 f"π(a) = exp(log π(a)) = {fmt(math.exp(log_pi))} is the density itself; SAC's losses "
                 f"use its log, {fmt(log_pi)}."),
    ]
    return _question(rng, "squash-logp", prompt, right, wrong, {"u": u, "mu": mu, "sigma": sigma}, d)


# --- chapter 8: the map and the robot ------------------------------------------------------------

_CELLS = [("on", "stochastic"), ("on", "deterministic"), ("off", "stochastic"),
          ("off", "deterministic")]


def _map_cell(rng: random.Random) -> Drawn | None:
    from calculators.scenes import placement

    # a filled cell first, then one of its algorithms: each cell is as likely to be the answer
    cell_of = {"on": ["REINFORCE", "A2C", "NPG", "TRPO", "PPO"], "off-s": ["SAC"],
               "off-d": ["DDPG", "TD3"]}
    name = rng.choice(cell_of[rng.choice(sorted(cell_of))])
    d = placement(name)
    data, policy = d.value("data").removesuffix("-policy"), d.value("policy")

    def cell(x: str, y: str) -> str:
        return f"{x}-policy and {y}"

    flip_data = "off" if data == "on" else "on"
    flip_policy = "deterministic" if policy == "stochastic" else "stochastic"
    prompt = f"Where does {name} sit on the 2x2 map?"
    right = Choice(cell(data, policy), f"Right: {d.meaning}", value=(data, policy))
    wrong = [
        _mistake("Data axis swapped", cell(flip_data, policy),
                 f"{name} is {data}-policy: {d.value('why')}."),
        _mistake("Policy axis swapped", cell(data, flip_policy),
                 f"{name}'s policy is {policy}: {d.value('why')}."),
        _mistake("Both axes swapped", cell(flip_data, flip_policy),
                 f"{name} is {data}-policy and {policy}: {d.value('why')}."),
    ]
    return _question(rng, "map-cell", prompt, right, wrong, {"algorithm": name}, d)


def _robot_hours(rng: random.Random) -> Drawn | None:
    from calculators.budget import robot_time

    n_ppo = rng.choice([500_000, 1_000_000, 2_000_000])
    n_sac = rng.choice([50_000, 100_000, 200_000, 300_000, 400_000])
    seconds = rng.choice([0.02, 0.05, 0.1, 0.2])
    ppo, sac = robot_time(n_ppo, seconds), robot_time(n_sac, seconds)
    saved = ppo.value("hours") - sac.value("hours")
    prompt = (f"On a real robot every env step takes {fmt(seconds)} s. PPO would need "
              f"{n_ppo:,} steps, SAC {n_sac:,}. How many hours of robot time does choosing SAC save?")
    right = Choice(f"{fmt(saved)} h", f"Right: PPO takes {fmt(ppo.value('seconds'))} s = "
                   f"{fmt(ppo.value('hours'))} h, SAC {fmt(sac.value('seconds'))} s = "
                   f"{fmt(sac.value('hours'))} h; the difference is {fmt(saved)} h.", value=saved)
    wrong = [
        _mistake("Minutes, not hours", f"{fmt(saved * 60)} h",
                 f"seconds / 60 gives minutes; / 3600 gives hours: {fmt(saved)} h."),
        _mistake("SAC's time alone", f"{fmt(sac.value('hours'))} h",
                 f"that is what SAC costs; the saving is PPO's {fmt(ppo.value('hours'))} h minus "
                 f"it: {fmt(saved)} h."),
        _mistake("Seconds per step left out", f"{fmt((n_ppo - n_sac) / 3600)} h",
                 f"{n_ppo - n_sac:,} steps at {fmt(seconds)} s each: {fmt(saved)} h."),
        _mistake("Days, not hours", f"{fmt(saved / 24)} h",
                 f"dividing by 24 more turns hours into days; the saving is {fmt(saved)} h."),
        _mistake("A share, not hours", f"{fmt(1 - n_sac / n_ppo)} h",
                 f"1 − {n_sac:,}/{n_ppo:,} = {fmt(1 - n_sac / n_ppo)} is the share of PPO's robot "
                 f"time that SAC saves; in hours that share of {fmt(ppo.value('hours'))} h is "
                 f"{fmt(saved)} h."),
        _mistake("PPO's time alone", f"{fmt(ppo.value('hours'))} h",
                 f"that is what PPO costs; SAC still needs {fmt(sac.value('hours'))} h of it, so "
                 f"the saving is {fmt(saved)} h."),
    ]
    return _question(rng, "robot-hours", prompt, right, wrong,
                     {"steps_ppo": n_ppo, "steps_sac": n_sac, "seconds_per_step": seconds}, ppo)


# --- chapter 9: the two misconceptions, in numbers -----------------------------------------------

def _batch(rng: random.Random, lo: float = 0.5, hi: float = 1.6,
           sizes: Sequence[int] = (4, 5)) -> list[float]:
    return [rng.choice(_grid(lo, hi, 0.05)) for _ in range(rng.choice(sizes))]


def _clip_fraction(rng: random.Random) -> Drawn | None:
    from calculators.policy import ratio_batch

    eps = rng.choice(_EPS)
    # ratios near 1 as often as far from it, so the answer is a small share as often as a large one
    rs = _batch(rng, *rng.choice([(0.5, 1.6), (0.7, 1.35)]), sizes=(5, 6))
    d = ratio_batch(rs, eps)
    frac, n = d.value("clip_fraction"), len(rs)
    above = sum(r > 1 + eps + 1e-9 for r in rs) / n
    below = sum(r < 1 - eps - 1e-9 for r in rs) / n
    inside = 1 - frac
    with_edges = sum(abs(r - 1) > eps - 1e-9 for r in rs) / n
    moved = sum(abs(r - 1) > 1e-9 for r in rs) / n
    narrow = sum(abs(r - 1) > eps / 2 + 1e-9 for r in rs) / n
    by_log = sum(abs(math.log(r)) > eps + 1e-9 for r in rs) / n
    prompt = (f"After an update's epochs, PPO (ε = {fmt(eps)}) measures a minibatch's ratios: "
              f"r = {fmt(tuple(rs))}. What share of them lies outside the band [1−ε, 1+ε], the "
              "clip fraction it logs?")
    outside = [fmt(r) for r in rs if abs(r - 1) > eps + 1e-9]
    right = Choice(f"{fmt(frac)}", f"Right: outside [{fmt(1 - eps)}, {fmt(1 + eps)}] are "
                   f"{', '.join(outside) or 'none'}: {len(outside)} of {n}. The clip gave them no "
                   "slope, yet there they are: it is no hard limit.", value=frac)
    wrong = [
        _mistake("Only above the band", fmt(above), f"ratios below 1−ε = {fmt(1 - eps)} are "
                 f"outside too: {fmt(frac)}."),
        _mistake("Only below the band", fmt(below), f"ratios above 1+ε = {fmt(1 + eps)} are "
                 f"outside too: {fmt(frac)}."),
        _mistake("Counted the inside", fmt(inside), f"that is the share inside the band; outside "
                 f"is {fmt(frac)}."),
        _mistake("A count, not a share", fmt(len(outside)),
                 f"{len(outside)} of the {n} ratios lie outside; the clip fraction is their share: "
                 f"{len(outside)} / {n} = {fmt(frac)}."),
        _mistake("Edges counted as outside", fmt(with_edges),
                 f"a ratio exactly at 1 − ε = {fmt(1 - eps)} or 1 + ε = {fmt(1 + eps)} is still in "
                 f"the band and keeps its slope: {fmt(frac)}."),
        _mistake("ε taken as the band's width", fmt(narrow),
                 f"ε is the band's half-width: it runs from 1 − ε = {fmt(1 - eps)} to 1 + ε = "
                 f"{fmt(1 + eps)}, not from {fmt(1 - eps / 2)} to {fmt(1 + eps / 2)}: {fmt(frac)}."),
        _mistake("ln r compared with ε", fmt(by_log),
                 f"the band bounds r itself, 1 − ε ≤ r ≤ 1 + ε, not the log-ratio: |ln r| > ε "
                 f"misses ratios just above 1 + ε and catches some just inside 1 − ε: {fmt(frac)}."),
        _mistake("Every ratio that moved", fmt(moved),
                 f"a ratio ≠ 1 shows the policy changed, but only those beyond ε from 1 are outside "
                 f"the band: {fmt(frac)}."),
    ]
    if frac == 0:
        return None
    # a share lies in [0, 1]: a count of 2 or 3 rules itself out
    return _question(rng, "clip-fraction", prompt, right, wrong, {"r": tuple(rs), "eps": eps}, d,
                     sane=lambda v: 0 <= v <= 1)


def _approx_kl(rng: random.Random) -> Drawn | None:
    from calculators.policy import ratio_batch

    rs = _batch(rng)
    if all(abs(r - 1) < 1e-9 for r in rs):
        return None
    kl = ratio_batch(rs, 0.2, 0.01).value("approx_kl")  # the estimate does not depend on the target
    # a target below the estimate as often as above it, so "stop?" is no giveaway
    targets = (0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.5)
    below = [t for t in targets if t < kl * 0.9]
    above = [t for t in targets if t > kl * 1.1]
    target = rng.choice(below if below and (not above or rng.random() < 0.5) else above)
    d = ratio_batch(rs, 0.2, target)
    kl, n = d.value("approx_kl"), len(rs)
    stop = d.value("stop")
    mean_r1 = math.fsum(r - 1 for r in rs) / n
    plus = math.fsum((r - 1) + math.log(r) for r in rs) / n
    minus_log = -math.fsum(math.log(r) for r in rs) / n
    mean_r = math.fsum(rs) / n
    on_mean = (mean_r - 1) - math.log(mean_r)
    distance = math.fsum(abs(r - 1) for r in rs) / n
    log10 = math.fsum((r - 1) - math.log10(r) for r in rs) / n
    log2 = math.fsum((r - 1) - math.log2(r) for r in rs) / n
    prompt = (f"PPO's early stop watches the estimate KL ≈ mean((r − 1) − ln r) over a minibatch. "
              f"The ratios are r = {fmt(tuple(rs))} and target_kl = {fmt(target)}. What is the "
              "estimate, and do the epochs stop?")

    def said(x: float) -> str:
        return f"KL ≈ {fmt(x)}; stop? {'yes' if x > target else 'no'}"

    right = Choice(said(kl), f"Right: {_line(d, 'approx_kl')}; "
                   f"{'above' if stop else 'not above'} target_kl = {fmt(target)}.", value=kl)
    wrong = [
        _mistake("ln r left out", said(mean_r1),
                 f"mean(r − 1) alone can be near 0 even when the policy moved; each term "
                 f"(r − 1) − ln r is ≥ 0: {fmt(kl)}."),
        _mistake("Sum, not mean", said(kl * n), f"the estimate averages the {n} samples: {fmt(kl)}."),
        _mistake("Sign of ln r flipped", said(plus),
                 f"(r − 1) + ln r is no divergence (it goes negative); the estimate subtracts "
                 f"ln r: {fmt(kl)}."),
        _mistake("(r − 1) left out", said(minus_log),
                 f"mean(−ln r) alone is another estimate, but its terms can be negative; adding "
                 f"(r − 1), whose mean under πold is 0, makes every term ≥ 0: {fmt(kl)}."),
        _mistake("The formula on the mean ratio", said(on_mean),
                 f"(r̄ − 1) − ln r̄ with r̄ = {fmt(mean_r)} the mean ratio is not the mean of the "
                 f"terms: ratios above and below 1 cancel in r̄, not in the KL: {fmt(kl)}."),
        _mistake("Mean distance from 1", said(distance),
                 f"mean |r − 1| = {fmt(distance)} says how far the ratios moved, but it is no KL "
                 f"estimate: mean((r − 1) − ln r) = {fmt(kl)}."),
        _mistake("log₁₀ r, not ln r", said(log10),
                 f"the estimate uses the natural log: mean((r − 1) − ln r) = {fmt(kl)}."),
        _mistake("A ½ in front", said(kl / 2),
                 f"the ½ belongs to the quadratic estimate ½ΔᵀFΔ of Chapter 2; this estimate has "
                 f"none: mean((r − 1) − ln r) = {fmt(kl)}."),
        _mistake("log₂ r, not ln r", said(log2),
                 f"log₂ would give bits; the estimate is in nats, with ln: mean((r − 1) − ln r) = "
                 f"{fmt(kl)}."),
    ]
    # a KL is never negative, and this estimate of it is ≥ 0 term by term
    return _question(rng, "approx-kl", prompt, right, wrong,
                     {"r": tuple(rs), "eps": 0.2, "target_kl": target}, d, sane=lambda v: v >= 0)


TEMPLATES: dict[str, Template] = {t.name: t for t in (
    Template("step-promise", 0, "what a gradient step promises", _step_promise),
    Template("safe-step", 0, "the largest step that still gains", _safe_step),
    Template("wall-clock", 1, "samples against seconds", _wall_clock),
    Template("replay-reuse", 1, "how often replay uses a sample", _replay_reuse),
    Template("npg-step-size", 2, "TRPO's step size β", _npg_step_size),
    Template("vanilla-kl", 2, "the KL of a vanilla step", _vanilla_kl),
    Template("kl-old-new", 3, "the KL TRPO caps", _kl_old_new),
    Template("importance-weight", 3, "an importance weight", _importance_weight),
    Template("clip-loss", 4, "LCLIP for one sample", _clip_loss),
    Template("gae-advantage", 4, "GAE's advantage", _gae_advantage),
    Template("ppo-total", 4, "PPO's whole loss", _ppo_total),
    Template("bad-action-loss", 5, "the clip for a bad action", _bad_action_loss),
    Template("loss-and-slope", 5, "L and its slope", _loss_and_slope),
    Template("td3-target", 6, "TD3's target", _td3_target),
    Template("critic-gradient", 6, "the critic's action gradient", _critic_gradient),
    Template("smoothed-action", 6, "target policy smoothing", _smoothed_action),
    Template("entropy-bonus", 7, "the entropy bonus", _entropy_bonus),
    Template("sac-target", 7, "SAC's soft target", _sac_target),
    Template("alpha-step", 7, "α's own step", _alpha_step),
    Template("squash-logp", 7, "the tanh correction", _squash_logp),
    Template("map-cell", 8, "an algorithm's cell", _map_cell),
    Template("robot-hours", 8, "robot hours saved", _robot_hours),
    Template("clip-fraction", 9, "the clip fraction", _clip_fraction),
    Template("approx-kl", 9, "the KL early stop", _approx_kl),
)}


def generator(template: str, seed: int, attempt: int, salt: str = "") -> random.Random:
    """The generator of one attempt: seeded by text, so it is the same in every process."""
    return random.Random(f"rl-tutor/{template}/{salt}/{seed}/{attempt}")


def draw(template: str, seed: int, attempt: int = 0, salt: str = "") -> Drawn:
    """The question ``template`` makes on this attempt (KeyError for an unknown template)."""
    t = TEMPLATES[template]
    rng = generator(template, seed, attempt, salt)
    for _ in range(MAX_TRIES):
        drawn = t.make(rng)
        if drawn is not None:
            return drawn
    raise RuntimeError(f"template {template!r} found no fair question in {MAX_TRIES} draws")
