"""The calculators the code labs check against: KL from log-probabilities, the squashed
Gaussian's log-probability, and GAE across episode ends, each against an independent source."""

import math

import numpy as np
import pytest

import calculators as calc
from calculators.information import log1m_tanh_squared


def test_kl_from_log_probabilities_matches_the_probability_form():
    p, q = [0.5, 0.5], [0.9, 0.1]
    from_logs = calc.categorical_kl_logp([math.log(x) for x in p], [math.log(x) for x in q])
    assert from_logs == pytest.approx(calc.kl(p, q).value("kl_pq"), rel=1e-12)
    assert from_logs == pytest.approx(0.5 * math.log(0.5 / 0.9) + 0.5 * math.log(0.5 / 0.1))


def test_kl_from_log_probabilities_keeps_tiny_terms_and_the_conventions():
    # p2 = e^-800 underflows to 0 as a float; its term e^-800·(−800 − ln q2) is below any float too
    assert calc.categorical_kl_logp([0.0, -800.0], [math.log(0.5), math.log(0.5)]) == (
        pytest.approx(math.log(2)))
    assert calc.categorical_kl_logp([0.0, -math.inf], [math.log(0.3), math.log(0.7)]) == (
        pytest.approx(-math.log(0.3)))
    assert calc.categorical_kl_logp([math.log(0.3), math.log(0.7)], [0.0, -math.inf]) == math.inf


def _density_by_differences(a, mu, sigma, h=1e-6):
    """π(a) as the slope of P(tanh u ≤ a) = Φ((atanh a − μ)/σ), by central differences."""
    def cdf(x):
        return 0.5 * (1 + math.erf((math.atanh(x) - mu) / (sigma * math.sqrt(2))))
    return (cdf(a + h) - cdf(a - h)) / (2 * h)


@pytest.mark.parametrize(("u", "mu", "sigma"), [(0.3, 0.0, 1.0), (-1.2, 0.5, 0.4), (2.0, 1.5, 0.8)])
def test_squashed_log_prob_is_the_density_of_tanh_u(u, mu, sigma):
    got = calc.squashed_gaussian_log_prob([u], [mu], [math.log(sigma)])
    assert got == pytest.approx(math.log(_density_by_differences(math.tanh(u), mu, sigma)),
                                rel=1e-5)


def test_squashed_log_prob_sums_dimensions_and_stays_finite_far_out():
    one = calc.squashed_gaussian_log_prob([0.3], [0.1], [-0.5])
    two = calc.squashed_gaussian_log_prob([0.3, -0.7], [0.1, 0.2], [-0.5, 0.1])
    assert two == pytest.approx(one + calc.squashed_gaussian_log_prob([-0.7], [0.2], [0.1]))
    # tanh(20) is 1 in floats, so ln(1 − tanh²) done naively is −∞; the stable form is −4·20 + …
    assert log1m_tanh_squared(20.0) == pytest.approx(2 * (math.log(2) - 20), rel=1e-12)
    assert math.isfinite(calc.squashed_gaussian_log_prob([20.0], [0.0], [0.0]))
    assert log1m_tanh_squared(0.4) == pytest.approx(math.log(1 - math.tanh(0.4) ** 2), rel=1e-12)


def test_gae_across_episode_ends():
    rewards, values = [1.0, 0.0, 1.0], [0.5, 0.4, 0.3]
    gamma, lam = 0.99, 0.95
    # no ends: the one-trajectory GAE with V(s3) = 0.2
    _, plain = calc.gae(rewards, values, gamma, lam, last_value=0.2)
    _, same = calc.gae_episodes(rewards, values, [0.4, 0.3, 0.2], [0, 0, 0], [0, 0, 0], gamma, lam)
    assert same == pytest.approx(plain, rel=1e-12)
    # termination after step 1: steps 0-1 are a finished episode (Â1 = r1 − V(s1)), step 2 a new one
    _, ended = calc.gae_episodes(rewards, values, [0.4, 9.0, 0.2], [0, 1, 0], [0, 0, 0], gamma, lam)
    a2 = 1.0 + gamma * 0.2 - 0.3
    a1 = 0.0 - 0.4
    a0 = (1.0 + gamma * 0.4 - 0.5) + gamma * lam * a1
    assert ended == pytest.approx([a0, a1, a2], rel=1e-12)
    # truncation after step 1: bootstrap from V = 9 of the cut state, but do not carry Â2 back
    _, cut = calc.gae_episodes(rewards, values, [0.4, 9.0, 0.2], [0, 0, 0], [0, 1, 0], gamma, lam)
    b1 = 0.0 + gamma * 9.0 - 0.4
    assert cut == pytest.approx([(1.0 + gamma * 0.4 - 0.5) + gamma * lam * b1, b1, a2], rel=1e-12)


def test_gae_episodes_agrees_with_numpy_on_random_rollouts():
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = int(rng.integers(1, 12))
        r, v, nv = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
        term, trunc = rng.random(n) < 0.2, rng.random(n) < 0.2
        gamma, lam = rng.random(), rng.random()
        delta = r + gamma * (1 - term) * nv - v
        adv, running = np.zeros(n), 0.0
        for t in range(n - 1, -1, -1):
            running = delta[t] + gamma * lam * (1 - term[t]) * (1 - trunc[t]) * running
            adv[t] = running
        _, got = calc.gae_episodes(r.tolist(), v.tolist(), nv.tolist(), term.astype(float).tolist(),
                                   trunc.astype(float).tolist(), gamma, lam)
        assert got == pytest.approx(adv.tolist(), rel=1e-9, abs=1e-12)
