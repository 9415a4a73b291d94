"""Multi-layer perceptrons as plain pytrees: a list of ``{"w", "b"}`` layers, built from a PRNGKey.

The stable API (the off-policy family uses it too):

* ``init_mlp(key, sizes, ...)`` -> ``list[{"w": (n_in, n_out), "b": (n_out,)}]``
* ``apply_mlp(params, x, activation=jnp.tanh, final_activation=None)`` -> output

``sizes`` lists every layer width, input first and output last: ``[obs_dim, 64, 64, n_actions]``.

``key`` may be a JAX PRNGKey, an int seed or a ``numpy.random.Generator``. The weights are drawn
on the host with numpy (same key, same weights): XLA would otherwise compile a QR decomposition
per layer shape, seconds of start-up for microseconds of work. Under ``jit`` (a traced key) the
JAX initialiser is used instead.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

MLPParams = list[dict[str, jax.Array]]


def _host_rng(key: Any) -> np.random.Generator | None:
    if isinstance(key, np.random.Generator):
        return key
    if isinstance(key, int | np.integer):
        return np.random.default_rng(int(key))
    if isinstance(key, jax.core.Tracer):
        return None
    if jnp.issubdtype(jnp.asarray(key).dtype, jax.dtypes.prng_key):
        key = jax.random.key_data(key)
    return np.random.default_rng(np.asarray(key).astype(np.uint64).ravel().tolist())


def _orthogonal(rng: np.random.Generator, n_in: int, n_out: int, scale: float) -> np.ndarray:
    """A (n_in, n_out) matrix with orthonormal rows or columns, times ``scale`` (Saxe et al.)."""
    a = rng.standard_normal((max(n_in, n_out), min(n_in, n_out)))
    q, r = np.linalg.qr(a)
    q = q * np.sign(np.diag(r))  # a uniform (Haar) draw, not one biased by QR's sign convention
    return (scale * (q if n_in >= n_out else q.T)).astype(np.float32)


def init_mlp(
    key: Any,
    sizes: Sequence[int],
    *,
    hidden_scale: float = math.sqrt(2.0),
    final_scale: float = 1.0,
) -> MLPParams:
    """Orthogonal weights (scaled by ``hidden_scale``, last layer ``final_scale``), zero biases.

    A small ``final_scale`` (0.01 for a policy head) starts the policy near uniform, which is why
    PPO implementations use it.
    """
    if len(sizes) < 2:
        raise ValueError("an MLP needs at least an input and an output size")
    rng = _host_rng(key)
    keys = jax.random.split(key, len(sizes) - 1) if rng is None else [None] * (len(sizes) - 1)
    layers: MLPParams = []
    for i, (k, n_in, n_out) in enumerate(zip(keys, sizes[:-1], sizes[1:], strict=True)):
        scale = final_scale if i == len(sizes) - 2 else hidden_scale
        if rng is None:
            w = jax.nn.initializers.orthogonal(scale)(k, (n_in, n_out), jnp.float32)
        else:
            w = jax.device_put(_orthogonal(rng, n_in, n_out, scale))
        # built in numpy and copied with device_put: jnp.zeros or jnp.asarray would each compile
        # (or load from the cache) a tiny XLA kernel per new shape, ~6 ms apiece at start-up
        layers.append({"w": w, "b": jax.device_put(np.zeros((n_out,), np.float32))})
    return layers


def apply_mlp(
    params: MLPParams,
    x: jax.Array,
    activation: Callable[[jax.Array], jax.Array] = jnp.tanh,
    final_activation: Callable[[jax.Array], jax.Array] | None = None,
) -> jax.Array:
    """h_{k+1} = σ(h_k W_k + b_k) for the hidden layers; the last layer is linear unless told."""
    for layer in params[:-1]:
        x = activation(x @ layer["w"] + layer["b"])
    x = x @ params[-1]["w"] + params[-1]["b"]
    return x if final_activation is None else final_activation(x)


def host_relu(x: np.ndarray) -> np.ndarray:
    """ReLU with numpy, for ``apply_mlp`` on host copies of the parameters (acting)."""
    return np.maximum(x, 0.0)
