"""Experience replay: the NumPy ring buffer DDPG, TD3 and SAC learn from (chapter 6).

Off-policy methods (chapter 6) learn from every transition many times. The buffer keeps the last
``capacity`` transitions ``(s, a, r, s', done)`` in preallocated arrays; when it is full the oldest
transition is overwritten, so memory never grows past

    capacity * (2 * obs_dim + act_dim + 2) * 4 bytes     (float32 everywhere)

e.g. 100 000 transitions of a 4-d observation and 1-d action take 4.4 MB.

``done`` stores *termination* only (the MDP ended, so the target does not bootstrap). An episode cut
by a time limit (Gymnasium's ``truncated``) is not terminal: its last transition bootstraps from
Q(s', a') like any other, which is why the caller passes ``terminated``, not ``terminated or
truncated``.
"""

from __future__ import annotations

import numpy as np


class ReplayBuffer:
    """Ring buffer of transitions with uniform sampling.

    Args:
        obs_dim: length of the (flattened) observation vector.
        act_dim: length of the action vector.
        capacity: most transitions kept; older ones are overwritten first-in first-out.
        seed: seed of the buffer's own NumPy generator (sampling is reproducible).
    """

    def __init__(self, obs_dim: int, act_dim: int, capacity: int, seed: int = 0) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be at least 1, got {capacity}")
        self.capacity = int(capacity)
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.action = np.zeros((capacity, act_dim), dtype=np.float32)
        self.reward = np.zeros((capacity,), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.done = np.zeros((capacity,), dtype=np.float32)
        self.position = 0  # where the next transition is written
        self.size = 0  # how many slots hold data (≤ capacity)
        self._rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return self.size

    @property
    def nbytes(self) -> int:
        """Bytes held by the preallocated arrays (constant after construction)."""
        return sum(a.nbytes for a in (self.obs, self.action, self.reward, self.next_obs, self.done))

    def add(self, obs, action, reward: float, next_obs, done: bool) -> None:
        """Store one transition, overwriting the oldest one when the buffer is full."""
        i = self.position
        self.obs[i] = np.asarray(obs, dtype=np.float32).reshape(-1)
        self.action[i] = np.asarray(action, dtype=np.float32).reshape(-1)
        self.reward[i] = reward
        self.next_obs[i] = np.asarray(next_obs, dtype=np.float32).reshape(-1)
        self.done[i] = float(done)
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, num_batches: int | None = None) -> dict[str, np.ndarray]:
        """Draw transitions uniformly at random (with replacement) from the stored ones.

        With ``num_batches=None`` the arrays have a leading axis ``batch_size``; with an integer
        they have leading axes ``(num_batches, batch_size)``, ready for a ``lax.scan`` over fused
        updates.
        """
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        shape = (batch_size,) if num_batches is None else (num_batches, batch_size)
        idx = self._rng.integers(0, self.size, size=shape)
        return {
            "obs": self.obs[idx],
            "action": self.action[idx],
            "reward": self.reward[idx],
            "next_obs": self.next_obs[idx],
            "done": self.done[idx],
        }
