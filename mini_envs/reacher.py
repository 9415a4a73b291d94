"""The pymunk reacher: a planar two-link arm that moves its fingertip to a target, behind the Gymnasium API.

`ReacherEnv` (`mini_envs/Reacher-v0`). The arm lies flat (seen from above, no gravity): link 1 is
0.1 m from the shoulder to the elbow, link 2 is 0.11 m from the elbow to the fingertip, each a
uniform rod of 0.05 kg. Pymunk bodies carry the links; `PivotJoint`s fix the shoulder to the ground
and the elbow to link 1; a `DampedRotarySpring` of zero stiffness at each joint is the joint's viscous
damping (torque -c·q̇ with c = `JOINT_DAMPING`, solved by the engine, not added by hand). The action
`Box(-1, 1, (2,))` is clipped to [-1, 1] (±inf become ±1; NaN raises `ValueError`) and scaled to joint
torques τ = `MAX_TORQUE`·a = 0.05·a N·m, applied by a `SimpleMotor` at each joint run as a torque
source: τ₁ acts between the ground and link 1, τ₂ between link 1 and link 2 (so link 1 feels τ₁ - τ₂
and link 2 feels τ₂).

Episode: the arm starts at q ~ U(-0.1, 0.1)² rad, q̇ ~ U(-0.005, 0.005)² rad/s (as Gymnasium's MuJoCo
Reacher does) and the target is uniform in the disc of radius 0.2 m (radius 0.2·√u, angle 2πv). Each
control step lasts 0.02 s; the registration truncates at 50 steps (1 s). There is no terminal state.
Reward: r = -‖fingertip - target‖ - w·‖a‖² with w = `CONTROL_COST_WEIGHT` = 0.1 (Gymnasium's
Reacher-v5 weights) and a the clipped action. `info["distance"]` is ‖fingertip - target‖ in metres,
`info["is_success"]` is whether it is below 0.02 m.

Observation (10 float32 numbers, MuJoCo Reacher's order without the z entries): cos q₁, cos q₂,
sin q₁, sin q₂, target x, target y, q̇₁, q̇₂, fingertip x - target x, fingertip y - target y, with q₁ the
angle of link 1 from +x and q₂ the elbow angle (link 2 relative to link 1). Bounds: ±1, ±0.2 m,
±`max_joint_speed` rad/s and ±0.42 m. The speed bound is an energy bound: the joint torque does
work τ·q̇ and the damping removes c‖q̇‖², so the kinetic energy ½q̇ᵀM(q)q̇ stops growing once
‖q̇‖ > ‖τ‖/c, and ‖q̇‖ ≤ √(λmax(M)/λmin(M))·‖τ_max‖/c: 92 rad/s here, 97 with the 5% margin of
`joint_speed_bound` (bang-bang torques in the tests reach about 7).

`reset` restores the space instead of building a new one, zeroing the joints' and motors' warm-start
impulses as the cart-pole does (see `mini_envs.cartpole`), so episodes cannot leak solver state.

Speed. As in the cart-pole, this is plain pymunk and ``public_physics=True`` (or
``MINI_ENVS_PUBLIC_PHYSICS=1``) runs exactly it; by default `step` hands the motors' settings, the
four ``space.step(h)`` and the reads to `mini_envs._fast_step`, which makes the same Chipmunk calls
with less Python: bitwise the same trajectories (tested), measured in bench/RESULTS.md.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from mini_envs._fast_step import FastStepper, use_fast_path
from mini_envs._render import BrailleCanvas, Raster

LINK_LENGTHS = (0.1, 0.11)  # m: shoulder-elbow, elbow-fingertip
LINK_MASSES = (0.05, 0.05)  # kg, uniform rods
MAX_TORQUE = 0.05  # N·m at |a| = 1
JOINT_DAMPING = 0.005  # N·m·s/rad, the viscous damping c at both joints
CONTROL_COST_WEIGHT = 0.1  # w in r = -distance - w‖a‖²
SUCCESS_DISTANCE = 0.02  # m
TARGET_RADIUS = 0.2  # m
DT = 0.02  # s per control step
SUBSTEPS = 4
ITERATIONS = 10
JOINT_ERROR_CORRECTION = 0.5  # fraction of a pivot's gap removed per engine step (see cartpole.py)
MOTOR_RATE = 1e9  # rad/s, a target speed no joint reaches, so the motors always saturate at |τ|
START_ANGLE = 0.1  # rad, q ~ U(-0.1, 0.1)
START_SPEED = 0.005  # rad/s, q̇ ~ U(-0.005, 0.005)
REACH = LINK_LENGTHS[0] + LINK_LENGTHS[1]


def mass_matrix(q2: np.ndarray | float) -> np.ndarray:
    """M(q₂) of the two uniform rods in joint coordinates (q₁, q₂), shape (..., 2, 2).

    With centre distances c_i = L_i/2 and centre moments I_i = m_i L_i²/12:
    M₁₁ = I₁ + I₂ + m₁c₁² + m₂(L₁² + c₂² + 2L₁c₂ cos q₂), M₁₂ = I₂ + m₂(c₂² + L₁c₂ cos q₂),
    M₂₂ = I₂ + m₂c₂².
    """
    (l1, l2), (m1, m2) = LINK_LENGTHS, LINK_MASSES
    c1, c2 = l1 / 2, l2 / 2
    i1, i2 = m1 * l1**2 / 12, m2 * l2**2 / 12
    cos = np.cos(np.asarray(q2, dtype=np.float64))
    m11 = i1 + i2 + m1 * c1**2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * cos)
    m12 = i2 + m2 * (c2**2 + l1 * c2 * cos)
    m22 = np.full_like(cos, i2 + m2 * c2**2)
    return np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)


def joint_speed_bound(damping: float) -> float:
    """√(λmax/λmin)·‖τ_max‖/c over all elbow angles, with 5% margin for the 0.5° grid; inf if c = 0."""
    if damping <= 0:
        return math.inf
    eig = np.linalg.eigvalsh(mass_matrix(np.linspace(0.0, 2 * math.pi, 721)))
    return 1.05 * math.sqrt(eig[:, 1].max() / eig[:, 0].min()) * MAX_TORQUE * math.sqrt(2) / damping


class ReacherEnv(gym.Env):
    """Move a two-link arm's fingertip onto a random target with two joint torques (pymunk physics)."""

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": round(1 / DT)}

    def __init__(
        self,
        render_mode: str | None = None,
        control_cost_weight: float = CONTROL_COST_WEIGHT,
        joint_damping: float = JOINT_DAMPING,
        public_physics: bool | None = None,
    ) -> None:
        """`joint_damping=0` (frictionless joints, no speed bound) is meant for physics checks;
        `public_physics=True` steps through pymunk's public API only (see the module's Speed note)."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        if joint_damping < 0 or control_cost_weight < 0:
            raise ValueError("joint_damping and control_cost_weight must be >= 0")
        self.render_mode = render_mode
        self.control_cost_weight = float(control_cost_weight)
        self.joint_damping = float(joint_damping)
        self.max_joint_speed = joint_speed_bound(self.joint_damping)
        high = np.array(
            [1, 1, 1, 1, TARGET_RADIUS, TARGET_RADIUS, self.max_joint_speed, self.max_joint_speed, 0.42, 0.42],
            dtype=np.float32,
        )
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.fast_physics = use_fast_path(public_physics)  # True: `step` runs through mini_envs/_fast_step.py
        self._space: pymunk.Space | None = None
        self._fast: FastStepper | None = None
        self._steps = 0
        self._last = (0.0, 0.0)  # (distance, reward) of the last step, for the text frame
        self._h = DT / SUBSTEPS

    # --- episode --------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode; options "qpos", "qvel" (2 numbers each) and "target" (x, y) override the draw."""
        super().reset(seed=seed)
        rng = self.np_random
        q = rng.uniform(-START_ANGLE, START_ANGLE, size=2)
        q_dot = rng.uniform(-START_SPEED, START_SPEED, size=2)
        radius = TARGET_RADIUS * math.sqrt(rng.uniform())  # √u: uniform in area, not in radius
        phi = rng.uniform(0.0, 2 * math.pi)
        target = (radius * math.cos(phi), radius * math.sin(phi))
        if options:
            q = _pair(options.get("qpos", q), "options['qpos']", finite=True)
            q_dot = _pair(options.get("qvel", q_dot), "options['qvel']", finite=True)
            target = _pair(options.get("target", target), "options['target']", finite=True)
            if math.hypot(*target) > TARGET_RADIUS:
                raise ValueError(f"options['target'] must lie within {TARGET_RADIUS} m of the shoulder")
            if max(abs(v) for v in q_dot) > self.max_joint_speed:
                raise ValueError(f"options['qvel'] must be within ±{self.max_joint_speed:.0f} rad/s")
        self._target = (float(target[0]), float(target[1]))
        if self._space is None:
            self._build()
        else:
            self._forget_solver_cache()
        self._set_state(float(q[0]), float(q[1]), float(q_dot[0]), float(q_dot[1]))
        self._steps = 0
        obs, distance = self._observe(*self._read_bodies())
        self._last = (distance, 0.0)
        return obs, {"distance": distance, "is_success": distance < SUCCESS_DISTANCE}

    def _build(self) -> None:
        (l1, l2), (m1, m2) = LINK_LENGTHS, LINK_MASSES
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.iterations = ITERATIONS
        upper = pymunk.Body(m1, m1 * l1**2 / 12)
        fore = pymunk.Body(m2, m2 * l2**2 / 12)
        ground = space.static_body
        shoulder = pymunk.PivotJoint(ground, upper, (0.0, 0.0), (-0.5 * l1, 0.0))
        elbow = pymunk.PivotJoint(upper, fore, (0.5 * l1, 0.0), (-0.5 * l2, 0.0))
        # Chipmunk removes 1 - error_bias**dt of the error per step: error_bias = (1 - β)**(1/h)
        shoulder.error_bias = elbow.error_bias = (1.0 - JOINT_ERROR_CORRECTION) ** (1.0 / self._h)
        # Torque motors: a SimpleMotor drives the relative angular velocity toward `rate` with at
        # most `max_force` of torque. With |rate| beyond any reachable speed it always saturates, so
        # it applies exactly max_force·h of impulse per engine step: a torque source of |τ| whose
        # sign is -sign(rate), with the reaction on the other body (link 1 feels τ₁ - τ₂).
        motors = (pymunk.SimpleMotor(ground, upper, 0.0), pymunk.SimpleMotor(upper, fore, 0.0))
        for motor in motors:
            motor.max_force = 0.0
        dampers = (
            pymunk.DampedRotarySpring(ground, upper, 0.0, 0.0, self.joint_damping),
            pymunk.DampedRotarySpring(upper, fore, 0.0, 0.0, self.joint_damping),
        )
        space.add(upper, fore, shoulder, elbow, *motors, *dampers)
        self._space, self._upper, self._fore = space, upper, fore
        self._joints = (shoulder, elbow, *motors, *dampers)
        self._motors = motors
        if self.fast_physics:  # the control step of `step`, run by mini_envs/_fast_step.py
            reads = [(upper, "angle"), (upper, "angular_velocity")]
            reads += [(fore, "angle"), (fore, "angular_velocity"), (fore, "position")]
            settings = [(motor, name) for motor in motors for name in ("max_force", "rate")]
            self._fast = FastStepper(space, self._h, SUBSTEPS, reads, settings=settings)

    def _forget_solver_cache(self) -> None:
        """Zero the joints' and motors' warm-start impulses (see `CartPoleEnv._forget_solver_cache`)."""
        shoulder, elbow = self._joints[:2]
        for joint in (shoulder, elbow, *self._motors):
            joint.max_force = 0.0
        self._space.step(self._h)
        shoulder.max_force = elbow.max_force = math.inf  # every step sets the motors' limits again

    def _set_state(self, q1: float, q2: float, q1_dot: float, q2_dot: float) -> None:
        l1, l2 = LINK_LENGTHS
        phi, w2 = q1 + q2, q1_dot + q2_dot  # link 2's absolute angle and angular velocity
        elbow = (l1 * math.cos(q1), l1 * math.sin(q1))
        upper, fore = self._upper, self._fore
        # centre of link i = joint + (L_i/2)(cos, sin) of its angle; its velocity = ω × that offset
        upper.angle = q1
        upper.position = (0.5 * elbow[0], 0.5 * elbow[1])
        upper.velocity = (-0.5 * l1 * q1_dot * math.sin(q1), 0.5 * l1 * q1_dot * math.cos(q1))
        upper.angular_velocity = q1_dot
        fore.angle = phi
        fore.position = (elbow[0] + 0.5 * l2 * math.cos(phi), elbow[1] + 0.5 * l2 * math.sin(phi))
        fore.velocity = (
            -l1 * q1_dot * math.sin(q1) - 0.5 * l2 * w2 * math.sin(phi),
            l1 * q1_dot * math.cos(q1) + 0.5 * l2 * w2 * math.cos(phi),
        )
        fore.angular_velocity = w2

    def _observe(self, q1: float, w1: float, phi: float, w2: float, centre) -> tuple[np.ndarray, float]:
        """The observation and the fingertip's distance to the target, from link 1's angle q₁ and angular
        velocity, link 2's absolute angle φ and angular velocity, and link 2's centre (`.x`, `.y`)."""
        values, distance = observation_values(q1, w1, phi, w2, centre, self._target)
        return np.array(values, dtype=np.float32), distance

    def step(self, action):
        if self._space is None:
            raise ResetNeeded("call reset() before step()")
        if action.__class__ is np.ndarray and action.shape == (2,):
            a1, a2 = float(action[0]), float(action[1])
        else:
            a1, a2 = _pair(action, "action")
        if a1 != a1 or a2 != a2:
            raise ValueError(f"action {action!r} contains NaN; the reacher torques must be numbers (clipped to [-1, 1])")
        a1 = 1.0 if a1 > 1.0 else (-1.0 if a1 < -1.0 else a1)
        a2 = 1.0 if a2 > 1.0 else (-1.0 if a2 < -1.0 else a2)
        state = self._drive(*motor_commands(a1, a2))
        self._steps += 1
        obs, distance = self._observe(*state)
        reward = -distance - self.control_cost_weight * (a1 * a1 + a2 * a2)
        self._last = (distance, reward)
        return obs, reward, False, False, {"distance": distance, "is_success": distance < SUCCESS_DISTANCE}

    def _drive(self, limit1: float, rate1: float, limit2: float, rate2: float) -> tuple:
        """One control step of the physics: the motors' force limits and target speeds, the
        engine steps, then the bodies' state as `_observe` takes it (`step` and
        `mini_envs.reacher_vector` both step through here)."""
        if self._fast is None:
            shoulder, elbow = self._motors
            shoulder.max_force, shoulder.rate = limit1, rate1
            elbow.max_force, elbow.rate = limit2, rate2
            space, h = self._space, self._h
            for _ in range(SUBSTEPS):
                space.step(h)
            return self._read_bodies()
        # the same engine calls and reads, without pymunk's Python layer (mini_envs/_fast_step.py)
        return self._fast.step((limit1, rate1, limit2, rate2))

    def _read_bodies(self) -> tuple:
        """What `_observe` needs, read from the bodies, in the order of `_fast`'s reads."""
        upper, fore = self._upper, self._fore
        return upper.angle, upper.angular_velocity, fore.angle, fore.angular_velocity, fore.position

    # --- state for tests and rendering ------------------------------------------------------------
    def joint_state(self) -> tuple[float, float, float, float]:
        """(q₁, q₂, q̇₁, q̇₂) in float64, read from the pymunk bodies."""
        if self._space is None:
            raise ResetNeeded("call reset() first")
        a1, a2 = self._upper.angle, self._fore.angle
        w1, w2 = self._upper.angular_velocity, self._fore.angular_velocity
        return a1, a2 - a1, w1, w2 - w1

    def fingertip(self) -> tuple[float, float]:
        """The fingertip in world coordinates, from link 2's body (not from the joint angles)."""
        if self._space is None:
            raise ResetNeeded("call reset() first")
        tip = self._fore.local_to_world((0.5 * LINK_LENGTHS[1], 0.0))
        return tip.x, tip.y

    @property
    def target(self) -> tuple[float, float]:
        return self._target

    # --- rendering --------------------------------------------------------------------------------
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='ansi' or 'rgb_array' to make()")
            return None
        if self._space is None:
            raise ResetNeeded("call reset() before render()")
        elbow = self._upper.local_to_world((0.5 * LINK_LENGTHS[0], 0.0))
        tip = self.fingertip()
        if self.render_mode == "ansi":
            return self._render_text((elbow.x, elbow.y), tip)
        return self._render_rgb((elbow.x, elbow.y), tip)

    def _render_text(self, elbow: tuple[float, float], tip: tuple[float, float]) -> str:
        columns, rows, span = 44, 22, 0.235
        canvas = BrailleCanvas(columns, rows, (-span, span), (-span, span))
        canvas.circle(0.0, 0.0, REACH, dots=120)
        canvas.line(0.0, 0.0, *elbow)
        canvas.line(*elbow, *tip)
        canvas.char(*self._target, "◎")
        canvas.char(0.0, 0.0, "■")
        canvas.char(*elbow, "o")
        canvas.char(*tip, "●")
        distance, reward = self._last
        status = f" step {self._steps:2d}   distance {distance:.3f} m   reward {reward:+.3f}"
        if distance < SUCCESS_DISTANCE:
            status += "   (on target)"
        return "\n".join([status, *("  " + line for line in canvas.lines())])

    def _render_rgb(self, elbow: tuple[float, float], tip: tuple[float, float]) -> np.ndarray:
        span = 0.235
        raster = Raster(160, 160, (-span, span), (-span, span))
        raster.disc(*self._target, SUCCESS_DISTANCE, (220, 60, 60))
        raster.segment(0.0, 0.0, *elbow, 0.008, (40, 90, 160))
        raster.segment(*elbow, *tip, 0.008, (60, 140, 200))
        raster.disc(0.0, 0.0, 0.012, (30, 30, 30))
        raster.disc(*elbow, 0.009, (30, 30, 30))
        raster.disc(*tip, 0.006, (250, 180, 0))
        return raster.image

    def close(self) -> None:
        self._space = self._fast = None


def motor_commands(a1: float, a2: float) -> tuple[float, float, float, float]:
    """The motors' settings for clipped actions a₁, a₂: each motor gets |τ| as its force limit and
    -sign(τ)·MOTOR_RATE as its unreachable target speed (limit₁, rate₁, limit₂, rate₂)."""
    return (MAX_TORQUE * abs(a1), -MOTOR_RATE if a1 > 0.0 else MOTOR_RATE,
            MAX_TORQUE * abs(a2), -MOTOR_RATE if a2 > 0.0 else MOTOR_RATE)


def observation_values(q1: float, w1: float, phi: float, w2: float, centre,
                       target: tuple[float, float]) -> tuple[tuple[float, ...], float]:
    """The 10 numbers of the observation (in float64, before the float32 cast) and the fingertip's
    distance to the target, from link 1's angle q₁ and angular velocity, link 2's absolute angle φ
    and angular velocity and link 2's centre (`.x`, `.y`): `ReacherEnv` and
    `mini_envs.reacher_vector` both observe through here."""
    cos_phi, sin_phi = math.cos(phi), math.sin(phi)
    half = 0.5 * LINK_LENGTHS[1]
    tx, ty = target
    dx = centre.x + half * cos_phi - tx
    dy = centre.y + half * sin_phi - ty
    q2 = phi - q1
    values = (math.cos(q1), math.cos(q2), math.sin(q1), math.sin(q2), tx, ty, w1, w2 - w1, dx, dy)
    return values, math.sqrt(dx * dx + dy * dy)


def _pair(values: Any, name: str, finite: bool = False) -> tuple[float, float]:
    """Two numbers from a list, tuple or array, else a clear error."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} {values!r} is not two numbers") from exc
    if array.size != 2:
        raise ValueError(f"{name} {values!r} has {array.size} numbers; expected 2 (shape (2,))")
    if finite and not np.all(np.isfinite(array)):
        raise ValueError(f"{name} {values!r} must be finite")
    a, b = array.reshape(2)
    return float(a), float(b)
