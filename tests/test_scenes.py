"""calculators.scenes against independent checks: finite differences, closed forms, geometry."""

import math

import pytest

import calculators as calc
from calculators.checks import CalcInputError
from calculators.scenes import (
    CLIFF_AT,
    FISHER_DELTA,
    PROMISE_KEPT,
    SURFACE_PEAK,
    SURFACE_START,
    TEMPERATURE_VALUES,
)


def central(fn, x, h=1e-6):
    return (fn(x + h) - fn(x - h)) / (2 * h)


# --- the cliff ----------------------------------------------------------------------------------

@pytest.mark.parametrize("s", [0.0, 0.3, 0.9, 1.3, 1.45, 1.8])
def test_cliff_slope_matches_a_finite_difference(s):
    assert calc.cliff_slope(s) == pytest.approx(central(calc.cliff_return, s), rel=1e-5, abs=1e-6)


def test_cliff_promise_is_the_tangent_line():
    d0 = calc.cliff(0.0)
    j0, slope = calc.cliff_return(0.0), central(calc.cliff_return, 0.0)
    for s in (0.1, 0.5, 1.7):
        d = calc.cliff(s)
        assert d.value("promised") == pytest.approx(j0 + s * slope, rel=1e-6)
        assert d.value("true") == pytest.approx(calc.cliff_return(s))
        assert d.value("gap") == pytest.approx(d.value("promised") - d.value("true"))
    assert d0.value("verdict") == "promise held"


def test_cliff_verdicts_follow_the_documented_thresholds():
    # Before the cliff the hill is 1 + 2s − s², so the kept share of the gain is 1 − s/2.
    small, medium, far = calc.cliff(0.2), calc.cliff(1.0), calc.cliff(CLIFF_AT + 0.1)
    assert small.value("kept") == pytest.approx(1 - 0.2 / 2, rel=1e-6)
    assert small.value("kept") >= PROMISE_KEPT and small.value("verdict") == "promise held"
    assert medium.value("kept") == pytest.approx(0.5, rel=1e-4)
    assert medium.value("verdict") == "overshot"
    assert far.value("true") < far.value("j0") and far.value("verdict") == "over the cliff"


def test_cliff_refuses_a_negative_step():
    with pytest.raises(CalcInputError):
        calc.cliff(-0.1)


# --- parameter ball vs policy ellipse -----------------------------------------------------------

@pytest.mark.parametrize("k", [1.0, 2.0, 5.0])
def test_fisher_steps_and_their_kl_in_closed_form(k):
    d = calc.fisher_ellipse(k)
    delta = FISHER_DELTA
    # g = (1, 1): the vanilla step is √(2δ)/√2 · (1, 1) and costs ½·(2δ/2)·(k + 1/k).
    assert d.value("vanilla_step") == pytest.approx([math.sqrt(delta)] * 2)
    assert d.value("vanilla_kl") == pytest.approx(delta * (k + 1 / k) / 2)
    # The natural step points along F⁻¹g = (1/k, k) and spends exactly δ.
    nx, ny = d.value("natural_step")
    assert ny / nx == pytest.approx(k * k)
    assert 0.5 * (k * nx * nx + ny * ny / k) == pytest.approx(delta)
    assert d.value("natural_kl") == pytest.approx(delta)
    # For the same KL the natural step never promises less first-order gain.
    assert d.value("gain_natural") >= d.value("gain_vanilla") * math.sqrt(delta / d.value("vanilla_kl")) - 1e-12


def test_fisher_isotropic_case_makes_both_steps_equal():
    d = calc.fisher_ellipse(1.0)
    assert d.value("natural_step") == pytest.approx(d.value("vanilla_step"))
    assert d.value("semi_axis_1") == pytest.approx(d.value("radius"))


def test_ellipse_points_lie_on_the_kl_boundary():
    k = 3.0
    d = calc.fisher_ellipse(k)
    for x, y in calc.ellipse_points(d.value("semi_axis_1"), d.value("semi_axis_2"), n=16):
        assert 0.5 * (k * x * x + y * y / k) == pytest.approx(FISHER_DELTA)


# --- the trust region ---------------------------------------------------------------------------

@pytest.mark.parametrize("point", [SURFACE_START, (0.3, -0.2), (2.0, 1.0)])
def test_surface_gradient_matches_finite_differences(point):
    x, y = point
    gx, gy = calc.surface_grad(x, y)
    assert gx == pytest.approx(central(lambda t: calc.surface_return(t, y), x), rel=1e-6)
    assert gy == pytest.approx(central(lambda t: calc.surface_return(x, t), y), rel=1e-6)


def _gumbel_kl_by_quadrature(shift: float, lo: float = -12.0, hi: float = 40.0,
                             n: int = 20000) -> float:
    """KL(Gumbel(0, 1) ‖ Gumbel(shift, 1)) by the trapezoid rule on the densities themselves."""
    def log_density(x, mu):
        z = x - mu
        return -z - math.exp(-z)

    h = (hi - lo) / n
    total = 0.0
    for i in range(n + 1):
        x = lo + i * h
        lp = log_density(x, 0.0)
        term = math.exp(lp) * (lp - log_density(x, shift))
        total += term * (0.5 if i in (0, n) else 1.0)
    return total * h


@pytest.mark.parametrize("step", [(0.7, -0.4), (-0.5, 0.9), (1.2, 0.3)])
def test_the_scenes_kl_is_the_gumbel_policys_kl(step):
    # two unit Gumbel actions located at θ1 (mirrored: its KL is that of the shift −Δθ1) and θ2
    from calculators.scenes import surface_kl

    expected = _gumbel_kl_by_quadrature(-step[0]) + _gumbel_kl_by_quadrature(step[1])
    assert surface_kl(step) == pytest.approx(expected, rel=1e-6)


def test_the_scenes_fisher_is_its_kls_hessian_and_the_quadratic_is_only_an_estimate():
    from calculators.scenes import SURFACE_FISHER, surface_kl

    h = 1e-4
    for i in range(2):
        for j in range(2):
            def kl(a, b, i=i, j=j):
                d = [0.0, 0.0]
                d[i] += a
                d[j] += b
                return surface_kl(d)
            hessian = (kl(h, h) - kl(h, -h) - kl(-h, h) + kl(-h, -h)) / (4 * h * h)
            assert hessian == pytest.approx(SURFACE_FISHER[i][j], abs=1e-5)
    # past second order the KL leaves ½‖Δθ‖²: above it up θ2 and down θ1, below it the other ways
    assert surface_kl((0.0, 0.5)) > 0.125 > surface_kl((0.0, -0.5))
    assert surface_kl((-0.5, 0.0)) > 0.125 > surface_kl((0.5, 0.0))


def test_the_exact_kl_boundary_is_where_the_kl_is_delta():
    from calculators.scenes import kl_boundary, surface_kl

    points = kl_boundary(0.3)
    assert len(points) == 72
    for p in points:
        assert surface_kl(p) == pytest.approx(0.3, rel=1e-9)
    # straight up θ2 the exact region ends inside the estimate's circle, straight right outside
    up, right = points[18], points[0]
    assert up[1] < math.sqrt(0.6) < right[0]


def test_trust_region_step_is_the_linear_surrogates_best_point_on_the_circle():
    delta = 0.05
    d = calc.trust_region_step(SURFACE_START, delta)
    gx, gy = calc.surface_grad(*SURFACE_START)
    norm = math.hypot(gx, gy)
    radius = math.sqrt(2 * delta)
    full = d.value("full_step")
    # With F = I, max gᵀΔ s.t. ½|Δ|² ≤ δ is Δ = √(2δ)·g/|g| (Cauchy–Schwarz).
    assert full == pytest.approx([radius * gx / norm, radius * gy / norm])
    assert d.value("full_kl_estimate") == pytest.approx(delta)
    step = d.value("step")
    assert step == pytest.approx([d.value("fraction") * x for x in full])
    predicted = calc.surface_return(*SURFACE_START) + d.value("fraction") * radius * norm
    assert d.value("predicted") == pytest.approx(predicted)
    assert d.value("true") == pytest.approx(calc.surface_return(*d.value("new_theta")))
    assert d.value("verdict") == "as predicted"
    assert d.value("best_inside") >= d.value("true") - 1e-12


def test_the_line_search_rejects_a_full_step_whose_exact_kl_is_above_delta():
    """From the start at δ = 0.05 the full step's quadratic estimate is δ, but it climbs θ2, where
    the exact KL runs ahead: (e^−Δ1 − 1 + Δ1) + (e^Δ2 − 1 − Δ2) > δ. The line search rejects it on
    the KL alone (J would rise) and takes half of it."""
    delta = 0.05
    d = calc.trust_region_step(SURFACE_START, delta)
    d1, d2 = d.value("full_step")
    exact = (math.exp(-d1) - 1 + d1) + (math.exp(d2) - 1 - d2)
    assert d.value("full_kl") == pytest.approx(exact) and exact > delta
    assert d.value("full_true") > calc.surface_return(*SURFACE_START)
    (table,) = d.tables
    assert [row[-1] for row in table.rows] == ["rejected: KL > δ", "accepted"]
    assert d.value("backtracks") == 1 and d.value("fraction") == 0.5
    h1, h2 = d1 / 2, d2 / 2
    assert d.value("kl") == pytest.approx((math.exp(-h1) - 1 + h1) + (math.exp(h2) - 1 - h2))
    assert "above δ" in d.meaning


def test_a_large_delta_near_the_peak_backtracks_instead_of_overshooting():
    near = (SURFACE_PEAK[0] - 0.3, SURFACE_PEAK[1])
    j_now = calc.surface_return(*near)
    d = calc.trust_region_step(near, 0.8)
    # the full step, KL = δ, would land lower: the line search rejects it and halves it
    assert d.value("full_true") < j_now
    assert d.value("backtracks") == 2 and d.value("fraction") == 0.25
    assert d.value("step") == pytest.approx([0.25 * x for x in d.value("full_step")])
    # the step runs along +θ1 only, where the exact KL e^−Δ1 − 1 + Δ1 lags its estimate ½Δ1²
    (d1, d2) = d.value("step")
    assert d2 == pytest.approx(0.0, abs=1e-12)
    assert d.value("kl") == pytest.approx(math.exp(-d1) - 1 + d1)
    assert d.value("kl") < 0.25 ** 2 * 0.8
    assert d.value("true") > j_now
    (table,) = d.tables
    assert [row[-1] for row in table.rows] == ["rejected: J falls", "rejected: J falls", "accepted"]
    assert "after 2 backtracks" in d.meaning


@pytest.mark.parametrize("delta", [0.01, 0.05, 0.2, 0.5, 0.8, 2.0, 5.0])
def test_a_rejected_candidate_is_never_taken(delta):
    """From a grid of starts, every step taken has KL ≤ δ and raises J; each candidate before it
    was rejected for a reason the table names, and a candidate is cʲ times the full step."""
    from calculators.scenes import LINE_SEARCH_COEF, line_search

    for x in (-2.5, -1.0, 0.5, 1.3, 1.7, 2.5):
        for y in (-1.2, 0.0, 0.4, 0.9):
            theta = (x, y)
            j_now = calc.surface_return(*theta)
            d = calc.trust_region_step(theta, delta)
            tried = line_search(theta, d.value("full_step"), delta)
            for c in tried[:-1]:
                assert not c["accepted"] and (c["kl"] > delta or c["improvement"] <= 0)
            for c in tried:
                assert c["step"] == pytest.approx([c["fraction"] * v for v in d.value("full_step")])
                assert c["fraction"] == LINE_SEARCH_COEF ** c["j"]
            if d.value("verdict") == "rejected":
                assert d.value("new_theta") == pytest.approx(list(theta))
                assert not any(c["accepted"] for c in tried)
            else:
                assert tried[-1]["accepted"]
                assert d.value("kl") <= delta * (1 + 1e-9)
                assert calc.surface_return(*d.value("new_theta")) > j_now
                assert d.value("new_theta") == pytest.approx(
                    [t + s for t, s in zip(theta, tried[-1]["step"], strict=True)])


def test_trust_region_at_the_peak_stays_put():
    d = calc.trust_region_step(SURFACE_PEAK, 0.1)
    assert d.value("verdict") == "at the peak"
    assert d.value("new_theta") == pytest.approx(list(SURFACE_PEAK))


# --- the clip region ----------------------------------------------------------------------------

@pytest.mark.parametrize("adv", [2.0, -2.0])
@pytest.mark.parametrize("r", [0.5, 0.9, 1.1, 1.5])
def test_clip_region_flatness_matches_a_finite_difference(adv, r):
    d = calc.clip_region(r, adv, 0.2)
    slope = central(lambda x: calc.clipped_objective(x, adv, 0.2), r)
    assert d.value("grad") == pytest.approx(slope, abs=1e-6)
    inside_flat = d.value("flat_from") < r < d.value("flat_to")
    assert d.value("flat") == inside_flat == (abs(slope) < 1e-9)


def test_clip_region_names_the_side_that_goes_flat():
    assert calc.clip_region(1.0, 2.0, 0.2).value("flat_region") == "r > 1+ε = 1.2"
    assert calc.clip_region(1.0, -2.0, 0.2).value("flat_region") == "r < 1−ε = 0.8"


# --- the temperature dial -----------------------------------------------------------------------

@pytest.mark.parametrize("alpha", [0.1, 0.5, 2.0])
def test_temperature_policy_in_closed_form(alpha):
    d = calc.temperature_policy(alpha)
    weights = [math.exp(q / alpha) for q in TEMPERATURE_VALUES]
    probs = [w / sum(weights) for w in weights]
    h = -sum(p * math.log(p) for p in probs)
    assert d.value("probs") == pytest.approx(probs)
    assert d.value("entropy") == pytest.approx(h)
    assert d.value("bonus") == pytest.approx(alpha * h)
    assert d.value("max_entropy") == pytest.approx(math.log(3))


def test_hotter_is_flatter():
    hs = [calc.temperature_policy(a).value("entropy") for a in (0.05, 0.2, 1.0, 5.0, 50.0)]
    assert hs == sorted(hs)
    assert calc.temperature_policy(0.05).value("best_prob") > 0.99
    assert hs[-1] == pytest.approx(math.log(3), rel=1e-3)


# --- the 2x2 map --------------------------------------------------------------------------------

def test_every_algorithm_sits_in_the_cell_that_lists_it():
    for name in ("REINFORCE", "NPG", "TRPO", "PPO", "DDPG", "TD3", "SAC"):
        p = calc.placement(name)
        data = p.value("data").removesuffix("-policy")
        assert name in calc.quadrant_algorithms(data, p.value("policy"))


def test_the_empty_cell_says_why():
    d = calc.quadrant("on", "deterministic")
    assert d.value("empty") is True and d.value("count") == 0
    assert "both costs" in d.meaning
    assert calc.quadrant("off", "stochastic").value("algorithms") == "SAC"


def test_map_inputs_are_checked():
    with pytest.raises(CalcInputError):
        calc.quadrant("sideways", "stochastic")
    with pytest.raises(CalcInputError):
        calc.placement("DQN")


# --- GAE from TD to Monte Carlo -----------------------------------------------------------------

def test_gae_lambda_ends_are_td_and_monte_carlo():
    from calculators.scenes import GAE_GAMMA, GAE_REWARDS, GAE_VALUES

    gamma, rewards, values = GAE_GAMMA, GAE_REWARDS, GAE_VALUES
    nxt = list(values[1:]) + [0.0]
    deltas = [r + gamma * v1 - v0 for r, v0, v1 in zip(rewards, values, nxt, strict=True)]
    returns = [sum(gamma ** k * r for k, r in enumerate(rewards[t:])) for t in range(len(rewards))]
    assert calc.gae_lambda(0.0).value("advantages") == pytest.approx(deltas)
    assert calc.gae_lambda(1.0).value("advantages") == pytest.approx(
        [g - v for g, v in zip(returns, values, strict=True)])
    mid = calc.gae_lambda(0.5)
    assert mid.value("weights") == pytest.approx([(gamma * 0.5) ** k for k in range(6)])
    assert mid.value("horizon") == pytest.approx(1 / (1 - gamma * 0.5))
    assert mid.value("adv_0") == pytest.approx(sum(w * d for w, d in zip(mid.value("weights"), deltas,
                                                                           strict=True)))
