"""Many reachers stepped in one process, one Python loop per step: `ReacherEnv`'s physics batched.

`ReacherVectorEnv(n)` is what ``gymnasium.vector.SyncVectorEnv`` over ``n`` copies of
``gymnasium.make("mini_envs/Reacher-v0")`` with ``autoreset_mode=SAME_STEP`` is, bit for bit
(observations, rewards, truncations and the info dicts, tested in
``tests/test_envs_vector.py``): each sub-env is a real `ReacherEnv`, its own pymunk space,
seeded, reset and driven through the env's own code (`ReacherEnv.reset`, `ReacherEnv._drive`,
`mini_envs.reacher.observation_values`). What goes is the per-env Python around them: the
wrappers `make` adds (TimeLimit, OrderEnforcing, PassiveEnvChecker), SyncVectorEnv's per-env
action iteration, info merging and observation concatenation, and the per-env checks of the
action, which here run once on the whole batch. The physics itself is unchanged, so it still
costs what the engine costs (about 4 us of Chipmunk per arm and control step).

The time limit is the registration's (`mini_envs.catalog`, 50 steps); an episode that reaches it
is truncated and the sub-env reset in the same step, its last observation in
``info["final_obs"]`` and its last info in ``info["final_info"]``, as SyncVectorEnv's SAME_STEP
mode gives them. bench/RESULTS.md (section env_steps) measures what it buys.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from mini_envs.catalog import ENVS, REACHER
from mini_envs.reacher import (
    MAX_TORQUE,
    MOTOR_RATE,
    SUCCESS_DISTANCE,
    ReacherEnv,
    observation_values,
)


class ReacherVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` reachers in one process; ``env_kwargs`` go to each `ReacherEnv`."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int, max_episode_steps: int | None = None, **env_kwargs: Any) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        if env_kwargs.get("render_mode") is not None:
            raise ValueError("ReacherVectorEnv does not render; make single envs for that")
        self.envs = [ReacherEnv(**env_kwargs) for _ in range(num_envs)]
        self.num_envs = num_envs
        self.max_episode_steps = ENVS[REACHER].max_episode_steps if max_episode_steps is None else max_episode_steps
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.control_cost_weight = self.envs[0].control_cost_weight
        self._elapsed = np.zeros(num_envs, np.int64)
        self._started = False

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        """Reset every sub-env (sub-env i seeded ``seed + i`` for an int seed, as SyncVectorEnv)."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} envs")
        if options is not None and "reset_mask" in options:
            raise NotImplementedError("ReacherVectorEnv resets all its envs at once (no reset_mask)")
        obs = np.zeros((self.num_envs, *self.single_observation_space.shape), np.float32)
        distance = np.zeros(self.num_envs)
        for i, (env, single_seed) in enumerate(zip(self.envs, seeds, strict=True)):
            obs[i], info = env.reset(seed=single_seed, options=options)
            distance[i] = info["distance"]
        self._elapsed[:] = 0
        self._started = True
        return obs, self._infos(distance)

    def step(self, actions):
        if not self._started:
            raise ResetNeeded("call reset() before step()")
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 2)
        if np.isnan(a).any():
            raise ValueError("actions contain NaN; the reacher torques must be numbers (clipped to [-1, 1])")
        a = np.clip(a, -1.0, 1.0)  # as ReacherEnv.step clips, ±inf to ±1
        # as ReacherEnv.step: |τ| as each motor's force limit, -sign(τ)·MOTOR_RATE as its target speed
        limits = (MAX_TORQUE * np.abs(a)).tolist()
        rates = np.where(a > 0.0, -MOTOR_RATE, MOTOR_RATE).tolist()
        rows = []
        for env, (limit1, limit2), (rate1, rate2) in zip(self.envs, limits, rates, strict=True):
            values, distance = observation_values(*env._drive(limit1, rate1, limit2, rate2), env._target)
            rows.append((*values, distance))
        rows = np.array(rows)
        obs, distance = rows[:, :-1].astype(np.float32), rows[:, -1]
        reward = -distance - self.control_cost_weight * (a[:, 0] * a[:, 0] + a[:, 1] * a[:, 1])
        self._elapsed += 1
        truncated = self._elapsed >= self.max_episode_steps
        terminated = np.zeros(self.num_envs, bool)
        infos = self._infos(distance)
        if truncated.any():
            done = np.flatnonzero(truncated)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in done:
                final_obs[i] = obs[i].copy()
            mask = truncated.copy()
            infos = {
                "final_obs": final_obs, "_final_obs": mask,
                "final_info": self._infos(np.where(truncated, distance, 0.0), truncated),
                "_final_info": mask.copy(),
                **infos,
            }
            for i in done:
                obs[i], info = self.envs[i].reset()
                infos["distance"][i] = info["distance"]
                infos["is_success"][i] = info["is_success"]
                self._elapsed[i] = 0
        return obs, reward, terminated, truncated, infos

    @staticmethod
    def _infos(distance: np.ndarray, mask: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The ``distance`` and ``is_success`` infos with their masks, as SyncVectorEnv merges them."""
        present = np.ones(len(distance), bool) if mask is None else mask
        return {
            "distance": np.where(present, distance, 0.0),
            "_distance": present.copy(),
            "is_success": (distance < SUCCESS_DISTANCE) & present,
            "_is_success": present.copy(),
        }

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

