"""Nested parameter pytrees <-> flat ``{"policy/net/0/w": array}`` dicts (what params.npz holds)."""

from __future__ import annotations

from typing import Any

import numpy as np


def flatten_params(tree: Any, prefix: str = "") -> dict[str, np.ndarray]:
    """Dicts and lists of arrays -> one flat dict of numpy arrays, keys joined with '/'."""
    flat: dict[str, np.ndarray] = {}
    if isinstance(tree, dict):
        items = tree.items()
    elif isinstance(tree, list | tuple):
        items = ((str(i), v) for i, v in enumerate(tree))
    else:
        return {prefix: np.asarray(tree)}
    for key, sub in items:
        if "/" in str(key):
            raise ValueError(f"parameter key {key!r} may not contain '/'")
        flat.update(flatten_params(sub, f"{prefix}/{key}" if prefix else str(key)))
    return flat


def unflatten_params(flat: dict[str, Any]) -> Any:
    """The inverse of flatten_params: all-digit keys become list indices."""
    root: dict[str, Any] = {}
    for name, array in flat.items():
        node = root
        parts = name.split("/")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = np.asarray(array)
    return _lists_from_digit_keys(root)


def _lists_from_digit_keys(node: Any) -> Any:
    if not isinstance(node, dict):
        return node
    converted = {k: _lists_from_digit_keys(v) for k, v in node.items()}
    if converted and all(k.isdigit() for k in converted):
        return [converted[str(i)] for i in range(len(converted))]
    return converted
