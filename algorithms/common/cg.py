"""Conjugate gradient: solve A x = b using only products A·v (NPG and TRPO's F⁻¹ g)."""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp


def conjugate_gradient(
    matvec: Callable[[jax.Array], jax.Array],
    b: jax.Array,
    iters: int = 10,
    residual_tol: float = 1e-10,
) -> jax.Array:
    """Approximately solve A x = b for symmetric positive-definite A given ``matvec(v) = A v``.

    Runs at most ``iters`` iterations (exact after n for an n×n system, in exact arithmetic) and
    stops early once the squared residual ‖r‖² drops below ``residual_tol``. Jit-compatible.
    """

    def cond(carry):
        i, _, _, _, rdotr = carry
        return (i < iters) & (rdotr > residual_tol)

    def body(carry):
        i, x, r, p, rdotr = carry
        ap = matvec(p)
        # α = rᵀr / pᵀAp
        alpha = rdotr / (jnp.dot(p, ap) + 1e-20)
        x = x + alpha * p
        r = r - alpha * ap
        new_rdotr = jnp.dot(r, r)
        # p ← r + (r_newᵀr_new / rᵀr) p
        p = r + (new_rdotr / (rdotr + 1e-20)) * p
        return i + 1, x, r, p, new_rdotr

    x0 = jnp.zeros_like(b)
    carry = (jnp.asarray(0), x0, b, b, jnp.dot(b, b))
    _, x, _, _, _ = jax.lax.while_loop(cond, body, carry)
    return x
