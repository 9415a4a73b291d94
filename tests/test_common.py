"""The shared on-policy parts, each against an independent source: a closed form, numpy, a brute-force
sum, jax.hessian, or the calculators the chapters use."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.flatten_util import ravel_pytree

import calculators
from algorithms.common import distributions as D
from algorithms.common import policy as pi
from algorithms.common.cg import conjugate_gradient
from algorithms.common.fisher import fisher_vector_product
from algorithms.common.gae import gae, reward_to_go
from algorithms.common.linesearch import backtracking_line_search
from algorithms.common.mlp import apply_mlp, init_mlp
from algorithms.common.normalize import RewardScaler, RunningMeanStd
from algorithms.common.params_io import flatten_params, unflatten_params


# --- MLP ------------------------------------------------------------------------------------------
def test_mlp_shapes_and_forward_pass_match_a_hand_computation():
    params = init_mlp(jax.random.PRNGKey(0), [3, 5, 2])
    assert [p["w"].shape for p in params] == [(3, 5), (5, 2)]
    x = np.array([[0.1, -0.2, 0.3]], np.float32)
    w0, b0, w1, b1 = (np.asarray(params[i][k]) for i in (0, 1) for k in ("w", "b"))
    expected = np.tanh(x @ w0 + b0) @ w1 + b1
    np.testing.assert_allclose(apply_mlp(params, x), expected, rtol=1e-5, atol=1e-6)


def test_mlp_init_is_seeded_and_orthogonal():
    a = init_mlp(jax.random.PRNGKey(1), [4, 4, 1], hidden_scale=1.0)
    b = init_mlp(jax.random.PRNGKey(1), [4, 4, 1], hidden_scale=1.0)
    np.testing.assert_array_equal(a[0]["w"], b[0]["w"])
    w = np.asarray(a[0]["w"])
    np.testing.assert_allclose(w.T @ w, np.eye(4), atol=1e-5)


@pytest.mark.parametrize("discrete", [True, False])
def test_host_acting_path_matches_the_jax_distribution_and_value(discrete):
    # the rollout acts with numpy copies of the params; the update recomputes the same in JAX
    spec = pi.ActionSpec(True, 3) if discrete else pi.ActionSpec(False, 2, (-1.0, -1.0), (1.0, 1.0))
    rng = np.random.default_rng(3)
    params = {
        "policy": pi.init_policy(rng, 5, spec, (16, 16), init_log_std=-0.3),
        "value": pi.init_value(rng, 5, (16, 16)),
    }
    obs = rng.normal(size=(7, 5)).astype(np.float32)
    host = jax.device_get(params)
    on_host = pi.host_distribution(host["policy"], obs, spec)
    on_device = pi.distribution(params["policy"], jnp.asarray(obs), spec)
    assert isinstance(on_host[0], np.ndarray) and len(on_host) == len(on_device)
    for h, d in zip(on_host, on_device, strict=True):
        np.testing.assert_allclose(h, d, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(
        pi.host_value(host, obs), pi.value(params["value"], jnp.asarray(obs)), rtol=1e-5, atol=1e-6
    )


def test_categorical_log_prob_entropy_kl_match_numpy():
    logits = np.array([[1.0, 0.0, -1.0], [0.3, 0.3, 2.0]], np.float32)
    other = np.array([[0.0, 0.5, 0.0], [1.0, -1.0, 0.0]], np.float32)
    p = np.exp(logits) / np.exp(logits).sum(-1, keepdims=True)
    q = np.exp(other) / np.exp(other).sum(-1, keepdims=True)
    actions = np.array([2, 0])
    np.testing.assert_allclose(
        D.categorical_log_prob(logits, actions), np.log(p[[0, 1], actions]), rtol=1e-5
    )
    np.testing.assert_allclose(D.categorical_entropy(logits), -(p * np.log(p)).sum(-1), rtol=1e-5)
    np.testing.assert_allclose(
        D.categorical_kl(logits, other), (p * np.log(p / q)).sum(-1), rtol=1e-5
    )


def test_gaussian_log_prob_is_a_product_of_1d_densities():
    mean = np.array([0.5, -1.0], np.float32)
    log_std = np.array([0.0, math.log(2.0)], np.float32)
    a = np.array([1.0, 0.0], np.float32)
    densities = [
        math.exp(-0.5 * ((a[i] - mean[i]) / math.exp(log_std[i])) ** 2)
        / (math.exp(log_std[i]) * math.sqrt(2 * math.pi))
        for i in range(2)
    ]
    assert float(D.gaussian_log_prob(mean, log_std, a)) == pytest.approx(
        math.log(densities[0] * densities[1]), rel=1e-5
    )


def test_gaussian_entropy_and_kl_match_closed_forms_and_monte_carlo():
    mean_p, log_std_p = np.array([0.0]), np.array([0.0])
    mean_q, log_std_q = np.array([1.0]), np.array([math.log(2.0)])
    # 1-D closed forms: H = ½ log(2πe σ²); KL = log(σq/σp) + (σp² + Δμ²)/(2σq²) − ½
    assert float(D.gaussian_entropy(mean_p, log_std_p)) == pytest.approx(
        0.5 * math.log(2 * math.pi * math.e), rel=1e-6
    )
    closed = math.log(2.0) + (1.0 + 1.0) / (2 * 4.0) - 0.5
    assert float(D.gaussian_kl(mean_p, log_std_p, mean_q, log_std_q)) == pytest.approx(closed, rel=1e-5)
    spec = pi.ActionSpec(discrete=False, n=1)
    samples = pi.sample_on_host(np.random.default_rng(0), (np.zeros((200_000, 1)), np.zeros(1)), spec)
    mc = jnp.mean(
        D.gaussian_log_prob(mean_p, log_std_p, samples) - D.gaussian_log_prob(mean_q, log_std_q, samples)
    )
    assert float(mc) == pytest.approx(closed, abs=0.01)


# --- GAE and reward-to-go, against the calculators -------------------------------------------------
@pytest.mark.parametrize(
    "rewards, values, gamma, lam, last_value",
    [
        ([1.0, 1.0, 1.0], [0.5, 0.4, 0.3], 0.99, 0.95, 0.0),
        ([0.0, 2.0, -1.0, 0.5, 1.0], [0.1, -0.3, 0.7, 0.2, 0.0], 0.9, 0.8, 1.5),
        ([1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0], 1.0, 1.0, 0.0),
    ],
)
def test_gae_matches_tutor_calc_returns(rewards, values, gamma, lam, last_value):
    d = calculators.returns(
        rewards=rewards, values=values, gamma=gamma, lam=lam, last_value=last_value
    )
    n = len(rewards)
    adv, ret = gae(
        jnp.asarray(rewards, jnp.float32), jnp.asarray(values, jnp.float32),
        jnp.zeros(n), jnp.asarray(last_value, jnp.float32), gamma, lam,
    )
    np.testing.assert_allclose(adv, d.value("advantages"), rtol=1e-5, atol=1e-5)
    # our value targets are the λ-returns Â_t + V(s_t)
    np.testing.assert_allclose(ret, np.add(d.value("advantages"), values), rtol=1e-5, atol=1e-5)
    # the calculator's returns are the discounted reward-to-go, bootstrapped with last_value
    rtg = reward_to_go(
        jnp.asarray(rewards, jnp.float32), jnp.zeros(n), jnp.asarray(last_value, jnp.float32), gamma
    )
    np.testing.assert_allclose(rtg, d.value("returns"), rtol=1e-5, atol=1e-5)


def test_gae_does_not_bootstrap_across_an_episode_end():
    # two episodes in one rollout = two separate calculator runs (the first ends with V = 0)
    r1, v1, r2, v2 = [1.0, 2.0], [0.5, 0.2], [0.5, 1.0, 0.0], [0.3, 0.1, 0.4]
    first = calculators.returns(rewards=r1, values=v1, gamma=0.9, lam=0.7, last_value=0.0)
    second = calculators.returns(rewards=r2, values=v2, gamma=0.9, lam=0.7, last_value=0.8)
    adv, _ = gae(
        jnp.asarray(r1 + r2), jnp.asarray(v1 + v2), jnp.asarray([0.0, 1.0, 0.0, 0.0, 0.0]),
        jnp.asarray(0.8), 0.9, 0.7,
    )
    expected = list(first.value("advantages")) + list(second.value("advantages"))
    np.testing.assert_allclose(adv, expected, rtol=1e-5, atol=1e-5)


def test_gae_works_on_many_envs_at_once():
    rng = np.random.default_rng(0)
    rewards, values = rng.normal(size=(6, 3)), rng.normal(size=(6, 3))
    last = rng.normal(size=3)
    adv, _ = gae(jnp.asarray(rewards), jnp.asarray(values), jnp.zeros((6, 3)), jnp.asarray(last), 0.95, 0.9)
    for j in range(3):
        d = calculators.returns(
            rewards=rewards[:, j].tolist(), values=values[:, j].tolist(), gamma=0.95, lam=0.9,
            last_value=float(last[j]),
        )
        np.testing.assert_allclose(adv[:, j], d.value("advantages"), rtol=1e-4, atol=1e-5)


def test_reward_to_go_is_the_discounted_sum_within_each_episode():
    rewards = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    dones = np.array([0.0, 0.0, 1.0, 0.0, 0.0])
    gamma, last_value = 0.9, 10.0
    expected = [
        1 + 0.9 * 2 + 0.81 * 3, 2 + 0.9 * 3, 3.0,
        4 + 0.9 * 5 + 0.81 * last_value, 5 + 0.9 * last_value,
    ]
    out = reward_to_go(jnp.asarray(rewards), jnp.asarray(dones), jnp.asarray(last_value), gamma)
    np.testing.assert_allclose(out, expected, rtol=1e-5)


# --- conjugate gradient and line search -------------------------------------------------------------
def test_conjugate_gradient_solves_a_known_spd_system():
    rng = np.random.default_rng(0)
    m = rng.normal(size=(6, 6))
    a = m @ m.T + 6 * np.eye(6)
    b = rng.normal(size=6)
    x = conjugate_gradient(lambda v: jnp.asarray(a) @ v, jnp.asarray(b), iters=6)
    np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-4, atol=1e-5)


def test_conjugate_gradient_stops_early_on_an_exact_solution():
    a = jnp.diag(jnp.array([2.0, 3.0]))
    x = conjugate_gradient(lambda v: a @ v, jnp.array([2.0, 0.0]), iters=10)
    np.testing.assert_allclose(x, [1.0, 0.0], atol=1e-6)


def test_line_search_takes_the_first_acceptable_fraction():
    x, step = jnp.zeros(2), jnp.array([4.0, 0.0])
    # accept only if the candidate's first coordinate is ≤ 1: 4, 2, 1 → two backtracks
    x_new, backtracks, accepted = backtracking_line_search(lambda c: c[0] <= 1.0, x, step, 10, 0.5)
    assert bool(accepted) and int(backtracks) == 2
    np.testing.assert_allclose(x_new, [1.0, 0.0])
    x_same, backtracks, accepted = backtracking_line_search(lambda c: c[0] < 0.0, x, step, 5, 0.5)
    assert not bool(accepted) and int(backtracks) == 5
    np.testing.assert_array_equal(x_same, x)


# --- Fisher-vector products ---------------------------------------------------------------------------
@pytest.mark.parametrize("discrete", [True, False])
def test_fisher_vector_product_equals_the_hessian_of_the_kl(discrete):
    spec = pi.ActionSpec(discrete=True, n=3) if discrete else pi.ActionSpec(False, 2, (-1, -1), (1, 1))
    params = pi.init_policy(jax.random.PRNGKey(0), 2, spec, (4,), init_log_std=-0.3)
    # a larger last layer so the policy is not uniform (where F is degenerate)
    params["net"][-1]["w"] = params["net"][-1]["w"] * 100.0
    obs = jax.random.normal(jax.random.PRNGKey(1), (7, 2))
    theta, unravel = ravel_pytree(params)
    old = jax.lax.stop_gradient(pi.distribution(params, obs, spec))

    def mean_kl(t):
        return jnp.mean(pi.kl(old, pi.distribution(unravel(t), obs, spec), spec))

    hessian = jax.jit(jax.hessian(mean_kl))(theta)
    fvp = jax.jit(lambda v, damping: fisher_vector_product(mean_kl, theta, damping)(v))
    vs = jax.random.normal(jax.random.PRNGKey(10), (3, theta.size))
    for v in vs:
        np.testing.assert_allclose(fvp(v, 0.0), hessian @ v, rtol=1e-3, atol=1e-5)
    np.testing.assert_allclose(fvp(vs[0], 0.1), hessian @ vs[0] + 0.1 * vs[0], rtol=1e-3, atol=1e-5)


def test_natural_step_meets_the_quadratic_kl_budget():
    from algorithms.npg import natural_step

    spec = pi.ActionSpec(discrete=True, n=2)
    params = pi.init_policy(jax.random.PRNGKey(3), 3, spec, (5,))
    obs = jax.random.normal(jax.random.PRNGKey(4), (16, 3))
    actions = jnp.arange(16) % 2
    adv = jax.random.normal(jax.random.PRNGKey(5), (16,))
    theta, unravel = ravel_pytree(params)
    old = jax.lax.stop_gradient(pi.distribution(params, obs, spec))
    old_logp = pi.log_prob(old, actions, spec)

    def surrogate(t):
        dist = pi.distribution(unravel(t), obs, spec)
        return jnp.mean(jnp.exp(pi.log_prob(dist, actions, spec) - old_logp) * adv)

    def mean_kl(t):
        return jnp.mean(pi.kl(old, pi.distribution(unravel(t), obs, spec), spec))

    step = jax.jit(
        lambda t: natural_step(surrogate, mean_kl, t, delta=0.01, cg_iters=20, damping=0.05)[0]
    )(theta)
    f = jax.jit(jax.hessian(mean_kl))(theta) + 0.05 * jnp.eye(theta.size)
    # ½ΔᵀFΔ = δ with F the (damped) Fisher matrix
    assert float(0.5 * step @ f @ step) == pytest.approx(0.01, rel=1e-3)


# --- normalisation and parameter files -------------------------------------------------------------
def test_running_mean_std_matches_numpy_over_all_batches():
    rng = np.random.default_rng(0)
    batches = [rng.normal(3.0, 2.0, size=(n, 2)) for n in (5, 17, 40)]
    rms = RunningMeanStd((2,))
    for b in batches:
        rms.update(b)
    everything = np.concatenate(batches)
    np.testing.assert_allclose(rms.mean, everything.mean(0), rtol=1e-4)
    np.testing.assert_allclose(rms.var, everything.var(0), rtol=1e-4)


def test_reward_scaler_divides_by_the_std_of_every_discounted_return_so_far():
    # by hand: G ← γG + r per env, restarted after each episode's end; each step's rewards are
    # divided by √Var of every G up to and including that step
    rng = np.random.default_rng(1)
    gamma, steps, n = 0.9, 30, 3
    rewards = rng.normal(-0.2, 0.1, size=(steps, n))
    dones = rng.uniform(size=(steps, n)) < 0.15
    scaler = RewardScaler(n, gamma)
    g, seen = np.zeros(n), []
    for t, (r, d) in enumerate(zip(rewards, dones, strict=True)):
        g = gamma * g + r
        seen.extend(g)
        scaled = scaler(r, d)
        if t >= 2:  # by then the statistics' prior (variance 1 with weight 1e-4) no longer shows
            np.testing.assert_allclose(scaled, r / np.sqrt(np.var(seen)), rtol=2e-3)
        g = np.where(d, 0.0, g)
    # only the scale changes: signs and zeros stay
    assert np.all(np.sign(scaler(np.array([-1.0, 0.0, 2.0]), np.zeros(3, bool))) == [-1, 0, 1])


@pytest.mark.parametrize("floor", [None, -1.0])
def test_the_log_std_floor_holds_sigma_on_both_acting_paths_and_stops_its_gradient_below(floor):
    spec = pi.with_log_std_floor(pi.ActionSpec(False, 2, (-1.0, -1.0), (1.0, 1.0)), floor)
    assert spec.log_std_floor == floor
    assert pi.with_log_std_floor(pi.ActionSpec(True, 3), -1.0).log_std_floor is None  # logits
    rng = np.random.default_rng(0)
    params = pi.init_policy(rng, 3, spec, (8,))
    params["log_std"] = jnp.array([-2.5, 0.5], jnp.float32)  # one below the floor, one above
    obs = rng.normal(size=(4, 3)).astype(np.float32)
    expected = [-2.5 if floor is None else floor, 0.5]
    device = pi.distribution(params, jnp.asarray(obs), spec)[1]
    host = pi.host_distribution(jax.device_get(params), obs, spec)[1]
    np.testing.assert_allclose(device, np.broadcast_to(expected, (4, 2)))
    np.testing.assert_allclose(host, np.broadcast_to(expected, (4, 2)))
    grad = jax.grad(lambda p: pi.entropy(pi.distribution(p, jnp.asarray(obs), spec), spec).sum())(params)
    # ∂H/∂log σ = 1 per state and dimension, except where the floor holds log σ
    np.testing.assert_allclose(grad["log_std"], [4.0 if floor is None else 0.0, 4.0])


def test_params_round_trip_through_flat_names():
    tree = {"policy": {"net": init_mlp(jax.random.PRNGKey(0), [2, 3, 1]), "log_std": np.zeros(1)}}
    flat = flatten_params(jax.device_get(tree))
    assert "policy/net/1/w" in flat
    back = unflatten_params(flat)
    assert isinstance(back["policy"]["net"], list) and len(back["policy"]["net"]) == 2
    np.testing.assert_array_equal(back["policy"]["net"][0]["w"], tree["policy"]["net"][0]["w"])
