"""Optimiser state for a parameter pytree kept as one flat vector inside a jitted update.

optax applies its rules leaf by leaf, so Adam with gradient clipping on a 3-layer MLP is a dozen
copies of the same handful of operations, and XLA compiles every copy. Raveling the pytree into
one vector (``jax.flatten_util.ravel_pytree``) inside the update gives the same arithmetic in
one copy: PPO's update compiles about a quarter faster (bench/RESULTS.md). (Raveling the value fit
of REINFORCE, NPG and TRPO, ``common.critic``, measured no faster: other parts dominate their
compile time, such as the Fisher-vector products. They keep optax's pytree form.) The update ravels
the params, steps the vector and unravels it at the end, so everything outside still sees the
usual pytree; only the optimiser's state is for the vector.
"""

from __future__ import annotations

import jax
import numpy as np
import optax


def flat_size(params) -> int:
    """How many numbers the pytree holds (the length of its raveled vector)."""
    return sum(int(np.size(leaf)) for leaf in jax.tree_util.tree_leaves(params))


def init_flat_opt_state(optimizer: optax.GradientTransformation, params) -> optax.OptState:
    """``optimizer.init`` for the raveled ``params``; jitted, so it is one small compiled
    function (cached across runs) rather than one eager kernel per array optax creates."""
    return jax.jit(optimizer.init)(np.zeros(flat_size(params), np.float32))
