"""Backtracking line search: try x + cʲ·step for j = 0, 1, ... until a step is acceptable."""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp


def backtracking_line_search(
    accept: Callable[[jax.Array], jax.Array],
    x: jax.Array,
    full_step: jax.Array,
    max_backtracks: int = 10,
    shrink: float = 0.5,
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Return ``(x_new, backtracks, accepted)``.

    ``accept(candidate)`` is a boolean jax scalar. The first accepted candidate x + shrinkʲ·full_step
    wins, with ``backtracks = j``; if none of the ``max_backtracks`` candidates is accepted, x is
    returned unchanged with ``accepted = False`` and ``backtracks = max_backtracks``. Jit-compatible.
    """

    def cond(carry):
        j, accepted = carry
        return (~accepted) & (j < max_backtracks)

    def body(carry):
        j, _ = carry
        ok = accept(x + shrink**j * full_step)
        return jnp.where(ok, j, j + 1), ok

    j, accepted = jax.lax.while_loop(cond, body, (jnp.asarray(0), jnp.asarray(False)))
    x_new = jnp.where(accepted, x + shrink**j * full_step, x)
    return x_new, j, accepted
