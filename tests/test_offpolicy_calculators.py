"""The algorithms' targets and action gradient agree with the pure-Python calculators (`tutor calc`).

The calculators are written independently, in plain floats; each check feeds both the same numbers.
"""

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

from algorithms import ddpg, sac, td3
from algorithms.common.offpolicy import ActionBox
from calculators import action_grad, sac_target, td3_target

CASES = [
    dict(r=1.0, gamma=0.99, q1=10.0, q2=9.0, done=False),
    dict(r=-0.5, gamma=0.9, q1=-3.0, q2=2.5, done=False),
    dict(r=2.0, gamma=0.99, q1=7.0, q2=8.0, done=True),
]


def _f32(x):
    return jnp.asarray([x], jnp.float32)


@pytest.mark.parametrize("case", CASES)
def test_td3_target_matches_calculator(case):
    d = td3_target(**case)
    y = td3.td3_target(_f32(case["r"]), case["gamma"], _f32(float(case["done"])), _f32(case["q1"]),
                       _f32(case["q2"]))
    np.testing.assert_allclose(float(y[0]), d.value("target"), rtol=1e-6)
    # with the twin patch off, the target is DDPG's single-critic target, which the calculator shows too
    y1 = td3.td3_target(_f32(case["r"]), case["gamma"], _f32(float(case["done"])), _f32(case["q1"]),
                        None, twin_critics=False)
    y_ddpg = ddpg.ddpg_target(_f32(case["r"]), case["gamma"], _f32(float(case["done"])), _f32(case["q1"]))
    np.testing.assert_allclose(float(y1[0]), d.value("single_target"), rtol=1e-6)
    np.testing.assert_allclose(float(y_ddpg[0]), d.value("single_target"), rtol=1e-6)


@pytest.mark.parametrize(("mu_next", "z"), [(0.9, 1.5), (0.1, -0.7), (-0.8, -4.0), (0.0, 0.0)])
def test_td3_smoothed_target_action_matches_calculator(mu_next, z):
    d = td3_target(r=0.0, gamma=0.99, q1=1.0, q2=1.0, mu_next=mu_next, noise=0.2, noise_clip=0.5, z=z)
    a = td3.smoothed_target_action(_f32(mu_next), _f32(z), 0.2, 0.5, 1.0, -1.0, 1.0)
    np.testing.assert_allclose(float(a[0]), d.value("target_action"), rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize(("alpha", "logp"), [(0.2, -1.2), (0.05, 0.7)])
def test_sac_target_matches_calculator(case, alpha, logp):
    d = sac_target(alpha=alpha, logp=logp, **case)
    y = sac.sac_target(_f32(case["r"]), case["gamma"], _f32(float(case["done"])), _f32(case["q1"]),
                       _f32(case["q2"]), alpha, _f32(logp))
    np.testing.assert_allclose(float(y[0]), d.value("target"), rtol=1e-6)


QUADRATIC = dict(action=[0.2, -0.1], target=[0.5, 0.3], curvature=[1.0, 2.0], c=0.0, lr=0.1)


def _quadratic_critic(target, curvature, c):
    target, curvature = jnp.asarray(target), jnp.asarray(curvature)

    def q_fn(obs, action):  # Q(s, a) = c − ½ Σᵢ kᵢ (aᵢ − a*ᵢ)², the same for every state
        return c - 0.5 * jnp.sum(curvature * (action - target) ** 2, axis=-1) + 0.0 * obs[..., 0]

    return q_fn


@pytest.mark.parametrize(
    "case",
    [QUADRATIC, dict(action=[0.0, 0.9, -0.4], target=[1.0, -1.0, 0.0], curvature=[0.5, 3.0, 1.0],
                     c=2.0, lr=0.05)],
)
def test_action_gradient_matches_calculator(case):
    d = action_grad(**case)
    q_fn = _quadratic_critic(case["target"], case["curvature"], case["c"])
    action = jnp.asarray([case["action"]], jnp.float32)
    grad = ddpg.action_gradient(q_fn, jnp.zeros((1, 1)), action)
    np.testing.assert_allclose(grad[0], d.value("analytic"), rtol=1e-5)
    np.testing.assert_allclose(grad[0], d.value("finite_difference"), rtol=1e-4)

    # the actor's chain rule with μθ(s) = θ (∇θμ = I): one SGD ascent step lands on next_action
    ascent, _ = ddpg.deterministic_policy_gradient(
        lambda theta, obs: jnp.broadcast_to(theta, (obs.shape[0], theta.shape[0])), q_fn,
        action[0], jnp.zeros((1, 1)),
    )
    descent = -ascent
    updates, _ = optax.sgd(case["lr"]).update(descent, optax.sgd(case["lr"]).init(action[0]))
    theta = optax.apply_updates(action[0], updates)
    np.testing.assert_allclose(theta, d.value("next_action"), rtol=1e-5, atol=1e-6)


def test_deterministic_policy_gradient_is_the_gradient_of_mean_q():
    """The written-out chain rule ∇aQ · ∇θμ equals autodiff of mean Q(s, μθ(s)) through a real MLP."""
    key = jax.random.PRNGKey(0)
    k1, k2, k3 = jax.random.split(key, 3)
    actor = ddpg.init_actor(k1, 3, 2, (16,))
    critic = ddpg.init_critic(k2, 3, 2, (16,))
    obs = jax.random.normal(k3, (8, 3))
    box = ActionBox(low=(-2.0, 0.5), high=(2.0, 1.5))  # scale (2, 0.5), bias (0, 1)

    def mu(theta, s):
        return ddpg.policy(theta, s, box)

    def q_fn(s, a):
        return ddpg.q_value(critic, s, a)

    chain, _ = ddpg.deterministic_policy_gradient(mu, q_fn, actor, obs)
    direct = jax.grad(lambda theta: jnp.mean(q_fn(obs, mu(theta, obs))))(actor)
    for a, b in zip(jax.tree.leaves(chain), jax.tree.leaves(direct), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-6)
