"""Adam on one flat parameter vector, written out: the optimiser inside PPO's jitted update.

PPO ravels its policy and value parameters into one vector inside the update
(``jax.flatten_util.ravel_pytree``), so the optimiser is a handful of vector operations instead of
a handful per layer; XLA compiles one copy, about a quarter faster than the pytree form
(bench/RESULTS.md). For one vector Adam is five lines, so it is written here rather than taken
from optax: the update then needs nothing from optax, whose import costs ~80 ms of every PPO
run's start (PPO is the algorithm a learner restarts most). ``tests/test_common.py`` checks it
against ``optax.scale_by_adam`` step for step. The other algorithms use optax as usual.

With g_t the gradient at step t = 1, 2, ... and m_0 = v_0 = 0:

    m_t = β₁ m_{t−1} + (1 − β₁) g_t          (first moment)
    v_t = β₂ v_{t−1} + (1 − β₂) g_t²         (second moment)
    d_t = m̂_t / (√v̂_t + ε),  m̂_t = m_t / (1 − β₁ᵗ),  v̂_t = v_t / (1 − β₂ᵗ)

and the caller steps θ ← θ − α_t d_t with its own step size α_t.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np


class AdamState(NamedTuple):
    count: jax.Array  # t, the number of steps taken (int32)
    mu: jax.Array  # m_t
    nu: jax.Array  # v_t


def flat_size(params) -> int:
    """How many numbers a pytree holds (the length of its raveled vector)."""
    return sum(int(np.size(leaf)) for leaf in jax.tree_util.tree_leaves(params))


def init_adam(size: int) -> AdamState:
    """t = 0, m = v = 0 for a vector of ``size`` numbers, as host arrays (no compiled kernel)."""
    return AdamState(np.int32(0), np.zeros(size, np.float32), np.zeros(size, np.float32))


def adam_direction(
    grads: jax.Array, state: AdamState, b1: float = 0.9, b2: float = 0.999, eps: float = 1e-8
) -> tuple[jax.Array, AdamState]:
    """Adam's direction d_t for the gradient ``grads`` and the next state."""
    mu = (1 - b1) * grads + b1 * state.mu
    nu = (1 - b2) * grads**2 + b2 * state.nu
    count = state.count + 1
    mu_hat = mu / (1 - b1**count)  # β**t with an int32 t, as optax computes it
    nu_hat = nu / (1 - b2**count)
    return mu_hat / (jnp.sqrt(nu_hat) + eps), AdamState(count, mu, nu)
