"""Polyak averaging of target-network parameters (chapter 6: target networks).

A target network φ′ trails the online network φ so the TD target does not chase itself:

    φ′ ← τ φ + (1 − τ) φ′

τ = 1 copies the online weights (a hard update), τ = 0 keeps the target frozen; DDPG, TD3 and SAC
use a small τ such as 0.005, so φ′ is an exponential moving average of φ over about 1/τ updates.
"""

from __future__ import annotations

import jax


def polyak_update(target, online, tau: float):
    """Return φ′ ← τ φ + (1 − τ) φ′ leaf by leaf for two pytrees of the same structure."""
    return jax.tree.map(lambda t, o: tau * o + (1.0 - tau) * t, target, online)
