"""Physics checks of the pymunk envs against closed forms and Gymnasium's own CartPole-v1."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import mini_envs  # noqa: F401  (registers the envs)
from mini_envs._fast_step import ENV_VARIABLE
from mini_envs.cartpole import CartPoleContinuousEnv, CartPoleEnv
from mini_envs.reacher import LINK_LENGTHS, LINK_MASSES, MAX_TORQUE, ReacherEnv, mass_matrix


@pytest.fixture(autouse=True, params=["fast", "public"])
def physics_path(request, monkeypatch):
    """Every check here runs on both physics paths: the default fast one and the public pymunk one."""
    monkeypatch.setenv(ENV_VARIABLE, "1" if request.param == "public" else "0")
    return request.param


# --- the analytic cart-pole: the equations CartPole-v1 integrates, solved accurately -------------
G, M_CART, M_POLE, HALF = 9.8, 1.0, 0.1, 0.5
DT = 0.02


def cartpole_derivative(state: np.ndarray, force: float) -> np.ndarray:
    """Florian's cart-pole equations, as in gymnasium/envs/classic_control/cartpole.py."""
    x, x_dot, theta, theta_dot = state
    sin, cos = math.sin(theta), math.cos(theta)
    total = M_CART + M_POLE
    temp = (force + M_POLE * HALF * theta_dot**2 * sin) / total
    theta_acc = (G * sin - cos * temp) / (HALF * (4.0 / 3.0 - M_POLE * cos**2 / total))
    x_acc = temp - M_POLE * HALF * theta_acc * cos / total
    return np.array([x_dot, x_acc, theta_dot, theta_acc])


def rk4_control_step(state: np.ndarray, force: float, substeps: int = 20) -> np.ndarray:
    """One 0.02 s control step with the force held, by classic RK4 (error ~1e-10 here)."""
    h = DT / substeps
    for _ in range(substeps):
        k1 = cartpole_derivative(state, force)
        k2 = cartpole_derivative(state + h / 2 * k1, force)
        k3 = cartpole_derivative(state + h / 2 * k2, force)
        k4 = cartpole_derivative(state + h * k3, force)
        state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return state


def test_reference_equations_are_gymnasiums():
    """Our RK4 reference integrates the same ODE as CartPole-v1: shrink its tau and they meet."""
    gym_env = gym.make("CartPole-v1").unwrapped
    gym_env.reset(seed=0)
    gym_env.kinematics_integrator = "semi-implicit"
    gym_env.tau = DT / 200
    state = np.array([0.1, -0.2, 0.05, 0.3])
    gym_env.state = state.copy()
    for _ in range(200):  # action 1 = +10 N, held for one control step
        gym_env.step(1)
    assert np.allclose(gym_env.state, rk4_control_step(state, 10.0), atol=2e-4)


HORIZON = 25  # control steps (0.5 s) of random ±10 N pushes from CartPole-v1's start distribution,
# or fewer when the episode ends first (random pushes drop the pole in 10-25 steps; past that it
# swings chaotically and any two integrators part ways).
# Tolerance on (x, ẋ, θ, θ̇): 1 cm, 1 cm/s, 0.01 rad (0.6°), 0.01 rad/s. Measured worst over the 20
# trials: 0.0039 m, 0.0001 m/s, 0.0064 rad, 0.0012 rad/s; CartPole-v1's Euler step: 0.018 m,
# 0.0064 m/s, 0.032 rad, 0.14 rad/s.
TOLERANCE = np.array([0.01, 0.01, 0.01, 0.01])


def _worst_errors(trials: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Worst |pymunk - exact| and |CartPole-v1 - exact| over random starts and push sequences."""
    rng = np.random.default_rng(2024)
    ours = CartPoleEnv()
    gym_env = gym.make("CartPole-v1").unwrapped
    gym_env.reset(seed=0)
    worst_ours = np.zeros(4)
    worst_gym = np.zeros(4)
    for _ in range(trials):
        start = rng.uniform(-0.05, 0.05, size=4)
        pushes = rng.integers(0, 2, size=HORIZON)
        ours.reset(options={"state": start})
        gym_env.reset()
        gym_env.state = start.copy()
        exact = start.copy()
        ours_live = gym_live = True
        for push in pushes:  # each env until it ends its episode (pole past 12° or cart past 2.4 m)
            exact = rk4_control_step(exact, 10.0 if push else -10.0)
            if ours_live:
                ours_live = not ours.step(int(push))[2]
                worst_ours = np.maximum(worst_ours, np.abs(np.array(ours.physical_state()) - exact))
            if gym_live:
                gym_live = not gym_env.step(int(push))[2]
                worst_gym = np.maximum(worst_gym, np.abs(np.asarray(gym_env.state) - exact))
    return worst_ours, worst_gym


def test_pymunk_cartpole_matches_the_analytic_equations():
    worst_ours, worst_gym = _worst_errors()
    assert np.all(worst_ours < TOLERANCE), worst_ours
    # and it is closer to the exact solution than CartPole-v1's own explicit Euler, in every component
    assert np.all(worst_ours < worst_gym), (worst_ours, worst_gym)


def test_one_second_near_upright_matches_the_analytic_equations():
    """1 s (50 steps) of LQR-plus-noise forces that keep the pole up, replayed on the exact model.

    Tolerance: 1 cm, 1 cm/s, 0.01 rad, 0.02 rad/s; measured worst 0.0014 m, 0.0006 m/s, 0.0032 rad,
    0.013 rad/s, against 0.0055 m, 0.0089 m/s, 0.048 rad, 0.20 rad/s for explicit Euler at 0.02 s
    (CartPole-v1's scheme). Beyond ~1.5 s the open-loop exact model itself falls away from any
    small difference (the upright pole is unstable, growth rate about 4 /s).
    """
    gains = np.array([-1.0, -2.303, -31.87, -8.175])  # LQR, see the next test
    worst_ours, worst_euler = np.zeros(4), np.zeros(4)
    for seed in range(10):
        env = CartPoleContinuousEnv()
        obs, _ = env.reset(seed=seed)
        exact = euler = np.array(env.physical_state())
        rng = np.random.default_rng(seed)
        for _ in range(50):
            a = float(np.clip(-(gains @ obs) / 10.0 + rng.normal(0.0, 0.3), -1.0, 1.0))
            obs = env.step(np.array([a], dtype=np.float32))[0]
            exact = rk4_control_step(exact, 10.0 * a)
            euler = euler + DT * cartpole_derivative(euler, 10.0 * a)
            worst_ours = np.maximum(worst_ours, np.abs(np.array(env.physical_state()) - exact))
            worst_euler = np.maximum(worst_euler, np.abs(euler - exact))
    assert np.all(worst_ours < np.array([0.01, 0.01, 0.01, 0.02])), worst_ours
    assert np.all(worst_ours < worst_euler), (worst_ours, worst_euler)


def test_lqr_designed_on_the_analytic_model_balances_the_pymunk_pole():
    """Gains from LQR (Q = I, R = 1) on the linearised equations above hold the pole for 500 steps."""
    gains = np.array([-1.0, -2.303, -31.87, -8.175])
    env = gym.make("mini_envs/CartPoleContinuous-v0")
    obs, _ = env.reset(seed=3)
    total = 0.0
    for _ in range(500):
        action = np.clip(-(gains @ obs) / 10.0, -1.0, 1.0).astype(np.float32).reshape(1)
        obs, reward, terminated, truncated, _ = env.step(action)
        total += reward
        if terminated or truncated:
            break
    assert (total, terminated, truncated) == (500.0, False, True)
    assert abs(obs[2]) < 0.01 and abs(obs[0]) < 0.05


def _bang_bang_observations(env: gym.Env, episodes: int, seed: int) -> np.ndarray:
    """Observations under random and under periodic full pushes (which pump the most energy)."""
    seen = []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        seen.append(obs)
        period = 1 + episode % 9
        for t in range(env.spec.max_episode_steps):
            if episode % 2:
                action = env.action_space.sample()
            else:
                sign = 1.0 if (t // period) % 2 else -1.0
                if isinstance(env.action_space, gym.spaces.Discrete):
                    action = int(sign > 0)
                else:
                    action = np.full(env.action_space.shape, sign, dtype=np.float32)
            obs, _, terminated, truncated, _ = env.step(action)
            seen.append(obs)
            if terminated or truncated:
                break
    return np.array(seen)


@pytest.mark.parametrize("env_id", ["mini_envs/CartPole-v0", "mini_envs/Reacher-v0"])
def test_observations_stay_inside_the_finite_bounds(env_id):
    env = gym.make(env_id)
    env.action_space.seed(0)
    seen = _bang_bang_observations(env, episodes=40, seed=0)
    space = env.observation_space
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    assert all(space.contains(obs) for obs in seen)
    # the velocity bounds are not hugging what happens: the largest speed seen is well inside
    speeds = np.abs(seen[:, [1, 3]] if "Cart" in env_id else seen[:, [6, 7]]).max()
    assert speeds < 0.5 * space.high[1 if "Cart" in env_id else 6]


# --- reacher ---------------------------------------------------------------------------------------
def forward_kinematics(q1: float, q2: float) -> np.ndarray:
    l1, l2 = LINK_LENGTHS
    return np.array([l1 * math.cos(q1) + l2 * math.cos(q1 + q2), l1 * math.sin(q1) + l2 * math.sin(q1 + q2)])


def test_fingertip_is_where_forward_kinematics_puts_it():
    env = ReacherEnv()
    obs, _ = env.reset(seed=1)
    rng = np.random.default_rng(1)
    worst = 0.0
    for t in range(300):
        action = np.sign(rng.uniform(-1, 1, 2)) if t % 7 < 4 else np.array([1.0, -1.0])
        obs, _, _, _, info = env.step(action.astype(np.float32))
        q1, q2, _, _ = env.joint_state()
        tip = np.array(env.fingertip())
        worst = max(worst, float(np.linalg.norm(tip - forward_kinematics(q1, q2))))
        # the observation's fingertip - target and distance describe the same point
        assert np.allclose(obs[8:10] + obs[4:6], tip, atol=1e-6)
        assert info["distance"] == pytest.approx(float(np.linalg.norm(tip - env.target)), abs=1e-12)
        assert np.allclose(obs[[0, 2]], [math.cos(q1), math.sin(q1)], atol=1e-6)
    # the pivots are solved iteratively; under full bang-bang torques they open by ~0.1 mm
    assert worst < 5e-4


def test_zero_torque_without_gravity_keeps_a_resting_arm_at_rest():
    env = ReacherEnv()
    env.reset(options={"qpos": (0.7, -1.9), "qvel": (0.0, 0.0), "target": (0.1, 0.1)})
    start = env.joint_state()
    for _ in range(50):
        env.step(np.zeros(2, dtype=np.float32))
    q1, q2, q1_dot, q2_dot = env.joint_state()
    assert abs(q1 - start[0]) < 1e-9 and abs(q2 - start[1]) < 1e-9
    assert abs(q1_dot) < 1e-9 and abs(q2_dot) < 1e-9


def _kinetic_energy(env: ReacherEnv) -> float:
    _, q2, q1_dot, q2_dot = env.joint_state()
    q_dot = np.array([q1_dot, q2_dot])
    return 0.5 * q_dot @ mass_matrix(q2) @ q_dot


def _angular_momentum_about_shoulder(env: ReacherEnv) -> float:
    """Σ I_i ω_i + m_i (r_i × v_i): the pivot at the shoulder can push but exerts no torque about it."""
    total = 0.0
    for body in (env._upper, env._fore):
        r, v = body.position, body.velocity
        total += body.moment * body.angular_velocity + body.mass * (r.x * v.y - r.y * v.x)
    return total


def test_free_arm_conserves_energy_and_angular_momentum():
    """Frictionless joints, no torque, arm spinning at 3 and -5 rad/s for 50 steps (1 s).

    Angular momentum about the shoulder is kept to 1e-4 (measured 3e-5). The energy of Chipmunk's
    semi-implicit Euler oscillates by about ±1.3% at these speeds instead of drifting away: it stays
    within 2% at every step and ends within 1%.
    """
    env = ReacherEnv(joint_damping=0.0)
    env.reset(options={"qpos": (0.3, 1.0), "qvel": (3.0, -5.0), "target": (0.0, 0.1)})
    energy0, momentum0 = _kinetic_energy(env), _angular_momentum_about_shoulder(env)
    for _ in range(50):
        env.step(np.zeros(2, dtype=np.float32))
        assert _kinetic_energy(env) == pytest.approx(energy0, rel=0.02)
        assert _angular_momentum_about_shoulder(env) == pytest.approx(momentum0, rel=1e-4)
    assert _kinetic_energy(env) == pytest.approx(energy0, rel=0.01)


def test_damped_arm_only_loses_energy():
    env = ReacherEnv()
    env.reset(options={"qpos": (0.3, 1.0), "qvel": (3.0, -5.0), "target": (0.0, 0.1)})
    energies = [_kinetic_energy(env)]
    for _ in range(50):
        env.step(np.zeros(2, dtype=np.float32))
        energies.append(_kinetic_energy(env))
    assert all(later <= earlier * (1 + 1e-6) for earlier, later in zip(energies, energies[1:], strict=False))
    assert energies[-1] < 0.5 * energies[0]


def test_motor_torques_accelerate_the_arm_as_the_mass_matrix_says():
    """From rest, q̈ = M(q₂)⁻¹τ: one control step gives q̇ ≈ M⁻¹τ·dt.

    Small torques (2% of the maximum) keep q̇ small, so the Coriolis terms (∝ q̇²) and the change of
    M during the step stay below 0.2%; at full torque the arm reaches 8 rad/s within the step.
    """
    for action, q2 in (((0.02, 0.0), 0.0), ((0.0, -0.02), 1.2), ((0.012, 0.016), -2.0)):
        env = ReacherEnv(joint_damping=0.0)
        env.reset(options={"qpos": (0.4, q2), "qvel": (0.0, 0.0), "target": (0.1, 0.0)})
        env.step(np.array(action, dtype=np.float32))
        _, _, q1_dot, q2_dot = env.joint_state()
        expected = np.linalg.solve(mass_matrix(q2), MAX_TORQUE * np.array(action)) * 0.02
        assert np.allclose([q1_dot, q2_dot], expected, rtol=0.01, atol=0.01 * np.abs(expected).max())


def test_mass_matrix_matches_the_bodies_kinetic_energy():
    """½q̇ᵀMq̇ from the closed form equals Σ ½m v² + ½I ω² summed over pymunk's bodies."""
    env = ReacherEnv()
    env.reset(options={"qpos": (0.2, 2.1), "qvel": (1.5, -0.7), "target": (0.0, 0.1)})
    from_bodies = sum(
        0.5 * body.mass * body.velocity.length_squared + 0.5 * body.moment * body.angular_velocity**2
        for body in (env._upper, env._fore)
    )
    assert _kinetic_energy(env) == pytest.approx(from_bodies, rel=1e-9)
    assert env._upper.mass == LINK_MASSES[0] and env._fore.mass == LINK_MASSES[1]


def test_cartpole_joints_hold_to_a_fraction_of_a_millimetre():
    """The pivot stays on the cart and the cart on the track, up to the solver's drift (< 0.2 mm)."""
    env = CartPoleEnv()
    rng = np.random.default_rng(0)
    worst = 0.0
    for seed in range(40):
        env.reset(seed=seed)
        terminated = False
        while not terminated:
            terminated = env.step(int(rng.integers(2)))[2]
            pivot = env._pole.local_to_world((0.0, -0.5))
            cart = env._cart.position
            worst = max(worst, math.hypot(pivot.x - cart.x, pivot.y - cart.y), abs(cart.y))
    assert worst < 2e-4
