"""Issue 14 on the calculators: finite where the math is finite, one line naming the input where a
result overflows a float, the right numbers at the extremes, and a display with significant digits.

References are computed here, independently: closed forms, mpmath at 30 digits, or a brute-force
float integral where mpmath is missing; never a number typed in from the program's own output.
"""

import io
import json
import math
from decimal import Decimal, localcontext

import pytest
from typer.testing import CliRunner

import calculators as calc
from calculators.derivation import fmt
from calculators.registry import CALCULATORS, FLAG, GAUSSIANS
from tutor.cli.main import app

runner = CliRunner()


def cli(*args):
    return runner.invoke(app, ["calc", *args])


def refused(args, option, words=""):
    """`tutor calc ARGS` is one line naming --option, exit 2, in text and in JSON."""
    result = cli(*args)
    assert result.exit_code == 2 and result.stdout == "", result.output
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(f"tutor: error: {option}: ") and words in line, line
    as_json = cli(*args, "--json")
    assert as_json.exit_code == 2
    assert json.loads(as_json.stderr)["error"]["option"] == option
    return line


def worked(args):
    """`tutor calc ARGS --json` as data, after checking it exits 0 with no nan anywhere."""
    result = cli(*args, "--json")
    assert result.exit_code == 0, result.output
    plain = cli(*args, "--plain")
    assert plain.exit_code == 0 and "nan" not in plain.stdout
    return json.loads(result.stdout)


def value(data, key):
    return next(s["value"] for s in data["steps"] if s["key"] == key)


# --- the examples of the issue, before: a traceback or nan; after: a value or one line ------------

def test_gaussian_kl_with_a_spread_of_1e200_overflows_as_one_line():
    # KL(N(0,1) ‖ N(0,1e−200)) = ln 1e−200 + 1/(2·1e−400) − ½ ≈ 5e399: beyond any float
    refused(["kl", "--gaussian", "0,1", "0,1e-200"], "--gaussian", "overflows the float range")
    refused(["kl", "--gaussian", "0,1e200", "0,1"], "--gaussian", "overflows the float range")


def test_gaussian_kl_stays_finite_where_it_fits():
    # σ's 1e150 apart: KL(N(0,1e−150) ‖ N(0,1)) = ln 1e150 + ½·1e−300 − ½, the reverse ≈ ½·1e300
    d = calc.kl_gaussian([0.0], [1e-150], [0.0], [1.0])
    assert d.value() == pytest.approx(150 * math.log(10) - 0.5, rel=1e-12)
    assert d.value("kl_qp") == pytest.approx(0.5e300, rel=1e-12)
    # nearly equal spreads: ½(r² − 1) − ln r ≈ (ln r)² does not cancel to 0 or go negative
    eps = 1e-9
    near = calc.kl_gaussian([0.0], [1.0 + eps], [0.0], [1.0])
    log_r = math.log1p(eps)
    assert near.value() == pytest.approx((math.expm1(2 * log_r) - 2 * log_r) / 2, rel=1e-6)
    assert near.value() == pytest.approx(log_r ** 2, rel=1e-6)


@pytest.mark.parametrize("sigma", [1e-200, 1e200, 5e-324, 1e308])
def test_gaussian_entropy_at_extreme_spreads(sigma):
    data = worked(["entropy", "--gaussian", repr(sigma)])
    # ½ ln(2πe σ²) = ½ ln(2πe) + ln σ, exactly
    assert data["result"]["value"] == pytest.approx(0.5 * math.log(2 * math.pi * math.e)
                                                    + math.log(sigma), rel=1e-12)
    squashed = value(data, "squashed_entropy")
    assert isinstance(squashed, float) and math.isfinite(squashed)
    if sigma < 1:  # u ≈ 0 always, where ln(1 − tanh²u) = 0
        assert squashed == pytest.approx(data["result"]["value"], rel=1e-12)
    else:  # E ln(1 − tanh²u) → 2 ln 2 − 2 E|u| with E|u| = σ√(2/π)
        expected = data["result"]["value"] + 2 * math.log(2) - sigma * (2 * math.sqrt(2 / math.pi))
        assert squashed == pytest.approx(expected, rel=1e-12)


def test_npg_with_a_fisher_of_1e308_works_the_whole_derivation():
    d = calc.npg([[1e308]], [10.0])
    assert d.value() == pytest.approx([1e-307], rel=1e-12)
    # gᵀFg = 1e310 overflows on the way, but ½α²gᵀFg = 5e307 fits
    assert d.value("vanilla_kl") == pytest.approx(0.5 * 0.01 * 100 * 1e308, rel=1e-12)
    assert "1e310" in d.step("vanilla_kl").substituted
    assert d.value("trpo_kl") == pytest.approx(0.01, rel=1e-12)
    # F = f, g: β = √(2δf)/g, gains √(2δ/f)·|g| for both (a 1×1 F is never lopsided)
    assert d.value("max_step") == pytest.approx(math.sqrt(2 * 0.01 * 1e308) / 10, rel=1e-12)
    assert d.value("gain_natural") == pytest.approx(d.value("gain_vanilla"), rel=1e-12)
    worked(["npg", "--fisher", "1e308", "--grad", "10"])


def test_npg_with_a_gradient_of_1e200_overflows_as_one_line():
    # ½α²gᵀFg = ½·0.01·1e400
    refused(["npg", "--fisher", "1", "--grad", "1e200"], "--grad", "overflows the float range")


def test_action_gradient_overflows_as_one_line():
    refused(["action-grad", "--action", "1e200", "--target", "0", "--curvature", "1"], "--action",
            "overflows the float range")
    # Q(a) = −½·1e308 fits, but the actor's step lands at 1e307, where Q is −½·1e308·1e614
    refused(["action-grad", "--action", "0", "--target", "1", "--curvature", "1e308"],
            "--curvature", "overflows the float range")


def test_a_softmax_at_temperature_1e_308_is_the_argmax_not_nan():
    data = worked(["entropy", "--logits", "1,2", "--temperature", "1e-308"])
    assert value(data, "p_probs") == [0.0, 1.0]
    assert data["result"]["value"] == 0.0


# --- numbers that were wrong ----------------------------------------------------------------------

def _kl_reference(logits_p, logits_q, temperature=1.0):
    """KL(softmax(zp/T) ‖ softmax(zq/T)) worked in 50-digit decimals, exponentials and all."""
    with localcontext() as ctx:
        ctx.prec = 50
        zp = [Decimal(z) / Decimal(temperature) for z in logits_p]
        zq = [Decimal(z) / Decimal(temperature) for z in logits_q]
        lp = [z - sum(y.exp() for y in zp).ln() for z in zp]
        lq = [z - sum(y.exp() for y in zq).ln() for z in zq]
        return float(sum(a.exp() * (a - b) for a, b in zip(lp, lq, strict=True)))


@pytest.mark.parametrize(("zp", "zq", "t"), [
    ([0, 1000], [1000, 0], 1.0),       # the example: 1000 nats, not ∞
    ([0, 800, -5], [3, 0, 900], 1.0),  # gaps past e^−745, where a softmax underflows to 0
    ([0, 1], [1, 0], 1e-3),            # a cold temperature makes the same gap 1000
    ([1, 2, 3], [0, 0, 1], 2.0),
])
def test_kl_from_logits_works_in_log_space(zp, zq, t):
    d = calc.kl(logits_p=zp, logits_q=zq, temperature=t)
    assert d.value() == pytest.approx(_kl_reference(zp, zq, t), rel=1e-12)
    assert d.value("kl_qp") == pytest.approx(_kl_reference(zq, zp, t), rel=1e-12)
    assert math.isfinite(d.value("asymmetry"))


def test_kl_asymmetry_is_minus_infinity_or_undefined():
    d = calc.kl([1, 0], [0.5, 0.5])  # only KL(q‖p) is infinite
    assert d.value() == pytest.approx(math.log(2))
    assert d.value("kl_qp") == math.inf and d.value("asymmetry") == -math.inf
    assert d.step("asymmetry").display == "−∞"
    assert "KL(q‖p) is infinite" in d.meaning
    both = calc.kl([1, 0], [0, 1])
    assert both.value() == both.value("kl_qp") == math.inf
    assert math.isnan(both.value("asymmetry"))
    assert both.step("asymmetry").display == "undefined"
    assert "undefined" in both.meaning
    shown = cli("kl", "--p", "1,0", "--q", "0,1", "--plain")
    assert shown.exit_code == 0 and "undefined" in shown.stdout and "nan" not in shown.stdout
    forward_only = calc.kl([0.5, 0.5], [1, 0])
    assert forward_only.value("asymmetry") == math.inf


def test_gaussian_kl_in_bits_shows_the_bits_formula_and_brackets_negatives():
    d = calc.kl_gaussian([0.0], [1.0], [-1.0], [2.0], bits=True)
    step = d.step("dim_1")
    assert step.formula.endswith("/ ln 2") and step.substituted.endswith("/ ln 2")
    assert "(0−(−1))²" in step.substituted and "−−" not in step.substituted
    nats = math.log(2) + (1 + 1) / 8 - 0.5  # ln(σ2/σ1) + (σ1² + (μ1−μ2)²)/(2σ2²) − ½
    assert step.value == pytest.approx(nats / math.log(2))
    assert "−−" not in d.to_plain()


def _substitutions(d):
    return [s.substituted for s in d.steps] + [s.substituted for c in d.children for s in c.steps]


@pytest.mark.parametrize("d", [
    calc.returns([1, -1.778], gamma=0.0),  # G0 = 1 + 0 × (−1.778)
    calc.returns([1, -2, 0.5], [0.3, -0.4, 0.2], gamma=0.9, lam=0.5, last_value=-1),
    calc.kl_gaussian([0.0, -2.0], [1.0, 0.5], [-1.0, 3.0], [2.0, 1.5], bits=True),
    calc.npg([[2, -0.5], [-0.5, 1]], [-1, 2], alpha=0.3),
    calc.td3_target(-1, 0.9, -3, -2, mu_next=-0.5, z=-1),
    calc.sac_target(-1, 0.9, -3, -2, alpha=0.2, logp=1.3),
    calc.action_grad([-0.2, 0.4], [-0.5, -0.3], [1, 2], c=-1),
    calc.clip(0.5, -2), calc.ratio(logp_new=-2, logp_old=-0.5),
    calc.entropy_gaussian([0.5], mu=[-1.0], alpha=0.3),
], ids=lambda d: d.kind)
def test_a_negative_after_an_operator_is_bracketed(d):
    for text in _substitutions(d):
        for op in ("×", "·", "+", "−", "/"):
            assert f"{op} −" not in text and f"{op}−" not in text, text


def test_npg_tests_are_scale_free():
    # a positive-definite matrix is positive definite at any scale, and a tiny g is not zero
    for scale in (1e-300, 1e-20, 1.0, 1e20, 1e300):
        d = calc.npg([[2 * scale, 0.5 * scale], [0.5 * scale, scale]], [1.0, -1.0])
        unit = calc.npg([[2, 0.5], [0.5, 1]], [1.0, -1.0])
        assert d.value() == pytest.approx([x / scale for x in unit.value()], rel=1e-12)
        assert d.value("trpo_kl") == pytest.approx(0.01, rel=1e-12)
    worked(["npg", "--fisher", "1e-20,0;0,1e-20", "--grad", "1,1"])
    for g in (1e-170, 1e-200, 1e-300):
        d = calc.npg([[1.0]], [g])
        # F = 1: TRPO's step is √(2δ)·g/|g| whatever |g| is
        assert d.value("trpo_step") == pytest.approx([math.sqrt(0.02)], rel=1e-12)
        assert d.value() == [g]
    # still refused: singular to twelve digits, indefinite, or exactly zero
    for fisher in ([[1, 1], [1, 1]], [[1e-20, 1e-20], [1e-20, 1e-20]], [[1, 2], [2, 1]],
                   [[1, 1 - 1e-14], [1 - 1e-14, 1]]):
        with pytest.raises(calc.CalcInputError, match="positive definite"):
            calc.npg(fisher, [1, 1])
    refused(["npg", "--fisher", "1", "--grad", "0"], "--grad", "zero vector")


def _squashed_reference(mu, sigma):
    """H(tanh u) for u ~ N(μ, σ²): ½ln(2πeσ²) + E ln sech²u, integrated directly, not in parts."""
    try:
        import mpmath
    except ImportError:  # pragma: no cover - brute force: the trapezoid rule on 2·10⁶ points
        n = 2_000_001
        lo, hi = mu - 12 * sigma, mu + 12 * sigma
        h = (hi - lo) / (n - 1)
        total = 0.0
        for k in range(n):
            u = lo + k * h
            w = 0.5 if k in (0, n - 1) else 1.0
            ln_sech2 = 2 * (math.log(2) - abs(u) - math.log1p(math.exp(-2 * abs(u))))
            total += w * math.exp(-0.5 * ((u - mu) / sigma) ** 2) * ln_sech2
        return (0.5 * math.log(2 * math.pi * math.e * sigma ** 2)
                + total * h / (sigma * math.sqrt(2 * math.pi)))
    mpmath.mp.dps = 30
    m, s = mpmath.mpf(mu), mpmath.mpf(sigma)

    def integrand(u):
        return mpmath.npdf(u, m, s) * 2 * mpmath.log(mpmath.sech(u))

    points = sorted({m - 14 * s, m + 14 * s, m, *(mpmath.mpf(x) for x in (-40, -5, -1, 0, 1, 5, 40))})
    points = [p for p in points if m - 14 * s <= p <= m + 14 * s]
    expectation = mpmath.quad(integrand, points, maxdegree=10)
    return float(mpmath.log(2 * mpmath.pi * mpmath.e * s ** 2) / 2 + expectation)


@pytest.mark.parametrize(("mu", "sigma"), [(0, 50), (0, 100), (3, 50), (-20, 60), (0, 1000),
                                           (0, 1), (0.3, 0.7), (1.5, 3), (2, 1e-3)])
def test_squashed_entropy_is_accurate_at_every_spread(mu, sigma):
    # the old Simpson's rule over ±8σ drifted by 1.5e−4 at σ = 50 and 6.7e−3 at σ = 1000
    from calculators.information import squashed_entropy_1d

    assert squashed_entropy_1d(mu, sigma) == pytest.approx(_squashed_reference(mu, sigma),
                                                           rel=1e-10, abs=1e-10)


def test_action_gradient_is_linear_in_the_number_of_actions(monkeypatch):
    from calculators import critic

    calls = 0
    term = critic._term

    def counted(*args):
        nonlocal calls
        calls += 1
        return term(*args)

    monkeypatch.setattr(critic, "_term", counted)
    n = 10_000
    action = [math.sin(i) for i in range(n)]
    target = [math.cos(i) for i in range(n)]
    curvature = [1 + (i % 7) / 3 for i in range(n)]
    d = calc.action_grad(action, target, curvature)
    # Q(a), Q(a ± h eᵢ) by swapping one term, Q(a + η∇aQ): 4n terms (the old loop needed 2n²)
    assert calls <= 4 * n
    assert d.value() == pytest.approx([k * (t - a) for a, t, k in zip(action, target, curvature,
                                                                       strict=True)])
    assert d.value("max_difference") < 1e-6


def test_kl_of_gaussians_still_refuses_probabilities():
    refused(["kl", "--gaussian", "0,1", "1,2", "--p", "0.5,0.5"], "--gaussian", "--p")


# --- Unicode digits: refused everywhere, naming the input -----------------------------------------

@pytest.mark.parametrize("digit", ["１", "𝟙", "١", "²"])
def test_unicode_digits_are_refused_by_every_number_input(digit):
    for name, calculator in CALCULATORS.items():
        for item in calculator.inputs:
            if item.kind is FLAG:
                continue
            text = ("0,1", f"{digit},1") if item.kind is GAUSSIANS else f"0.5,{digit}"
            if item.kind.name == "float":
                text = digit
            with pytest.raises(calc.CalcInputError) as caught:
                item.read(text)
            assert caught.value.param == item.name, (name, item.name)
            assert "ASCII digits" in caught.value.rule
    line = refused(["clip", "--r", "１", "--adv", "2"], "--r", "ASCII digits")
    assert "'１'" in line


def test_the_unicode_minus_the_tutor_prints_is_read_back():
    assert cli("clip", "--r", "1.5", "--adv", "−2", "--json").exit_code == 0


@pytest.mark.parametrize(("text", "words"), [("nan", "finite"), ("-inf", "finite"),
                                              ("1e400", "beyond the float range"),
                                              ("", "got nothing")])
def test_numbers_that_are_not_finite_are_refused_when_read(text, words):
    refused(["clip", "--r", "1", "--adv", text], "--adv", words)


# --- the display: significant digits, one rule everywhere -----------------------------------------

@pytest.mark.parametrize(("x", "shown"), [
    (0.000159, "0.000159"), (0.0001593748, "0.0001594"), (1 / 3, "0.3333"), (2 / 3 * 1e-3, "0.0006667"),
    (3.0, "3"), (2.4, "2.4"), (0.5, "0.5"), (-3.0, "−3"), (19.8, "19.8"), (0.0, "0"), (-0.0, "0"),
    (1 + 0.99 * 10.3, "11.197"), (0.1 + 0.2, "0.3"), (math.log(3), "1.099"),
    (12345.678, "12346"), (999999.0, "999999"), (2.5e8, "2.5e8"), (1.5e-5, "1.5e−5"),
    (math.pi * 1e-200, "3.142e−200"), (math.inf, "∞"), (-math.inf, "−∞"),
    (Decimal("1e-400"), "1e−400"), (Decimal("-3.5e400"), "−3.5e400"),
])
def test_fmt_shows_significant_digits(x, shown):
    assert fmt(x) == shown


def test_fmt_places_is_a_minimum_number_of_decimals():
    assert [fmt(x, 2) for x in (1.8, -3.0, 2.0, 0.000159, 1 / 3)] == [
        "1.80", "−3.00", "2.00", "0.000159", "0.3333"]


def _rich_text(renderable, width=160):
    from rich.console import Console

    console = Console(width=width, file=io.StringIO(), color_system=None)
    console.print(renderable)
    return console.file.getvalue()


def test_every_rendering_shows_the_same_significant_digits():
    from chapters.loader import render_text
    from tutor.tui.widgets.derivation_view import compact_text

    # πnew/πold = 0.000159/1: fixed four decimals showed 0.0002, 26% off
    d = calc.ratio(0.000159, 1.0)
    shown = {"plain": d.to_plain(), "rich": _rich_text(d), "compact": compact_text(d).plain,
             "json": d.result.display}
    for name, text in shown.items():
        assert "0.000159" in text and "0.0002" not in text, name
    assert json.loads(d.to_json())["result"]["display"] == "0.000159"
    assert render_text("{{ ratio new=0.000159 old=1 }}") == "0.000159"
    # a sweep's table: at least two decimals as the lecture prints them, and the digits it needs
    table = calc.clip_table([0.9, 0.000159], 0.5).tables[0]
    assert table.rows[0][:2] == ("0.90", "0.45") and table.rows[1][:2] == ("0.000159", "7.95e−5")
    assert "0.000159" in _rich_text(table) and "0.000159" in "\n".join(table.plain_lines())


def test_a_chapter_reference_shows_an_exact_short_decimal():
    from chapters.loader import render_text

    # y = 1 + 0.99 × (10 + 0.2 × 1.5) = 11.197, checkable by hand; four digits would say 11.2
    assert render_text("{{ sac-target r=1 gamma=0.99 q1=12 q2=10 alpha=0.2 logp=-1.5 }}") == "11.197"
