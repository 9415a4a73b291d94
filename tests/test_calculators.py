"""The calculators against the lecture's numbers and independent sources (closed forms, numpy)."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import calculators as calc

# The lecture's chapter 5 tables, row by row: r, r·A, clip(r), clip(r)·A, L, which term, gradient.
TABLE_POS = [
    (0.9, 1.80, 0.90, 1.80, 1.80, "", "yes"),
    (1.0, 2.00, 1.00, 2.00, 2.00, "", "yes"),
    (1.1, 2.20, 1.10, 2.20, 2.20, "", "yes"),
    (1.2, 2.40, 1.20, 2.40, 2.40, "", "edge"),
    (1.5, 3.00, 1.20, 2.40, 2.40, "clipped", "no — flat"),
    (2.0, 4.00, 1.20, 2.40, 2.40, "clipped", "no — flat"),
]
TABLE_NEG = [
    (1.0, -2.00, 1.00, -2.00, -2.00, "", "yes"),
    (0.8, -1.60, 0.80, -1.60, -1.60, "", "edge"),
    (0.5, -1.00, 0.80, -1.60, -1.60, "clipped", "no — flat"),
    (1.5, -3.00, 1.20, -2.40, -3.00, "unclipped", "yes — punished!"),
]


@pytest.mark.parametrize(("adv", "table"), [(2.0, TABLE_POS), (-2.0, TABLE_NEG)])
def test_clip_table_reproduces_lecture(adv, table):
    d = calc.clip_table([row[0] for row in table], adv, 0.2)
    (shown,) = d.tables
    assert shown.columns == ("ratio r", "r·A (unclipped)", "clip(r)", "clip(r)·A", "min → L",
                             "gradient?")
    for (r, ra, cr, cra, loss, picked, grad), cells, child in zip(table, shown.rows, d.children,
                                                                   strict=True):
        assert child.value("unclipped") == pytest.approx(ra)
        assert child.value("clipped_ratio") == pytest.approx(cr)
        assert child.value("clipped") == pytest.approx(cra)
        assert child.value("loss") == pytest.approx(loss)
        expected_loss_cell = f"{loss:.2f}".replace("-", "−") + (f" ({picked})" if picked else "")
        assert cells == (f"{r:.2f}", f"{ra:.2f}".replace("-", "−"), f"{cr:.2f}",
                         f"{cra:.2f}".replace("-", "−"), expected_loss_cell, grad)


def test_clip_single_sample_at_lecture_point():
    d = calc.clip(1.5, 2.0)
    assert d.value() == pytest.approx(2.4)
    assert d.value("picked") == "clipped"
    assert d.value("grad") == 0.0 and d.value("flat") is True
    bad = calc.clip(1.5, -2.0)
    assert bad.value() == pytest.approx(-3.0)
    assert bad.value("picked") == "unclipped"
    assert bad.value("grad") == -2.0 and bad.value("flat") is False


def test_clip_gradient_matches_finite_difference_away_from_kinks():
    rng = np.random.default_rng(0)
    for _ in range(200):
        r, adv, eps = rng.uniform(0.05, 3), rng.uniform(-3, 3), rng.uniform(0.05, 0.5)
        if min(abs(r - 1 - eps), abs(r - 1 + eps)) < 1e-3:
            continue
        h = 1e-6
        numeric = (calc.clipped_objective(r + h, adv, eps) - calc.clipped_objective(r - h, adv, eps)) / (2 * h)
        assert calc.clip(r, adv, eps).value("grad") == pytest.approx(numeric, abs=1e-6)


@pytest.mark.parametrize(("new", "old", "ratio", "inside"), [(0.9, 0.5, 1.8, False),
                                                            (0.99, 0.05, 19.8, False),
                                                            (0.5, 0.5, 1.0, True)])
def test_ratio_lecture_numbers(new, old, ratio, inside):
    d = calc.ratio(new, old)
    assert d.value() == pytest.approx(ratio)
    assert d.value("inside") is inside
    assert d.step("weight").display == f"{ratio:g}×"


def test_ratio_from_log_probs_agrees():
    d = calc.ratio(logp_new=math.log(0.99), logp_old=math.log(0.05))
    assert d.value() == pytest.approx(19.8)


@pytest.mark.parametrize(("p", "h", "bonus"), [((0.9, 0.05, 0.05), 0.394, 0.079),
                                               ((0.34, 0.33, 0.33), 1.098, 0.220)])
def test_entropy_lecture_numbers(p, h, bonus):
    d = calc.entropy(p, alpha=0.2)
    # the lecture quotes three decimals (1.0985 appears there as "≈ 1.098")
    assert d.value() == pytest.approx(h, abs=1e-3)
    assert d.value("bonus") == pytest.approx(bonus, abs=1e-3)
    assert d.value("max_entropy") == pytest.approx(math.log(3))
    terms = [d.value(f"term_{i}") for i in (1, 2, 3)]
    assert sum(terms) == pytest.approx(d.value())


def test_entropy_and_kl_against_numpy_on_random_inputs():
    rng = np.random.default_rng(1)
    for _ in range(50):
        n = int(rng.integers(2, 8))
        p, q = rng.dirichlet(np.ones(n)), rng.dirichlet(np.ones(n))
        p, q = p / p.sum(), q / q.sum()
        assert calc.entropy(list(p)).value() == pytest.approx(-np.sum(p * np.log(p)))
        d = calc.kl(list(p), list(q))
        assert d.value() == pytest.approx(np.sum(p * np.log(p / q)))
        assert d.value("kl_qp") == pytest.approx(np.sum(q * np.log(q / p)))
        bits = calc.kl(list(p), list(q), bits=True)
        assert bits.value() == pytest.approx(np.sum(p * np.log2(p / q)))


def test_kl_lecture_style_example_and_asymmetry():
    d = calc.kl([0.5, 0.5], [0.9, 0.1])
    assert d.value() == pytest.approx(0.5 * math.log(0.5 / 0.9) + 0.5 * math.log(0.5 / 0.1))
    assert d.value("kl_qp") == pytest.approx(0.9 * math.log(0.9 / 0.5) + 0.1 * math.log(0.1 / 0.5))
    assert d.value("asymmetry") != pytest.approx(0.0)


def test_kl_with_logits_uses_softmax_with_temperature():
    z1, z2, t = [1.0, 2.0, 3.0], [0.0, 0.0, 1.0], 2.0
    p = np.exp(np.array(z1) / t)
    p /= p.sum()
    q = np.exp(np.array(z2) / t)
    q /= q.sum()
    d = calc.kl(logits_p=z1, logits_q=z2, temperature=t)
    assert d.value("p_probs") == pytest.approx(list(p))
    assert d.value() == pytest.approx(np.sum(p * np.log(p / q)))


def test_gaussian_kl_closed_form_against_numerical_integral():
    mu1, s1, mu2, s2 = 0.3, 0.7, -0.4, 1.3
    x = np.linspace(-12, 12, 200001)
    logp = -0.5 * ((x - mu1) / s1) ** 2 - np.log(s1 * np.sqrt(2 * np.pi))
    logq = -0.5 * ((x - mu2) / s2) ** 2 - np.log(s2 * np.sqrt(2 * np.pi))
    numeric = np.trapezoid(np.exp(logp) * (logp - logq), x)
    d = calc.kl_gaussian([mu1], [s1], [mu2], [s2])
    assert d.value() == pytest.approx(numeric, rel=1e-6)
    diag = calc.kl_gaussian([mu1, 0.0], [s1, 1.0], [mu2, 0.0], [s2, 1.0])
    assert diag.value() == pytest.approx(numeric, rel=1e-6)  # the second dimension adds 0


def test_gaussian_entropy_closed_form_and_squashed_by_monte_carlo():
    d = calc.entropy_gaussian([0.5, 2.0], mu=[0.0, 1.0])
    expected = sum(0.5 * math.log(2 * math.pi * math.e * s * s) for s in (0.5, 2.0))
    assert d.value() == pytest.approx(expected)
    rng = np.random.default_rng(2)
    total = 0.0
    for mu, s in ((0.0, 0.5), (1.0, 2.0)):
        u = rng.normal(mu, s, 400_000)
        total += 0.5 * math.log(2 * math.pi * math.e * s * s) + np.mean(np.log1p(-np.tanh(u) ** 2 + 1e-300))
    assert d.value("squashed_entropy") == pytest.approx(total, abs=0.01)
    assert d.value("squashed_entropy") < d.value()


def test_gae_hand_worked_three_steps():
    # r = (1, 0, 1), V = (0.5, 0.4, 0.3), V(s3) = 0, γ = 0.9, λ = 0.5, worked by hand:
    # δ2 = 1 − 0.3 = 0.7; δ1 = 0 + 0.9·0.3 − 0.4 = −0.13; δ0 = 1 + 0.9·0.4 − 0.5 = 0.86
    # Â2 = 0.7; Â1 = −0.13 + 0.45·0.7 = 0.185; Â0 = 0.86 + 0.45·0.185 = 0.94325
    d = calc.returns([1, 0, 1], [0.5, 0.4, 0.3], gamma=0.9, lam=0.5)
    assert d.value("deltas") == pytest.approx([0.86, -0.13, 0.7])
    assert d.value() == pytest.approx([0.94325, 0.185, 0.7])
    assert d.value("returns") == pytest.approx([1 + 0.9 * 0.9, 0.9, 1.0])
    assert d.value("value_targets") == pytest.approx([1.44325, 0.585, 1.0])
    # worked backward in time: the first step shown is the last time index
    assert d.steps[0].key == "return_2" and d.steps[2].key == "adv_2"


def test_gae_lambda_one_is_monte_carlo_advantage():
    rewards, values = [0.5, -1.0, 2.0, 0.0], [0.1, 0.2, -0.3, 0.4]
    d = calc.returns(rewards, values, gamma=0.97, lam=1.0)
    assert d.value() == pytest.approx([g - v for g, v in zip(d.value("returns"), values, strict=True)])


def test_npg_against_numpy_solve():
    rng = np.random.default_rng(3)
    for n in (2, 3, 5):
        a = rng.normal(size=(n, n))
        fisher = a @ a.T + n * np.eye(n)
        g = rng.normal(size=n)
        d = calc.npg(fisher.tolist(), list(g), delta=0.02)
        nat = np.linalg.solve(fisher, g)
        assert d.value() == pytest.approx(list(nat))
        beta = math.sqrt(2 * 0.02 / (g @ nat))
        assert d.value("max_step") == pytest.approx(beta)
        step = beta * nat
        assert d.value("trpo_kl") == pytest.approx(0.5 * step @ fisher @ step)
        assert d.value("trpo_kl") == pytest.approx(0.02)


def test_npg_issue_example():
    d = calc.npg([[2, 0], [0, 0.5]], [1, 1], delta=0.01)
    assert d.value() == pytest.approx([0.5, 2.0])
    assert d.value("max_step") == pytest.approx(math.sqrt(0.02 / 2.5))
    assert d.value("gain_natural") > d.value("gain_vanilla")


@pytest.mark.parametrize(("fisher", "g_f_g", "g_g", "gain"), [
    # F = diag(2, 0.5), g = (1, 1): gᵀFg = 2.5, gᵀg = 2, gain √(0.02 / 2.5)·2
    ([[2, 0], [0, 0.5]], "2.5", "2", math.sqrt(0.02 / 2.5) * 2),
    # F = diag(4, 0.5): gᵀFg = 4.5, and gᵀF⁻¹g = 2.25 differs from both
    ([[4, 0], [0, 0.5]], "4.5", "2", math.sqrt(0.02 / 4.5) * 2),
])
def test_npg_vanilla_gain_shows_g_transpose_g(fisher, g_f_g, g_g, gain):
    # the vanilla step at KL = δ is Δθ = √(2δ/gᵀFg)·g, so its gain gᵀΔθ is √(2δ/gᵀFg)·gᵀg
    d = calc.npg(fisher, [1, 1], delta=0.01)
    step = d.step("gain_vanilla")
    assert step.formula == "gᵀΔθ = √(2δ/gᵀFg)·gᵀg"
    assert step.substituted == f"√(2 × 0.01 / {g_f_g}) × {g_g}"
    assert step.value == pytest.approx(gain)
    assert f"= √(2 × 0.01 / {g_f_g}) × {g_g} = {calc.fmt(gain)}" in d.to_plain()


@pytest.mark.parametrize("fisher", [[[1, 2], [2, 1]], [[1, 0.5], [0.4, 1]], [[1, 0], [0, 0]]])
def test_npg_rejects_non_spd(fisher):
    with pytest.raises(calc.CalcInputError) as err:
        calc.npg(fisher, [1, 1])
    assert err.value.option == "--fisher"


def test_td3_and_sac_targets():
    d = calc.td3_target(1, 0.99, 10, 9)
    assert d.value() == pytest.approx(1 + 0.99 * 9)
    assert d.value("single_target") == pytest.approx(1 + 0.99 * 10)
    assert calc.td3_target(1, 0.99, 10, 9, done=True).value() == 1.0
    smooth = calc.td3_target(1, 0.99, 10, 9, mu_next=0.9, noise=0.2, noise_clip=0.5, z=3.0)
    assert smooth.value("clipped_noise") == pytest.approx(0.5)
    assert smooth.value("target_action") == pytest.approx(1.0)  # clipped to the action bound
    s = calc.sac_target(1, 0.99, 10, 9, alpha=0.2, logp=-1.2)
    assert s.value() == pytest.approx(1 + 0.99 * (9 + 0.2 * 1.2))
    assert s.value("soft_value") == pytest.approx(9.24)


def test_action_gradient_analytic_equals_finite_difference():
    d = calc.action_grad([0.2, -0.1], [0.5, 0.3], [1, 2])
    assert d.value() == pytest.approx([0.3, 0.8])
    assert d.value("finite_difference") == pytest.approx([0.3, 0.8], abs=1e-7)
    assert d.value("next_action") == pytest.approx([0.23, -0.02])
    assert d.value("q_next") > d.value("q_value")


@pytest.mark.parametrize(("call", "option"), [
    (lambda: calc.clip(-1, 2), "--r"),
    (lambda: calc.clip(1, 2, eps=1.5), "--eps"),
    (lambda: calc.ratio(1.2, 0.5), "--new"),
    (lambda: calc.kl([0.5, 0.6], [0.5, 0.5]), "--p"),
    (lambda: calc.kl([0.5, 0.5], [0.2, 0.3, 0.5]), "--p"),
    (lambda: calc.entropy([-0.1, 1.1]), "--p"),
    (lambda: calc.returns([1, 2], [0.5]), "--rewards"),
    (lambda: calc.returns([1], gamma=1.5), "--gamma"),
    (lambda: calc.action_grad([0.1], [0.2], [-1]), "--curvature"),
    (lambda: calc.sac_target(1, 0.99, 1, 2, alpha=-0.1, logp=0), "--alpha"),
])
def test_bad_input_names_the_option(call, option):
    with pytest.raises(calc.CalcInputError) as err:
        call()
    assert err.value.option == option
    assert err.value.rule


def test_normalize_rescales_probabilities():
    d = calc.entropy([2, 1, 1], normalize=True)
    assert d.inputs["p"] == pytest.approx((0.5, 0.25, 0.25))


def test_json_schema_is_stable():
    data = json.loads(calc.clip(1.5, 2).to_json())
    assert data["schema"] == "rl-tutor.derivation/1"
    assert set(data) >= {"kind", "title", "inputs", "steps", "result", "meaning", "tables", "notes"}
    for step in data["steps"]:
        assert set(step) == {"key", "label", "formula", "substituted", "value", "display"}
    assert data["result"]["key"] == "loss" and data["result"]["value"] == pytest.approx(2.4)
    table = json.loads(calc.clip_table([1.0, 1.5], 2).to_json())["tables"][0]
    assert table["rows"][1][4] == "2.40 (clipped)"


def test_importing_a_submodule_never_shadows_a_calculator():
    # in a fresh process: a submodule imported before a name is first used must not hide it
    import subprocess
    import sys

    code = """
import importlib, pkgutil, types, calculators
for info in pkgutil.iter_modules(calculators.__path__):
    importlib.import_module("calculators." + info.name)
bad = [n for n in calculators.__all__ if isinstance(getattr(calculators, n), types.ModuleType)]
print(",".join(bad))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


# --- one set of rendering rules: plain, Rich, compact and the chapters' tables agree -------------


def _rich_text(renderable, width=120):
    import io

    from rich.console import Console

    console = Console(width=width, file=io.StringIO(), color_system="standard", force_terminal=True)
    console.print(renderable)
    return console.file.getvalue()


def _styled_lines(renderable, style_code):
    """The lines of a Rich rendering that carry an ANSI style (e.g. '1;33' for bold yellow)."""
    return [line for line in _rich_text(renderable).splitlines() if f"\x1b[{style_code}m" in line]


def _working_example():
    from calculators.derivation import Derivation, Step

    steps = (Step("a", "worked", "x + y", "1 + 2", 3.0),
             Step("b", "same as the value", "x + y", "3", 3.0),
             Step("c", "nothing to put in", "x", "", 3.0))
    return Derivation("demo", "Demo", {}, steps, "a", "It means 3.", notes=("a note",))


def test_every_rendering_shows_the_working_by_the_same_rule():
    from tutor.tui.widgets.derivation_view import compact_text

    d = _working_example()
    assert [s.working for s in d.steps] == ["1 + 2", "", ""]
    renders = {"plain": d.to_plain(), "rich": _rich_text(d), "compact": compact_text(d).plain}
    for name, text in renders.items():
        assert "1 + 2" in text, name
        assert "= 3 = 3" not in text and "=  = 3" not in text, name
        assert "a note" in text, name


def test_sweep_highlights_the_kink_rows_in_every_rendering():
    from calculators.derivation import HIGHLIGHT_STYLE
    from tutor.tui.widgets.derivation_view import compact_text

    assert HIGHLIGHT_STYLE == "bold yellow"
    # r = 1+ε with A > 0 (row 3) and r = 1−ε with A < 0 (row 1) are the lecture's "edge" rows
    pos = calc.clip_table([row[0] for row in TABLE_POS], 2)
    neg = calc.clip_table([row[0] for row in TABLE_NEG], -2)
    assert pos.tables[0].highlight == (3,) and neg.tables[0].highlight == (1,)
    assert json.loads(neg.to_json())["tables"][0]["highlight"] == [1]
    (rich_line,) = _styled_lines(neg, "1;33")
    assert "0.80" in rich_line and "edge" in rich_line
    compact = compact_text(neg)
    styled = [compact.plain[span.start:span.end] for span in compact.spans
              if str(span.style) == HIGHLIGHT_STYLE]
    assert len(styled) == 1 and styled[0].lstrip().startswith("0.80")


def test_a_table_highlights_the_rows_it_names_not_rows_that_say_edge():
    from calculators.derivation import Table

    table = Table("t", ("x", "verdict"), (("1", "edge"), ("2", "fine")), highlight=(1,))
    (line,) = _styled_lines(table, "1;33")
    assert "fine" in line and "edge" not in line


def test_chapter_tables_render_as_the_calculators_table():
    from chapters.loader import Block
    from tutor.tui.screens.chapter import table_renderable

    block = Block("table", "clip", {"adv": "-2", "eps": "0.2", "r": "1.0,0.8,0.5,1.5"})
    shown = table_renderable(block)
    assert shown == calc.clip_table([1.0, 0.8, 0.5, 1.5], -2).tables[0]
    (line,) = _styled_lines(shown, "1;33")  # the same highlighted row as `tutor calc` shows
    assert "0.80" in line and "edge" in line


def test_npg_shows_a_zero_component_as_0_not_as_rounding():
    # F⁻¹g = (0, 2) exactly; a 40-digit Cholesky left 7.071e−41 in the first entry
    d = calc.npg([[2, 0.5], [0.5, 1]], [1, 2], delta=0.01)
    assert d.value() == [0.0, 2.0]
    assert "= (0, 2)" in d.to_plain() and "e−4" not in d.to_plain()


@settings(max_examples=150, deadline=None)
@given(data=st.data(), n=st.integers(2, 4))
def test_fuzz_solve_spd_is_exact_for_small_integer_systems(data, n):
    entries = st.integers(-4, 4)
    m = np.array(data.draw(st.lists(st.lists(entries, min_size=n, max_size=n), min_size=n, max_size=n)))
    fisher = m @ m.T + np.eye(n) * data.draw(st.sampled_from([1, 2, 0.5]))
    x = data.draw(st.lists(st.sampled_from([0, 0, 1, -1, 2, 0.5, -0.25]), min_size=n, max_size=n))
    g = fisher @ np.array(x, dtype=float)  # exact: small integers and halves
    assert calc.solve_spd(fisher.tolist(), g.tolist()) == [float(v) for v in x]


@pytest.mark.parametrize(("work", "key", "shown"), [
    # each is exactly 0 in decimals; floats left 5.6e−17, 1.1e−16 or −6.6e−17 before
    (lambda: calc.td3_target(1, 0.99, 10, 9, mu_next=-0.3, noise=0.2, noise_clip=0.5, z=1.5),
     "target_action", "= 0"),
    (lambda: calc.sac_target(1.0, 0.99, 1.9, 0.9, alpha=0.75, logp=1.2), "soft_value", "= 0"),
    (lambda: calc.kl(logits_p=[0.8, 0.4], logits_q=[1.1, 0.7]), "kl_pq", "= 0"),
])
def test_a_sum_that_cancels_shows_0_not_the_rounding_left(work, key, shown):
    d = work()
    assert d.value(key) == 0.0
    line = next(line for line in d.to_plain().splitlines() if d.step(key).label in line)
    assert line.rstrip().endswith(shown), line


def test_polyak_with_equal_weights_moves_them_by_0():
    from calculators.losses import polyak

    d = polyak([0.9, -1.3, 0.7], [0.9, 1.2, -0.7])
    assert d.value("moved")[0] == 0.0 and "e−" not in d.to_plain()


@settings(max_examples=200, deadline=None)
@given(a=st.floats(-1e6, 1e6), b=st.floats(-1e6, 1e6))
def test_fuzz_settled_keeps_every_sum_larger_than_its_rounding(a, b):
    from calculators.checks import settled

    s = a + b
    out = settled(s, a, b)
    assert out == s or (out == 0.0 and abs(s) <= 8 * 2**-53 * 2 * max(abs(a), abs(b)))
    assert settled(a - a, a, a) == 0.0


def test_cg_ends_an_n_by_n_system_with_a_residual_of_exactly_0():
    from calculators.iterative import conjugate_gradient

    d = conjugate_gradient([[4.5, -2], [-2, 6]], [-1, 0], iters=3)
    assert d.value("residual_2") == 0.0 and d.value("gap") == 0.0  # 1e−40 in decimals before
    assert d.value("x") == pytest.approx([-6 / 23, -2 / 23], rel=1e-15)
    assert "e−" not in d.to_plain()
