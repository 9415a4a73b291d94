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

from mini_envs._vector import sub_env_seeds
from mini_envs.catalog import ENVS, REACHER
from mini_envs.reacher import SUCCESS_DISTANCE, ReacherEnv, motor_commands, observation_values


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
        seeds = sub_env_seeds(seed, self.num_envs, options, "ReacherVectorEnv")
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
        weight = self.control_cost_weight
        rows = []
        for env, (a1, a2) in zip(self.envs, a.tolist(), strict=True):
            # ReacherEnv.step's own arithmetic, in the same order, so every bit agrees
            a1 = 1.0 if a1 > 1.0 else (-1.0 if a1 < -1.0 else a1)
            a2 = 1.0 if a2 > 1.0 else (-1.0 if a2 < -1.0 else a2)
            values, distance = observation_values(*env._drive(*motor_commands(a1, a2)), env._target)
            rows.append((*values, distance, -distance - weight * (a1 * a1 + a2 * a2)))
        rows = np.array(rows)
        obs, distance, reward = rows[:, :-2].astype(np.float32), rows[:, -2].copy(), rows[:, -1].copy()
        self._elapsed += 1
        truncated = self._elapsed >= self.max_episode_steps
        terminated = np.zeros(self.num_envs, bool)
        infos = self._infos(distance)
        if truncated.any():
            done = np.flatnonzero(truncated)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in done:
                final_obs[i] = obs[i].copy()
            infos = {
                "final_obs": final_obs, "_final_obs": truncated.copy(),
                "final_info": self._infos(np.where(truncated, distance, 0.0), truncated),
                "_final_info": truncated.copy(),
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
        if mask is None:
            everywhere = np.ones(len(distance), bool)
            return {"distance": distance, "_distance": everywhere,
                    "is_success": distance < SUCCESS_DISTANCE, "_is_success": everywhere.copy()}
        return {"distance": distance, "_distance": mask.copy(),
                "is_success": (distance < SUCCESS_DISTANCE) & mask, "_is_success": mask.copy()}

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

