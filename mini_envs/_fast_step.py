"""The envs' speed path: one control step of a pymunk Space in one call, straight into Chipmunk.

The envs are written in plain pymunk, and that code is the reference. What it costs: every
`pymunk.Space.step` wraps one `cpSpaceStep` in Python bookkeeping (checks of new bodies, a lock,
deferred adds and removes, post-step callbacks), about 0.5 us on top of the ~0.5 us the engine needs
for these two-body spaces, and every `Body` or constraint property adds ~0.3 us to its one C call
(plus a `Vec2d` per vector read). With four engine steps per control step that is about half of a
cart-pole step. These envs need none of the bookkeeping (no shapes, no callbacks, nothing added or
removed during a step), so `FastStepper` makes the same C calls in the same order through pymunk's
cffi handles (`pymunk.cp`, `Space._space`, `Body._body`, `Constraint._constraint`): the same numbers
bit for bit, tested in `tests/test_envs_fastpath.py`; bench/RESULTS.md (section env_steps) measures
what it buys.

The envs use it unless `public_physics=True` is passed or ``MINI_ENVS_PUBLIC_PHYSICS=1`` is set
(`use_fast_path`). Nothing else in `mini_envs` touches pymunk's private handles.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import pymunk
from pymunk import cp, ffi

ENV_VARIABLE = "MINI_ENVS_PUBLIC_PHYSICS"

# Constraint property name -> the Chipmunk setter that property calls. (A body's force is the other
# control: Chipmunk clears it after every engine step, so it is set again before each one.)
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
    """Sets some properties, runs `substeps` engine steps of `h` seconds, reads some properties back.

    ``FastStepper(space, h, n, controls, reads).step(*values)`` computes what this pymunk does::

        for (constraint, name), value in zip(controls, values):  # "max_force", "rate": once
            setattr(constraint, name, value)
        for _ in range(n):
            body.force = force  # if controls hold (body, "force"): again before every engine step
            space.step(h)
        return [getattr(body, name) for body, name in reads]

    `controls` are (pymunk object, property name) pairs: at most one (body, "force"), whose value is
    an (x, y) pair, and any constraint properties named in `_CONSTRAINT_SETTERS`. `reads` are
    (body, name) pairs with the names of `_READS`; vectors come back as cffi `cpVect`s, which have
    the `.x` and `.y` of the `Vec2d` the property would build. The stepper keeps the space alive as
    long as it lives (the handles are its).
    """

    def __init__(
        self,
        space: pymunk.Space,
        h: float,
        substeps: int,
        controls: Sequence[tuple[Any, str]],
        reads: Sequence[tuple[pymunk.Body, str]],
    ) -> None:
        self._space = space
        self._space_handle = space._space
        self._h = h
        self._substeps = range(substeps)
        self._settings = []  # (setter, constraint handle, index into step's values)
        self._pushed = None  # (body handle, index into step's values) of the one force control
        for index, (thing, name) in enumerate(controls):
            if name == "force":
                if self._pushed is not None:
                    raise ValueError("at most one body force per stepper (the envs push one body)")
                self._pushed = (thing._body, index)
            else:
                self._settings.append((_CONSTRAINT_SETTERS[name], thing._constraint, index))
        # one cpVect, filled once per control step and handed to Chipmunk before every engine step
        self._force_ptr = ffi.new("cpVect *")
        self._force = self._force_ptr[0]
        self._reads = [(_READS[name], body._body) for body, name in reads]

    def step(self, *values: Any) -> list:
        """One control step with the controls set to `values`; returns the reads, in their order."""
        for setter, handle, index in self._settings:
            setter(handle, values[index])
        space, h, engine_step = self._space_handle, self._h, _SPACE_STEP
        if self._pushed is None:
            for _ in self._substeps:
                engine_step(space, h)
        else:
            (body, index), force, set_force = self._pushed, self._force, _SET_FORCE
            force.x, force.y = values[index]
            for _ in self._substeps:
                set_force(body, force)
                engine_step(space, h)
        return [get(handle) for get, handle in self._reads]
