"""Rollout collection over a Gymnasium vector env, and deterministic evaluation of a policy.

One batched forward pass (numpy, on a host copy of the params: ``policy.host_distribution``)
gives the action distributions of all envs at once and the actions are drawn from it with numpy;
the whole rollout lives in numpy buffers on the host and goes to the device once per update,
where the update recomputes V(s) and log π(a|s) for the batch in one go.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from algorithms.common.normalize import RunningMeanStd
from algorithms.common.policy import ActionSpec, sample_on_host, spaces_of, to_env_action


def make_vector_env(env_id: str, num_envs: int, **kwargs: Any):
    """A synchronous vector env whose finished sub-envs reset in the same step (final obs in info)."""
    import gymnasium as gym

    import mini_envs  # noqa: F401  (registers the mini_envs/* ids)

    return gym.vector.SyncVectorEnv(
        [lambda: gym.make(env_id, **kwargs) for _ in range(num_envs)],
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
    )


@dataclass
class Rollout:
    """T steps of N envs, time first: arrays ``[T, N, ...]`` plus the states after the last step."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray  # includes γ·V(final obs) on truncated steps
    dones: np.ndarray  # terminated or truncated
    last_obs: np.ndarray  # s_T, for the bootstrap V(s_T)


@dataclass
class FinishedEpisode:
    step: int
    episode_return: float
    length: int
    info: dict[str, float] = field(default_factory=dict)


class RolloutCollector:
    """Steps ``num_envs`` copies of an env with a batched policy and keeps episode statistics.

    ``forward(policy_params, obs) -> distribution`` and ``value_fn(params, obs)`` are functions
    of the whole batch of observations (``host_distribution`` and ``host_value`` in training);
    ``rng`` (numpy) draws the actions.
    """

    def __init__(
        self,
        env_id: str,
        num_envs: int,
        seed: int,
        gamma: float,
        normalize_obs: bool = False,
    ) -> None:
        self.envs = make_vector_env(env_id, num_envs)
        self.obs_dim, self.spec = spaces_of(
            self.envs.single_observation_space, self.envs.single_action_space
        )
        self.num_envs = num_envs
        self.gamma = gamma
        self.obs_rms = RunningMeanStd((self.obs_dim,)) if normalize_obs else None
        obs, _ = self.envs.reset(seed=seed)
        self.envs.action_space.seed(seed)
        self.raw_obs = obs.reshape(num_envs, -1).astype(np.float32)
        self.episode_returns = np.zeros(num_envs)
        self.episode_lengths = np.zeros(num_envs, np.int64)
        self.steps = 0

    def _prepare(self, raw: np.ndarray, update_stats: bool) -> np.ndarray:
        raw = raw.reshape(raw.shape[0], -1).astype(np.float32)
        if self.obs_rms is None:
            return raw
        if update_stats:
            self.obs_rms.update(raw)
        return self.obs_rms.normalize(raw)

    def collect(
        self,
        forward: Callable,
        value_fn: Callable,
        params: Any,
        rng: np.random.Generator,
        num_steps: int,
    ) -> tuple[Rollout, list[FinishedEpisode]]:
        n, spec = self.num_envs, self.spec
        act_shape = () if spec.discrete else (spec.n,)
        obs_buf = np.zeros((num_steps, n, self.obs_dim), np.float32)
        act_buf = np.zeros((num_steps, n, *act_shape), np.int32 if spec.discrete else np.float32)
        rew_buf = np.zeros((num_steps, n), np.float32)
        done_buf = np.zeros((num_steps, n), np.float32)
        episodes: list[FinishedEpisode] = []
        obs = self._prepare(self.raw_obs, update_stats=self.steps == 0)
        for t in range(num_steps):
            obs_buf[t] = obs
            dist = forward(params["policy"], obs)
            action = sample_on_host(rng, dist, spec)
            act_buf[t] = action
            raw_next, reward, terminated, truncated, info = self.envs.step(
                to_env_action(action, spec)
            )
            self.steps += n
            reward = np.asarray(reward, np.float32)
            self.episode_returns += reward
            self.episode_lengths += 1
            done = np.logical_or(terminated, truncated)
            cut = np.logical_and(truncated, np.logical_not(terminated))
            if cut.any():
                final = np.where(cut[:, None], _final_obs(info, raw_next, n), raw_next)
                final_v = np.asarray(value_fn(params, self._prepare(final, update_stats=False)))
                # a time limit is not a terminal state: r_t ← r_t + γ V(s_final)
                reward = reward + self.gamma * np.where(cut, final_v, 0.0)
            rew_buf[t], done_buf[t] = reward, done
            for i in np.flatnonzero(done):
                episodes.append(
                    FinishedEpisode(
                        step=self.steps,
                        episode_return=float(self.episode_returns[i]),
                        length=int(self.episode_lengths[i]),
                        info=_episode_info(info, i),
                    )
                )
                self.episode_returns[i] = 0.0
                self.episode_lengths[i] = 0
            self.raw_obs = raw_next
            obs = self._prepare(raw_next, update_stats=True)
        return Rollout(obs_buf, act_buf, rew_buf, done_buf, obs.copy()), episodes

    def close(self) -> None:
        self.envs.close()


def _final_obs(info: dict, obs: np.ndarray, n: int) -> np.ndarray:
    final = obs.reshape(n, -1).copy()
    mask = info.get("_final_obs", np.zeros(n, bool))
    for i in np.flatnonzero(mask):
        final[i] = np.asarray(info["final_obs"][i]).reshape(-1)
    return final


def _episode_info(info: dict, i: int) -> dict[str, float]:
    final_info = info.get("final_info") or {}
    out: dict[str, float] = {}
    for key in ("is_success",):
        if key in final_info and final_info.get(f"_{key}", np.ones(i + 1, bool))[i]:
            out[key] = float(final_info[key][i])
    return out


def evaluate_policy(
    policy: Callable[[np.ndarray], np.ndarray], env_id: str, episodes: int = 10, seed: int = 0
) -> dict[str, list[float]]:
    """Run ``episodes`` episodes (one per sub-env, env i seeded ``seed + i``) with a deterministic
    batched policy; returns the per-episode ``returns``, ``lengths`` and, if the env reports it,
    ``successes``."""
    envs = make_vector_env(env_id, episodes)
    obs, _ = envs.reset(seed=seed)
    n = episodes
    returns, lengths = np.zeros(n), np.zeros(n, np.int64)
    running = np.ones(n, bool)
    successes: dict[int, float] = {}
    while running.any():
        actions = policy(obs.reshape(n, -1).astype(np.float32))
        obs, reward, terminated, truncated, info = envs.step(actions)
        returns += np.where(running, reward, 0.0)
        lengths += running
        done = np.logical_or(terminated, truncated) & running
        for i in np.flatnonzero(done):
            ep_info = _episode_info(info, i)
            if "is_success" in ep_info:
                successes[i] = ep_info["is_success"]
        running &= ~done
    envs.close()
    result = {"returns": returns.tolist(), "lengths": lengths.astype(float).tolist()}
    if successes:
        result["successes"] = [successes.get(i, 0.0) for i in range(n)]
    return result


def spaces_for(env_id: str) -> tuple[int, ActionSpec]:
    """(obs_dim, ActionSpec) of an env id, raising UnsupportedSpaceError for other spaces."""
    envs = make_vector_env(env_id, 1)
    try:
        return spaces_of(envs.single_observation_space, envs.single_action_space)
    finally:
        envs.close()
