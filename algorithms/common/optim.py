"""Optimiser set-up shared by the algorithms (the optimisers themselves are optax's)."""

from __future__ import annotations

import jax
import optax


def init_optimizer(optimizer: optax.GradientTransformation, params):
    """``optimizer.init(params)`` as one compiled call. Run eagerly, optax starts one small kernel
    per parameter array (and on a machine's first run compiles each), a tenth of a second or
    more of every run's start-up for zeros."""
    return jax.jit(optimizer.init)(params)
