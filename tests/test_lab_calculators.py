"""The calculators added for the code labs, against independent references: conjugate gradient's
iterate as the best point of its Krylov space, the line search's step from the closed-form
bounds of its model, PPO's batch loss as the mean of the one-sample calculator's, REINFORCE's
returns summed term by term, Polyak's step after n updates in closed form; and each one as
`tutor calc NAME`, on every front end, through the registry."""

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from calculators.iterative import cg_iterates, conjugate_gradient, line_search_model
from calculators.losses import policy_gradient, polyak, ppo_batch, twin_td
from calculators.policy import ppo_loss
from calculators.registry import CALCULATORS
from tutor.cli.main import app


def spd(rng, n):
    a = rng.normal(size=(n, n))
    return a @ a.T + n * np.eye(n)


@pytest.mark.parametrize("seed", range(4))
def test_cg_iterate_k_is_the_best_point_of_its_krylov_space(seed):
    """x_k minimises ‖x − F⁻¹g‖_F over span(g, Fg, …, F^{k−1}g): x_k = V(VᵀFV)⁻¹Vᵀg."""
    rng = np.random.default_rng(seed)
    n = 5
    f, g = spd(rng, n), rng.normal(size=n)
    iterates = cg_iterates(f.tolist(), g.tolist(), n)
    for k, x in enumerate(iterates, 1):
        v = np.stack([np.linalg.matrix_power(f, i) @ g for i in range(k)], axis=1)
        best = v @ np.linalg.solve(v.T @ f @ v, v.T @ g)
        assert np.allclose(x, best, rtol=1e-7, atol=1e-9), k
    assert np.allclose(iterates[-1], np.linalg.solve(f, g), rtol=1e-9)
    d = conjugate_gradient(f.tolist(), g.tolist(), n)
    assert d.value("gap") < 1e-9 and np.allclose(d.value(), np.linalg.solve(f, g))


@pytest.mark.parametrize(("slope", "curvature", "kl", "delta"), [
    (0.1, 0.05, 0.02, 0.02), (0.1, 0.05, 0.08, 0.02), (0.1, 0.9, 0.001, 0.02),
    (0.1, 0.05, 5.0, 0.02), (-0.1, 0.0, 0.01, 0.02)])
def test_the_line_search_takes_the_longest_step_its_bounds_allow(slope, curvature, kl, delta):
    """Without extra KL growth a fraction f passes when f²·kl ≤ δ and f·slope − ½f²·h > 0, i.e.
    f ≤ √(δ/kl) and (h = 0 or f < 2·slope/h) with slope > 0: the search takes the largest cʲ
    below both bounds."""
    d = line_search_model(slope, curvature, kl, delta, shrink=0.5, backtracks=10)
    bound = math.sqrt(delta / kl)
    gain_bound = math.inf if curvature == 0 else 2 * slope / curvature
    passing = [0.5 ** j for j in range(10) if 0.5 ** j <= bound and 0.5 ** j < gain_bound
               and slope > 0]
    assert d.value("fraction") == (passing[0] if passing else 0.0)
    assert d.value("accepted") == bool(passing)
    assert d.value("backtracks") == (round(math.log2(1 / passing[0])) if passing else 10)


def test_growth_makes_the_measured_kl_reject_what_the_quadratic_model_allows():
    plain = line_search_model(0.1, 0.0, 0.02, 0.02, growth=0.0)
    grown = line_search_model(0.1, 0.0, 0.02, 0.02, growth=0.5)
    assert plain.value("fraction") == 1.0 and grown.value("fraction") == 0.5
    assert grown.tables[0].values[0][4] == "rejected: KL > δ"


@pytest.mark.parametrize("seed", range(3))
def test_ppo_batch_is_the_mean_of_the_one_sample_loss(seed):
    """With the advantages as given (raw), the batch loss is the mean over samples of
    calculators.policy.ppo_loss, the chapter's one-sample loss; normalised, it is the same with
    Â replaced by (Â − mean) / (std + 1e−8)."""
    rng = np.random.default_rng(seed)
    n = 6
    old = -np.abs(rng.normal(0.7, 0.3, n))
    new = old + rng.normal(0, 0.3, n)
    adv, v, ret, h = (rng.normal(0, 2, n), rng.normal(5, 1, n), rng.normal(5, 1, n),
                      rng.uniform(0.1, 0.7, n))
    for raw in (True, False):
        a = adv if raw else (adv - adv.mean()) / (adv.std() + 1e-8)
        per_sample = [ppo_loss(math.exp(x - y), ai, vi, ri, 0.2, hi, 0.5, 0.01).value("total")
                      for x, y, ai, vi, ri, hi in zip(new, old, a, v, ret, h, strict=True)]
        d = ppo_batch(new.tolist(), old.tolist(), adv.tolist(), v.tolist(), ret.tolist(),
                      h.tolist(), 0.2, 0.5, 0.01, raw=raw)
        assert d.value() == pytest.approx(np.mean(per_sample), rel=1e-12, abs=1e-12), raw


def test_reinforce_returns_are_the_discounted_sums_to_the_episode_end():
    rng = np.random.default_rng(5)
    t, gamma, last = 12, 0.9, 3.5
    rewards = rng.normal(size=t).tolist()
    dones = [0.0] * t
    dones[3] = dones[8] = 1.0
    d = policy_gradient(rewards, [0.0] * t, dones, [0.0] * t, gamma, last)
    for s in range(t):
        total, k = 0.0, s
        while True:
            total += gamma ** (k - s) * rewards[k]
            if dones[k]:
                break
            if k == t - 1:  # the episode runs past the rollout: V(s_T) stands in for the rest
                total += gamma ** (t - s) * last
                break
            k += 1
        assert d.value("returns")[s] == pytest.approx(total, rel=1e-12), s
    values = rng.normal(size=t).tolist()
    logp = (-np.abs(rng.normal(size=t))).tolist()
    d = policy_gradient(rewards, logp, dones, values, gamma, last)
    a = np.array(d.value("returns")) - np.array(values)
    assert d.value() == pytest.approx(-np.mean(np.array(logp) * a), rel=1e-12)


def test_twin_td_and_polyak_by_hand():
    assert twin_td(1, 5, 6, 12, 10, 0.99).value() == pytest.approx((5 - 10.9) ** 2
                                                                    + (6 - 10.9) ** 2)
    assert twin_td(1, 5, 6, 12, 10, 0.99, done=True).value("target") == 1
    target, online, tau = [0.0, 4.0], [1.0, -2.0], 0.05
    for _ in range(30):
        target = list(polyak(target, online, tau).value())
    # after n steps toward a fixed online network: φ′ₙ = φ + (1 − τ)ⁿ(φ′₀ − φ)
    want = [o + 0.95 ** 30 * (t0 - o) for t0, o in zip([0.0, 4.0], online, strict=True)]
    assert target == pytest.approx(want, rel=1e-12)
    assert polyak([3.0], [1.0], 1.0).value() == [1.0] and polyak([3.0], [1.0], 0.0).value() == [3.0]
    assert polyak([3.0], [1.0], 5e-324).value("horizon") == 0.0  # never moves: no ∞ shown


@pytest.mark.parametrize("name", ["cg", "line-search", "ppo-batch", "pg-loss", "twin-td",
                                  "polyak"])
def test_each_is_a_tutor_calc_command(name):
    calc = CALCULATORS[name]
    argv = calc.cli_example(calc.examples[0]).split()[2:]
    out = CliRunner().invoke(app, ["calc", *[a.strip('"') for a in argv], "--plain"])
    assert out.exit_code == 0, out.output
    derivation = calc.run(dict(__import__("calculators.registry", fromlist=["parse_line"])
                               .parse_line(calc.examples[0])[1]))
    assert f"result: {derivation.result.label} = {derivation.result.display}" in out.output
    bad = CliRunner().invoke(app, ["calc", name, "--" + calc.inputs[0].name.replace("_", "-"),
                                   "nan"])
    assert bad.exit_code == 2 and "Traceback" not in bad.output
