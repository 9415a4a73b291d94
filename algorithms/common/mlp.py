"""Multi-layer perceptrons as plain pytrees: a list of ``{"w", "b"}`` layers, built from a PRNGKey.

The stable API (the off-policy family uses it too):

* ``init_mlp(key, sizes, ...)`` -> ``list[{"w": (n_in, n_out), "b": (n_out,)}]``
* ``apply_mlp(params, x, activation=jnp.tanh, final_activation=None)`` -> output

``sizes`` lists every layer width, input first and output last: ``[obs_dim, 64, 64, n_actions]``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp

MLPParams = list[dict[str, jax.Array]]


def init_mlp(
    key: jax.Array,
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
    keys = jax.random.split(key, len(sizes) - 1)
    layers: MLPParams = []
    for i, (k, n_in, n_out) in enumerate(zip(keys, sizes[:-1], sizes[1:], strict=True)):
        scale = final_scale if i == len(sizes) - 2 else hidden_scale
        w = jax.nn.initializers.orthogonal(scale)(k, (n_in, n_out), jnp.float32)
        layers.append({"w": w, "b": jnp.zeros((n_out,), jnp.float32)})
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
