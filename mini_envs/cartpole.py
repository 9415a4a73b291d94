"""The pymunk cart-pole: a cart on a groove joint and a pole on a pivot, behind the Gymnasium API.

Two envs share the physics: `CartPoleEnv` (`mini_envs/CartPole-v0`, `Discrete(2)`: 0 pushes the cart
left with 10 N, 1 pushes it right) and `CartPoleContinuousEnv` (`mini_envs/CartPoleContinuous-v0`,
`Box(-1, 1, (1,))`: the force is ``FORCE_MAG * clip(a, -1, 1)`` newtons, so a = 1 is the discrete
env's right push; out-of-range actions, including ±inf, are clipped, NaN raises `ValueError`).

The constants are those of Gymnasium's CartPole-v1 so results compare: cart 1.0 kg, pole 0.1 kg with
half-length 0.5 m, g = 9.8 m/s², control step 0.02 s, start state uniform in ±0.05 (drawn with the
same `np_random.uniform(-0.05, 0.05, size=(4,))` call, so a seed gives CartPole-v1's start state),
termination at |x| > 2.4 m or |θ| > 12°, reward +1 per step including the last, truncation at 500
steps (by the `TimeLimit` that `gymnasium.make` adds from the registration), reward threshold 475.
The observation is (x, ẋ, θ, θ̇) as float32, θ measured from upright with positive θ leaning right
(toward +x), the same signs as CartPole-v1. Its bounds are finite: |x| ≤ 4.8 m and |θ| ≤ 24° (twice the
termination limits, as in CartPole-v1), |ẋ| ≤ 10 m/s and |θ̇| ≤ 10 rad/s, which no state before or at
termination comes near (a 10 N push cannot swing the pole faster than about 5 rad/s inside ±12°; the
tests drive the env with random and bang-bang policies and check every observation is in the space).

Physics. The engine, not hand-written equations, moves the bodies: the cart is a pymunk body of
infinite moment (it slides, never spins) held on the track by a `GrooveJoint`, the pole a uniform rod
(moment m(2l)²/12 about its centre, i.e. (4/3)ml² about the pivot: the 4/3 in CartPole-v1's
equation) hung on the cart by a `PivotJoint`; gravity acts on both and the push is a force on the
cart. What still differs from the analytic equations that CartPole-v1 integrates:

- Integrator: Chipmunk's semi-implicit Euler, run `SUBSTEPS` times per 0.02 s control step, against
  CartPole-v1's explicit Euler with one 0.02 s step. Both are first order; from the same states and
  pushes, ours stays closer to an exact (fine RK4) solution of the equations than CartPole-v1 does.
  Over episodes of random ±10 N pushes from the start distribution (up to 25 control steps, 0.5 s),
  ours stays within 1 cm, 1 cm/s, 0.01 rad and 0.01 rad/s of the exact solution (measured worst:
  0.004 m, 0.0001 m/s, 0.006 rad, 0.001 rad/s), where CartPole-v1 is off by up to 0.018 m,
  0.006 m/s, 0.032 rad and 0.14 rad/s. Over 1 s of forces that keep the pole near upright it stays
  within 1 cm, 1 cm/s, 0.01 rad and 0.02 rad/s (Euler at 0.02 s: 0.048 rad, 0.20 rad/s);
  `tests/test_envs_physics.py` checks all of it. Once the pole has fallen it swings chaotically, and
  past ~1.5 s the unstable upright amplifies any difference, so any two integrators part ways.
- Constraints: the joints are solved by `ITERATIONS` sequential-impulse iterations, with the error
  correction raised from Chipmunk's default to half the position error per engine step
  (`JOINT_ERROR_CORRECTION`), so the pivot and the groove open by up to ~0.1 mm instead of holding
  exactly; the analytic model has no joint error at all.
- Termination and the 12° limit use the pole body's angle, which is the analytic θ up to that drift.

After ``terminated=True`` the state is outside the task, and Gymnasium's `Env.step` says the user
must call `reset()` then; `step` raises `gymnasium.error.ResetNeeded` instead of returning undefined
data (CartPole-v1 warns and carries on). Stepping before the first `reset` raises the same error.

Episodes. The first `reset` builds the `pymunk.Space`; later ones restore it (`_forget_solver_cache`
zeroes the joints' warm-start impulses, then every body's state is set), so no solver state leaks
between episodes: a test checks that episode k of a used env is bitwise episode 1 of a fresh one.

Speed. Everything above is plain pymunk, and with ``public_physics=True`` (or the environment variable
``MINI_ENVS_PUBLIC_PHYSICS=1``) `step` runs exactly that code: the reference. By default it hands its
inner loop, the four ``cart.force = ...; space.step(h)`` and the reads, to `mini_envs._fast_step`,
which makes the same Chipmunk calls without pymunk's per-call Python bookkeeping: bitwise the same
trajectories (tested), measured in bench/RESULTS.md.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces
from gymnasium.error import InvalidAction, ResetNeeded

from mini_envs._fast_step import FastStepper, use_fast_path
from mini_envs._render import BrailleCanvas, Raster

GRAVITY = 9.8  # m/s²
CART_MASS = 1.0  # kg
POLE_MASS = 0.1  # kg
POLE_HALF_LENGTH = 0.5  # m (the pole is 1 m long)
FORCE_MAG = 10.0  # N, the discrete push and the continuous force at |a| = 1
DT = 0.02  # s per control step
SUBSTEPS = 4  # engine steps per control step
ITERATIONS = 10  # Chipmunk solver iterations per engine step (its default)
# Fraction of a joint's position error (pivot gap, cart off the groove) removed per engine step.
# Chipmunk's default, 10% per 1/60 s, leaves the pivot ~0.5 mm open while the pole swings.
JOINT_ERROR_CORRECTION = 0.5
X_THRESHOLD = 2.4  # m
THETA_THRESHOLD = 12 * 2 * math.pi / 360  # 12° in radians, as CartPole-v1 writes it
TRACK_HALF_LENGTH = 2 * X_THRESHOLD  # the groove: long enough that the cart never reaches its ends
START_BOUND = 0.05
OBS_HIGH = np.array([2 * X_THRESHOLD, 10.0, 2 * THETA_THRESHOLD, 10.0], dtype=np.float32)


def _validated_state(state: Any) -> tuple[float, float, float, float]:
    values = np.asarray(state, dtype=np.float64)
    if values.shape != (4,) or not np.all(np.isfinite(values)):
        raise ValueError(f"options['state'] must be 4 finite numbers (x, x_dot, theta, theta_dot), got {state!r}")
    x, x_dot, theta, theta_dot = (float(v) for v in values)
    return x, x_dot, theta, theta_dot


class _CartPoleBase(gym.Env):
    """The shared physics, reset and rendering; subclasses turn an action into a force and step."""

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": round(1 / DT)}

    def __init__(self, render_mode: str | None = None, public_physics: bool | None = None) -> None:
        """`public_physics=True` steps through pymunk's public API only (see the module's Speed note)."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.observation_space = spaces.Box(-OBS_HIGH, OBS_HIGH, dtype=np.float32)
        self.fast_physics = use_fast_path(public_physics)  # True: `step` runs through mini_envs/_fast_step.py
        self._space: pymunk.Space | None = None
        self._fast: FastStepper | None = None
        self._live = False  # True between reset() and the terminating step
        self._steps = 0
        self._h = DT / SUBSTEPS

    # --- episode --------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode; ``options={"state": (x, ẋ, θ, θ̇)}`` starts from that state instead."""
        super().reset(seed=seed)
        if options and "state" in options:
            state = _validated_state(options["state"])
        else:
            state = tuple(self.np_random.uniform(-START_BOUND, START_BOUND, size=(4,)).tolist())
        if self._space is None:
            self._build()
        else:
            self._forget_solver_cache()
        self._set_state(*state)
        self._live = True
        self._steps = 0
        return np.array(state, dtype=np.float32), {}

    def _build(self) -> None:
        space = pymunk.Space()
        space.gravity = (0.0, -GRAVITY)
        space.iterations = ITERATIONS
        cart = pymunk.Body(CART_MASS, math.inf)
        pole = pymunk.Body(POLE_MASS, POLE_MASS * (2 * POLE_HALF_LENGTH) ** 2 / 12)
        track = pymunk.GrooveJoint(
            space.static_body, cart, (-TRACK_HALF_LENGTH, 0.0), (TRACK_HALF_LENGTH, 0.0), (0.0, 0.0)
        )
        pivot = pymunk.PivotJoint(cart, pole, (0.0, 0.0), (0.0, -POLE_HALF_LENGTH))
        # Chipmunk removes 1 - error_bias**dt of the error per step: error_bias = (1 - β)**(1/h)
        track.error_bias = pivot.error_bias = (1.0 - JOINT_ERROR_CORRECTION) ** (1.0 / self._h)
        space.add(cart, pole, track, pivot)
        self._space, self._cart, self._pole, self._joints = space, cart, pole, (track, pivot)
        if self.fast_physics:  # the control step of `_advance`, run by mini_envs/_fast_step.py
            reads = ((cart, "position"), (cart, "velocity"), (pole, "angle"), (pole, "angular_velocity"))
            self._fast = FastStepper(space, self._h, SUBSTEPS, reads, pushed=cart)

    def _forget_solver_cache(self) -> None:
        """Zero what the solver carries from one step to the next, so no episode leaks into the next.

        Bodies keep no hidden state here (forces are zeroed after each step; bias velocities are only
        used by collisions and there are no shapes), but every joint keeps its accumulated impulse
        to warm-start the next step. One engine step with the joints' max force at 0 clamps that
        impulse to exactly 0; the motion of that step is then overwritten by `_set_state`. This costs
        a few microseconds where building a new space costs ~40, and the tests check it gives
        bitwise the trajectories of a fresh env.
        """
        for joint in self._joints:
            joint.max_force = 0.0
        self._space.step(self._h)
        for joint in self._joints:
            joint.max_force = math.inf

    def _set_state(self, x: float, x_dot: float, theta: float, theta_dot: float) -> None:
        cart, pole = self._cart, self._pole
        sin, cos = math.sin(theta), math.cos(theta)
        # pymunk angles turn counter-clockwise and θ clockwise (leaning toward +x), so angle = -θ.
        # Pole centre = pivot + l(sin θ, cos θ); its velocity is ẋ plus the time derivative of that offset.
        cart.angle = 0.0
        cart.position = (x, 0.0)
        cart.velocity = (x_dot, 0.0)
        cart.angular_velocity = 0.0
        pole.angle = -theta
        pole.position = (x + POLE_HALF_LENGTH * sin, POLE_HALF_LENGTH * cos)
        pole.velocity = (x_dot + POLE_HALF_LENGTH * cos * theta_dot, -POLE_HALF_LENGTH * sin * theta_dot)
        pole.angular_velocity = -theta_dot

    def _refuse_step(self) -> None:
        if self._space is None:
            raise ResetNeeded("call reset() before step()")
        raise ResetNeeded("the episode has terminated (pole past 12° or cart past 2.4 m); call reset() before step()")

    def _advance(self, force: float):
        """Push the cart with `force` newtons for one control step; return Gymnasium's step tuple."""
        if self._fast is None:
            cart, pole, space, h = self._cart, self._pole, self._space, self._h
            for _ in range(SUBSTEPS):
                cart.force = (force, 0.0)  # Chipmunk zeroes body forces after every engine step
                space.step(h)
            position, velocity = cart.position, cart.velocity
            angle, angular_velocity = pole.angle, pole.angular_velocity
        else:  # the same engine calls and reads, without pymunk's Python layer (mini_envs/_fast_step.py)
            position, velocity, angle, angular_velocity = self._fast.push((force, 0.0))
        x, x_dot, theta, theta_dot = position.x, velocity.x, -angle, -angular_velocity  # θ = -angle
        self._steps += 1
        terminated = not (-X_THRESHOLD <= x <= X_THRESHOLD and -THETA_THRESHOLD <= theta <= THETA_THRESHOLD)
        if terminated:
            self._live = False
        return np.array([x, x_dot, theta, theta_dot], dtype=np.float32), 1.0, terminated, False, {}

    # --- state for tests and rendering ------------------------------------------------------------
    def physical_state(self) -> tuple[float, float, float, float]:
        """(x, ẋ, θ, θ̇) in float64, read from the pymunk bodies."""
        if self._space is None:
            raise ResetNeeded("call reset() first")
        return (
            self._cart.position.x,
            self._cart.velocity.x,
            -self._pole.angle,
            -self._pole.angular_velocity,
        )

    # --- rendering --------------------------------------------------------------------------------
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='ansi' or 'rgb_array' to make()")
            return None
        if self._space is None:
            raise ResetNeeded("call reset() before render()")
        x, _, theta, _ = self.physical_state()
        if self.render_mode == "ansi":
            return self._render_text(x, theta)
        return self._render_rgb(x, theta)

    def _render_text(self, x: float, theta: float) -> str:
        columns, x_min, x_max = 76, -3.04, 3.04
        dots_per_m = 2 * columns / (x_max - x_min)
        rows = 8
        canvas = BrailleCanvas(columns, rows, (x_min, x_max), (0.0, 4 * rows / dots_per_m))
        length = 2 * POLE_HALF_LENGTH
        canvas.line(x, 0.0, x + length * math.sin(theta), length * math.cos(theta))
        cart_line = [" "] * columns
        track_line = ["─"] * columns
        label_line = [" "] * columns

        def column(at: float) -> int:
            return min(columns - 1, max(0, int((at - x_min) / (x_max - x_min) * columns)))

        for limit, label in ((-X_THRESHOLD, "-2.4"), (0.0, "0"), (X_THRESHOLD, "+2.4")):
            c = column(limit)
            track_line[c] = "┼" if limit else "┴"
            start = max(0, min(columns - len(label), c - len(label) // 2))
            label_line[start : start + len(label)] = list(label)
        centre = column(x)
        for c in range(centre - 3, centre + 4):
            if 0 <= c < columns:
                cart_line[c] = "█"
        cart_line[centre] = "◘"
        status = f" step {self._steps:3d}   x = {x:+.3f} m   θ = {math.degrees(theta):+6.2f}°"
        if not self._live:
            status += "   (terminated)"
        return "\n".join([status, *canvas.lines(), "".join(cart_line), "".join(track_line), "".join(label_line)])

    def _render_rgb(self, x: float, theta: float) -> np.ndarray:
        raster = Raster(160, 320, (-3.0, 3.0), (-0.6, 2.4))
        raster.rect(-3.0, -0.01, 3.0, 0.01, (0, 0, 0))
        for limit in (-X_THRESHOLD, X_THRESHOLD):
            raster.rect(limit - 0.01, -0.15, limit + 0.01, 0.15, (200, 40, 40))
        raster.rect(x - 0.2, -0.12, x + 0.2, 0.12, (30, 30, 30))
        length = 2 * POLE_HALF_LENGTH
        raster.segment(x, 0.0, x + length * math.sin(theta), length * math.cos(theta), 0.04, (202, 152, 101))
        raster.disc(x, 0.0, 0.05, (129, 132, 203))
        return raster.image

    def close(self) -> None:
        self._space = self._fast = None
        self._live = False


class CartPoleEnv(_CartPoleBase):
    """Balance a pole on a cart by pushing it left or right with 10 N (pymunk physics)."""

    def __init__(self, render_mode: str | None = None, public_physics: bool | None = None) -> None:
        super().__init__(render_mode, public_physics)
        self.action_space = spaces.Discrete(2)

    def step(self, action):
        if not self._live:
            self._refuse_step()
        kind = action.__class__
        if (kind is int or kind is np.int64) and 0 <= action <= 1:
            push = action
        elif self.action_space.contains(action):
            push = int(action)
        else:
            raise InvalidAction(f"action {action!r} is not in Discrete(2): use 0 (push left) or 1 (push right)")
        return self._advance(FORCE_MAG if push else -FORCE_MAG)


class CartPoleContinuousEnv(_CartPoleBase):
    """Balance a pole on a cart with a continuous force of 10·clip(a, -1, 1) N (pymunk physics)."""

    def __init__(self, render_mode: str | None = None, public_physics: bool | None = None) -> None:
        super().__init__(render_mode, public_physics)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    def step(self, action):
        if not self._live:
            self._refuse_step()
        if action.__class__ is np.ndarray and action.shape == (1,):
            a = float(action[0])
        else:
            a = _one_number(action)
        if a != a:
            raise ValueError("action is NaN; the cart-pole force must be a number (it is clipped to [-1, 1])")
        # clip(a, -1, 1): ±inf become full force
        if a > 1.0:
            a = 1.0
        elif a < -1.0:
            a = -1.0
        return self._advance(FORCE_MAG * a)


def _one_number(action: Any) -> float:
    """The single number in a size-1 action (list, tuple, scalar or array), else a clear error."""
    try:
        values = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"action {action!r} is not a number") from exc
    if values.size != 1:
        raise ValueError(f"action {action!r} has {values.size} numbers; this env takes an array of shape (1,)")
    return float(values.reshape(()))
