"""Many cart-poles stepped in one process: `CartPoleEnv`'s and `CartPoleContinuousEnv`'s physics batched.

`CartPoleVectorEnv(n)` is what ``gymnasium.vector.SyncVectorEnv`` over ``n`` copies of
``gymnasium.make("mini_envs/CartPole-v0")`` with ``autoreset_mode=SAME_STEP`` is, bit for bit
(observations, rewards, terminations, truncations and the info dicts, tested in
``tests/test_envs_vector.py``); `CartPoleContinuousVectorEnv(n)` is the same for
``mini_envs/CartPoleContinuous-v0``. Each sub-env is a real cart-pole with its own pymunk space,
seeded, reset and pushed through the env's own code (`reset` and `_advance`, the one control step
both single envs end in). What goes is the Python around them: the wrappers `make` adds
(TimeLimit, OrderEnforcing, PassiveEnvChecker), SyncVectorEnv's per-env action iteration, info
merging and observation concatenation, and the per-env check of the action, which here runs once
on the whole batch. The physics costs what it did.

The time limit is the registration's (``mini_envs.catalog``: 500 steps, 100 for the gae lab's
short cart-pole; `algorithms.common.envs.make_vector_env` passes it). As TimeLimit does, the step
that reaches it is truncated even when it also terminates. A finished sub-env is reset in the same
step, its last observation in ``info["final_obs"]``, as SyncVectorEnv's SAME_STEP mode gives it.
bench/RESULTS.md (section env_steps) measures what it buys.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.error import InvalidAction, ResetNeeded
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from mini_envs._vector import sub_env_seeds
from mini_envs.cartpole import FORCE_MAG, CartPoleContinuousEnv, CartPoleEnv
from mini_envs.catalog import CARTPOLE, CARTPOLE_CONTINUOUS, ENVS


class CartPoleVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` cart-poles pushed left (0) or right (1) in one process; ``env_kwargs`` go to
    each `CartPoleEnv`."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}
    single_env_class: type = CartPoleEnv
    env_id = CARTPOLE

    def __init__(self, num_envs: int, max_episode_steps: int | None = None, **env_kwargs: Any) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        if env_kwargs.get("render_mode") is not None:
            raise ValueError(f"{type(self).__name__} does not render; make single envs for that")
        self.envs = [self.single_env_class(**env_kwargs) for _ in range(num_envs)]
        self.num_envs = num_envs
        self.max_episode_steps = (ENVS[self.env_id].max_episode_steps if max_episode_steps is None
                                  else max_episode_steps)
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._elapsed = np.zeros(num_envs, np.int64)
        self._started = False

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        """Reset every sub-env (sub-env i seeded ``seed + i`` for an int seed, as SyncVectorEnv)."""
        seeds = sub_env_seeds(seed, self.num_envs, options, type(self).__name__)
        obs = np.zeros((self.num_envs, *self.single_observation_space.shape), np.float32)
        for i, (env, single_seed) in enumerate(zip(self.envs, seeds, strict=True)):
            obs[i], _ = env.reset(seed=single_seed, options=options)
        self._elapsed[:] = 0
        self._started = True
        return obs, {}

    def forces(self, actions) -> list[float]:
        """The push of each sub-env in newtons, the actions checked once for the whole batch."""
        a = np.asarray(actions)
        if a.shape != (self.num_envs,) or a.dtype.kind not in "iu" or a.min() < 0 or a.max() > 1:
            raise InvalidAction(f"actions {actions!r} are not {self.num_envs} integers in Discrete(2): "
                                "use 0 (push left) or 1 (push right)")
        return [FORCE_MAG if push else -FORCE_MAG for push in a.tolist()]

    def step(self, actions):
        if not self._started:
            raise ResetNeeded("call reset() before step()")
        forces = self.forces(actions)
        obs = np.zeros((self.num_envs, *self.single_observation_space.shape), np.float32)
        terminated = np.zeros(self.num_envs, bool)
        for i, (env, force) in enumerate(zip(self.envs, forces, strict=True)):
            obs[i], _, terminated[i], _, _ = env._advance(force)  # the single env's own step
        self._elapsed += 1
        truncated = self._elapsed >= self.max_episode_steps
        done = terminated | truncated
        infos: dict[str, Any] = {}
        if done.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                final_obs[i] = obs[i].copy()
                obs[i], _ = self.envs[i].reset()
                self._elapsed[i] = 0
            infos = {"final_obs": final_obs, "_final_obs": done.copy(),
                     "final_info": {}, "_final_info": done.copy()}
        return obs, np.ones(self.num_envs), terminated, truncated, infos

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()


class CartPoleContinuousVectorEnv(CartPoleVectorEnv):
    """``num_envs`` cart-poles pushed with 10·clip(a, -1, 1) N in one process (`CartPoleContinuousEnv`)."""

    single_env_class = CartPoleContinuousEnv
    env_id = CARTPOLE_CONTINUOUS

    def forces(self, actions) -> list[float]:
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"actions {actions!r} are not numbers") from exc
        if a.size != self.num_envs:
            raise ValueError(f"actions have {a.size} numbers for {self.num_envs} envs of one each")
        if np.isnan(a).any():
            raise ValueError("actions contain NaN; the cart-pole force must be a number (clipped to [-1, 1])")
        # CartPoleContinuousEnv.step's clip, then its product, on the same float64 values
        return (FORCE_MAG * np.clip(a.reshape(self.num_envs), -1.0, 1.0)).tolist()
