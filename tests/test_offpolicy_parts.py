"""Polyak averaging and the tanh-squashed Gaussian, checked against closed forms."""

import math

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from algorithms.common import squashed
from algorithms.common.polyak import polyak_update


def _tree(seed):
    k1, k2 = jax.random.split(jax.random.PRNGKey(seed))
    return {"w": jax.random.normal(k1, (3, 2)), "layers": [{"b": jax.random.normal(k2, (2,))}]}


def test_polyak_tau_one_copies_and_tau_zero_keeps():
    target, online = _tree(0), _tree(1)
    copied = polyak_update(target, online, 1.0)
    kept = polyak_update(target, online, 0.0)
    for a, b in zip(jax.tree.leaves(copied), jax.tree.leaves(online), strict=True):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(jax.tree.leaves(kept), jax.tree.leaves(target), strict=True):
        np.testing.assert_array_equal(a, b)


def test_polyak_small_tau_is_a_convex_combination():
    target, online = _tree(0), _tree(1)
    mixed = polyak_update(target, online, 0.25)
    np.testing.assert_allclose(mixed["w"], 0.25 * online["w"] + 0.75 * target["w"], rtol=1e-6)


@settings(max_examples=15, deadline=None)
@given(
    mean=st.floats(-2.0, 2.0),
    log_std=st.floats(-1.5, 0.7),
    t=st.floats(-0.95, 0.95),
)
def test_squashed_density_integrates_to_the_gaussian_cdf(mean, log_std, t):
    """∫_lo^t π(a) da must equal P(lo < tanh u ≤ t) = Φ(z(t)) − Φ(z(lo)), z(a) = (atanh a − μ)/σ:
    change of variables, on an interval just inside (−1, t]."""

    def density(a):
        lp = squashed.log_prob(jnp.asarray(a[:, None]), jnp.float32(mean), jnp.float32(log_std))
        return np.exp(np.asarray(lp, dtype=np.float64))

    def cdf(a):
        z = (math.atanh(a) - mean) / math.exp(log_std)
        return 0.5 * (1.0 + math.erf(z / math.sqrt(2.0)))

    # with a wide σ the density piles up against −1 (μ = −2, σ = 2: π(a) ≈ 3000 at −1 + 1e−6), so
    # the trapezoid's points are spread evenly in atanh a, which crowds them where it is steep,
    # and the mass below the interval's start is left out of the expected value, not assumed 0
    lo = -1 + 1e-6
    a = np.tanh(np.linspace(math.atanh(lo), math.atanh(t), 20_001))
    mass = np.trapezoid(density(a), a)
    assert abs(mass - (cdf(t) - cdf(lo))) < 1e-4  # the worst over a grid of the ranges: 7e−7


def test_scaled_squashed_density_has_unit_mass_in_two_dimensions():
    """a = bias + scale·tanh(u) on the Box [-2, 2] × [0, 1]: the 2-d density integrates to 1."""
    scale, bias = jnp.array([2.0, 0.5]), jnp.array([0.0, 0.5])
    mean, log_std = jnp.array([0.3, -0.4]), jnp.array([-0.2, 0.1])
    n = 801
    x = np.linspace(-2 + 1e-5, 2 - 1e-5, n)
    y = np.linspace(1e-5, 1 - 1e-5, n)
    grid = np.stack(np.meshgrid(x, y, indexing="ij"), axis=-1).reshape(-1, 2)
    dens = np.exp(np.asarray(squashed.log_prob(jnp.asarray(grid), mean, log_std, scale, bias)))
    mass = np.trapezoid(np.trapezoid(dens.reshape(n, n), y, axis=1), x)
    assert abs(mass - 1.0) < 5e-3


def test_sample_log_prob_agrees_with_log_prob_of_the_action():
    key = jax.random.PRNGKey(0)
    mean, log_std = jnp.array([[0.5, -1.0]] * 512), jnp.array([[-0.5, 0.0]] * 512)
    a, lp = squashed.sample(key, mean, log_std, scale=3.0, bias=1.0)
    assert float(jnp.max(jnp.abs(a - 1.0))) <= 3.0
    lp_again = squashed.log_prob(a, mean, log_std, scale=3.0, bias=1.0)
    keep = jnp.max(jnp.abs((a - 1.0) / 3.0), axis=-1) < 0.999  # atanh is ill-conditioned at ±1
    np.testing.assert_allclose(lp[keep], lp_again[keep], atol=2e-3)


def test_tanh_correction_stays_finite_where_tanh_saturates():
    u = jnp.array([[30.0, -30.0]])
    lp = squashed.log_prob_from_pre_tanh(u, jnp.zeros((1, 2)), jnp.zeros((1, 2)))
    assert bool(jnp.isfinite(lp).all())
    # log(1 − tanh²u) → log 4 − 2|u| for large |u|
    np.testing.assert_allclose(squashed.log_det_tanh_jacobian(u), 2 * (math.log(4) - 60.0), rtol=1e-5)
