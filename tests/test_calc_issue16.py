"""The calculators issue 16 adds, against closed forms and numerical checks: a step on a curved
return, samples against seconds, PPO's whole loss, a minibatch's clip fraction and KL estimate, the
tanh-squashed log-density and α's own step."""

import math

import pytest

import calculators as calc


@pytest.mark.parametrize(("alpha", "h"), [(0.1, 1.0), (0.5, 2.0), (1.0, 2.0), (1.5, 2.0), (0.3, 8.0)])
def test_a_step_on_a_curved_return(alpha, h):
    g = (1.5, -0.5)
    d = calc.first_order_step(g, alpha, h)
    g2 = 1.5 ** 2 + 0.5 ** 2

    def j(a):  # J(θ + αg) − J(θ), the curved return along g
        return a * g2 - 0.5 * h * a * a * g2

    assert d.value("promised") == pytest.approx(alpha * g2)
    assert d.value("true") == pytest.approx(j(alpha))
    # the best α and the last α that gains, found numerically on a fine grid
    grid = [i / 10000 for i in range(1, 40000)]
    assert d.value("best_alpha") == pytest.approx(max(grid, key=j), abs=2e-4)
    assert d.value("zero_alpha") == pytest.approx(max(a for a in grid if j(a) > 0), abs=2e-4)
    assert (d.value("verdict") == "worse than before") == (j(alpha) <= 0)


def test_race_and_replay_use():
    d = calc.race(2_000_000, 10_000, 200_000, 100, "PPO", "SAC")
    assert d.value("time_a") == 200 and d.value("time_b") == 2000
    assert d.value("faster") == "PPO" and d.value("speedup") == pytest.approx(10)
    r = calc.replay_use(1, 256, 10)
    assert r.value("replay_uses") == 256 and r.value("ratio") == pytest.approx(25.6)
    assert calc.robot_time(100_000, 0.1).value("hours") == pytest.approx(10_000 / 3600)


def test_replay_use_matches_a_simulated_buffer():
    """A FIFO buffer of N, U draws of B per step: the mean uses of a transition that lived its
    whole N steps in the buffer is U·B, whatever N is."""
    import random

    rng = random.Random(0)
    n, u, b, steps = 200, 2, 16, 3000
    uses = [0] * steps
    for t in range(steps):
        live = range(max(0, t - n + 1), t + 1)
        for _ in range(u * b):
            uses[rng.choice(live)] += 1
    whole = uses[n:steps - n]
    assert sum(whole) / len(whole) == pytest.approx(calc.replay_use(u, b, 4).value(), rel=0.03)


def test_ppo_loss_is_its_three_terms():
    d = calc.ppo_loss(1.5, 2.0, 0.8, 1.2, 0.2, entropy=0.6, vf_coef=0.5, ent_coef=0.01)
    assert d.value("l_clip") == pytest.approx(2.4)
    assert d.value("value_loss") == pytest.approx(0.5 * 0.4 ** 2)
    assert d.value("total") == pytest.approx(-2.4 + 0.5 * 0.08 - 0.01 * 0.6)
    with pytest.raises(calc.CalcInputError, match="vf_coef"):
        calc.ppo_loss(1.0, 1.0, 0.0, 0.0, vf_coef=-1)


def test_ratio_batch_clip_fraction_and_kl_estimate():
    rs = [0.7, 0.95, 1.1, 1.35, 1.2]
    d = calc.ratio_batch(rs, 0.2, target_kl=0.02)
    assert d.value("clip_fraction") == pytest.approx(2 / 5)  # 1.2 sits on the edge: inside
    assert d.value("approx_kl") == pytest.approx(sum((r - 1) - math.log(r) for r in rs) / 5)
    assert d.value("stop") is (d.value("approx_kl") > 0.02)
    # each term is ≥ 0, and near r = 1 it is ½(r − 1)² to leading order (no cancellation)
    tiny = calc.ratio_batch([1 + 1e-9], 0.2).value("approx_kl")
    assert tiny == pytest.approx(0.5e-18, rel=1e-6)
    # the estimator is unbiased for KL(πold‖πnew) when a ~ πold: exact expectation over 2 actions
    old, new = [0.7, 0.3], [0.5, 0.5]
    expected = sum(p * ((q / p - 1) - math.log(q / p)) for p, q in zip(old, new, strict=True))
    assert expected == pytest.approx(calc.kl(old, new).value("kl_pq"))


def test_squashed_log_density_integrates_to_one_and_matches_a_change_of_variables():
    mu, sigma = 0.5, 0.8
    # ∫ π(a) da over (−1, 1) with a = tanh(u): midpoint rule in u, da = (1 − tanh²u) du
    h, total = 5e-3, 0.0
    for i in range(-1600, 1600):
        u = (i + 0.5) * h
        total += math.exp(calc.squash(u, mu, sigma).value("log_pi")) * (1 - math.tanh(u) ** 2) * h
    assert total == pytest.approx(1.0, abs=1e-4)
    # far out, where tanh u rounds to 1, the log stays finite
    far = calc.squash(30.0, 0.0, 1.0)
    assert math.isfinite(far.value("log_pi")) and far.value("log_jacobian") == pytest.approx(
        2 * (math.log(2) - 30), rel=1e-12)


def test_alpha_step_descends_its_loss():
    for alpha, logp, dim in [(0.2, 0.4, 1), (0.5, -3.0, 2), (1.0, -1.0, 1), (0.05, 2.0, 6)]:
        d = calc.alpha_step(alpha, logp, dim, lr=0.1)

        def loss(log_alpha, logp=logp, dim=dim):
            return -log_alpha * (logp - dim)

        la = math.log(alpha)
        numeric = (loss(la + 1e-6) - loss(la - 1e-6)) / 2e-6
        assert d.value("grad") == pytest.approx(numeric, rel=1e-6, abs=1e-9)
        assert d.value("new_alpha") == pytest.approx(math.exp(la - 0.1 * numeric))
        entropy, target = -logp, -dim
        assert d.value("direction") == ("rises" if entropy < target else "falls")
    with pytest.raises(calc.CalcInputError, match="dim"):
        calc.alpha_step(0.2, 0.0, 1.5)
