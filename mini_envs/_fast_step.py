"""The envs' speed path: one control step of a pymunk Space in one call, straight into Chipmunk.

The envs are written in plain pymunk, and that code is the reference. What it costs: every
`pymunk.Space.step` wraps one `cpSpaceStep` in Python bookkeeping (checks of newly added bodies, a
lock, deferred adds and removes, post-step callbacks), about 0.5 us on top of the ~0.55 us the
engine needs for these two-body spaces, and every `Body` or constraint property adds 0.2-0.45 us to
its one C call (a vector read builds a `Vec2d`). With four engine steps, four force writes and four
reads per control step, that is nearly half of a cart-pole step on the public path. The envs
need none of the bookkeeping (no shapes, no callbacks, nothing added or removed during a step), so
`FastStepper` makes the same C calls in the same order through pymunk's cffi handles
(`pymunk.cp`, `Space._space`, `Body._body`, `Constraint._constraint`): the same numbers bit for
bit, tested in `tests/test_envs_fastpath.py`. bench/RESULTS.md (section env_steps) measures what
it buys.

Only `step` takes this path; `reset` and everything else use the public properties on both paths.
The envs use it unless `public_physics=True` is passed or ``MINI_ENVS_PUBLIC_PHYSICS=1`` is set
(`use_fast_path`). Nothing else in `mini_envs` touches pymunk's private handles.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import pymunk
from pymunk import cp, ffi

ENV_VARIABLE = "MINI_ENVS_PUBLIC_PHYSICS"

# Constraint property name -> the Chipmunk setter that property calls.
_CONSTRAINT_SETTERS = {"max_force": cp.cpConstraintSetMaxForce, "rate": cp.cpSimpleMotorSetRate}
# Body property name -> the Chipmunk getter that property calls.
_READS = {
    "position": cp.cpBodyGetPosition,
    "velocity": cp.cpBodyGetVelocity,
    "angle": cp.cpBodyGetAngle,
    "angular_velocity": cp.cpBodyGetAngularVelocity,
}
# looked up once: an attribute of `cp` costs about as much as the call it names
_SPACE_STEP = cp.cpSpaceStep
_SET_FORCE = cp.cpBodySetForce


def use_fast_path(public_physics: bool | None) -> bool:
    """False if `public_physics` is True, or if it is None and MINI_ENVS_PUBLIC_PHYSICS=1 is set."""
    if public_physics is None:
        return os.environ.get(ENV_VARIABLE, "") != "1"
    return not public_physics


class FastStepper:
    """One control step in one call: `substeps` engine steps of `h` seconds, then reads of some bodies.

    Built once per space, with either a body to push (the cart-pole) or constraint properties to
    set (the reacher's motors): ``FastStepper(space, h, n, reads, pushed=body).push(force)`` and
    ``FastStepper(space, h, n, reads, settings=pairs).step(values)`` compute what this pymunk does::

        for (constraint, name), value in zip(settings, values):  # step: e.g. a motor's "max_force"
            setattr(constraint, name, value)
        for _ in range(n):
            pushed.force = force  # push: before every engine step, as Chipmunk clears it after each
            space.step(h)
        return [getattr(body, name) for body, name in reads]

    `settings` are (constraint, property name) pairs with the names of `_CONSTRAINT_SETTERS`, `reads`
    are (body, property name) pairs with the names of `_READS`. Vectors come back as cffi `cpVect`s,
    which have the `.x` and `.y` of the `Vec2d` the property would build. The stepper keeps the
    space alive as long as it lives (the handles are its).
    """

    def __init__(
        self,
        space: pymunk.Space,
        h: float,
        substeps: int,
        reads: Sequence[tuple[pymunk.Body, str]],
        pushed: pymunk.Body | None = None,
        settings: Sequence[tuple[pymunk.Constraint, str]] = (),
    ) -> None:
        self._space = space
        self._space_handle = space._space
        self._h = h
        self._substeps = range(substeps)
        self._reads = [(_READS[name], body._body) for body, name in reads]
        self._pushed = None if pushed is None else pushed._body
        self._settings = [(_CONSTRAINT_SETTERS[name], constraint._constraint) for constraint, name in settings]
        # one cpVect, filled once per control step and handed to Chipmunk before every engine step
        self._force_ptr = ffi.new("cpVect *")
        self._force = self._force_ptr[0]

    def push(self, force: tuple[float, float]) -> list:
        """One control step with `force` (x, y) on the pushed body; returns the reads."""
        space, h, engine_step = self._space_handle, self._h, _SPACE_STEP
        body, vector, set_force = self._pushed, self._force, _SET_FORCE
        vector.x, vector.y = force
        for _ in self._substeps:
            set_force(body, vector)
            engine_step(space, h)
        return [get(handle) for get, handle in self._reads]

    def step(self, values: Sequence[float]) -> list:
        """One control step after setting the settings to `values` (one each, in order); the reads."""
        # (strict=True would cost 0.15 us a step, and the envs pass one value per setting)
        for (setter, handle), value in zip(self._settings, values, strict=False):
            setter(handle, value)
        space, h, engine_step = self._space_handle, self._h, _SPACE_STEP
        for _ in self._substeps:
            engine_step(space, h)
        return [get(handle) for get, handle in self._reads]
