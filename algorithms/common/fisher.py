"""Fisher-vector products F·v without forming F, for NPG and TRPO.

F is the Hessian of the mean KL(π_θ ‖ π_θ′) in the candidate θ′, at θ′ = θ (the rollout's
policy), so

    F v = ∇_θ′ ( ∇_θ′ KL̄(θ′) · v ) |_{θ′=θ},

one forward-over-reverse derivative (``jax.jvp`` of ``jax.grad``) per product.
"""

from __future__ import annotations

from collections.abc import Callable

import jax


def fisher_vector_product(
    kl_of_flat: Callable[[jax.Array], jax.Array], theta: jax.Array, damping: float = 0.0
) -> Callable[[jax.Array], jax.Array]:
    """``v ↦ (F + damping·I) v`` for F = ∇²KL̄ at the flat parameters ``theta``.

    ``kl_of_flat(θ)`` is the mean KL from the old policy as a function of flat parameters.
    """
    grad_kl = jax.grad(kl_of_flat)

    def fvp(v: jax.Array) -> jax.Array:
        # F v = d/dε ∇KL̄(θ + ε v) at ε = 0
        return jax.jvp(grad_kl, (theta,), (v,))[1] + damping * v

    return fvp
