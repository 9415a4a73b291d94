"""Rollout collection over a Gymnasium vector env, for the on-policy loop.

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

from algorithms.common.envs import make_vector_env
from algorithms.common.evaluation import episode_info
from algorithms.common.normalize import RewardScaler, RunningMeanStd
from algorithms.common.policy import sample_on_host, spaces_of, to_env_action


@dataclass
class Rollout:
    """T steps of N envs, time first: arrays ``[T, N, ...]`` plus the states after the last step."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray  # scaled if normalize_rewards; includes γ·V(final obs) on truncated steps
    dones: np.ndarray  # terminated or truncated
    last_obs: np.ndarray  # s_T, for the bootstrap V(s_T)
    # kept apart only when the collector's ``record_cuts`` is set (the gae lab's run: the
    # learner's GAE must tell a time-limit cut from a termination itself); None otherwise
    raw_rewards: np.ndarray | None = None  # the rewards without γ·V(final obs) folded in
    terminated: np.ndarray | None = None  # 1 where s_{t+1} is terminal
    truncated: np.ndarray | None = None  # 1 where the time limit cut a live episode
    final_values: np.ndarray | None = None  # V(final obs) where cut, else 0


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
    ``rng`` (numpy) draws the actions. With ``normalize_obs`` the policy sees (and the rollout
    keeps) normalised observations; with ``normalize_rewards`` the rollout keeps rewards divided
    by the running std of the discounted return (``normalize.RewardScaler``), while the finished
    episodes' returns are always the env's own.

    A time-limit cut is folded into the rollout (r ← r + γ·V(final obs), done = 1), which is what
    the library's GAE expects; with ``record_cuts`` the rollout also keeps the raw rewards, the
    terminations, the cuts and V(final obs) apart (the gae lab trains a learner's GAE on them).
    """

    #: Keep the cuts apart too (see the class docstring); the gae lab's run sets it.
    record_cuts = False

    def __init__(
        self,
        env_id: str,
        num_envs: int,
        seed: int,
        gamma: float,
        normalize_obs: bool = False,
        normalize_rewards: bool = False,
    ) -> None:
        self.envs = make_vector_env(env_id, num_envs)
        self.obs_dim, self.spec = spaces_of(
            self.envs.single_observation_space, self.envs.single_action_space
        )
        self.num_envs = num_envs
        self.gamma = gamma
        self.obs_norm = RunningMeanStd((self.obs_dim,)) if normalize_obs else None
        self.reward_scaler = RewardScaler(num_envs, gamma) if normalize_rewards else None
        obs, _ = self.envs.reset(seed=seed)
        self.envs.action_space.seed(seed)
        self.raw_obs = obs.reshape(num_envs, -1).astype(np.float32)
        self.episode_returns = np.zeros(num_envs)
        self.episode_lengths = np.zeros(num_envs, np.int64)
        self.steps = 0

    def _prepare(self, raw: np.ndarray, update_stats: bool) -> np.ndarray:
        raw = raw.reshape(raw.shape[0], -1).astype(np.float32)
        if self.obs_norm is None:
            return raw
        if update_stats:
            self.obs_norm.update(raw)
        return self.obs_norm.normalize(raw)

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
        cuts = {key: np.zeros((num_steps, n), np.float32) for key in
                ("raw_rewards", "terminated", "truncated", "final_values")} if self.record_cuts else {}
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
            if self.reward_scaler is not None:
                reward = self.reward_scaler(reward, done)
            cut = np.logical_and(truncated, np.logical_not(terminated))
            if cuts:
                cuts["raw_rewards"][t], cuts["terminated"][t], cuts["truncated"][t] = (
                    reward, terminated, cut)
            if cut.any():
                final = np.where(cut[:, None], _final_obs(info, raw_next, n), raw_next)
                final_v = np.asarray(value_fn(params, self._prepare(final, update_stats=False)))
                if cuts:
                    cuts["final_values"][t] = np.where(cut, final_v, 0.0)
                # a time limit is not a terminal state: r_t ← r_t + γ V(s_final)
                reward = reward + self.gamma * np.where(cut, final_v, 0.0)
            rew_buf[t], done_buf[t] = reward, done
            for i in np.flatnonzero(done):
                episodes.append(
                    FinishedEpisode(
                        step=self.steps,
                        episode_return=float(self.episode_returns[i]),
                        length=int(self.episode_lengths[i]),
                        info=episode_info(info, i),
                    )
                )
                self.episode_returns[i] = 0.0
                self.episode_lengths[i] = 0
            self.raw_obs = raw_next
            obs = self._prepare(raw_next, update_stats=True)
        return Rollout(obs_buf, act_buf, rew_buf, done_buf, obs.copy(), **cuts), episodes

    def close(self) -> None:
        self.envs.close()


def _final_obs(info: dict, obs: np.ndarray, n: int) -> np.ndarray:
    final = obs.reshape(n, -1).copy()
    mask = info.get("_final_obs", np.zeros(n, bool))
    for i in np.flatnonzero(mask):
        final[i] = np.asarray(info["final_obs"][i]).reshape(-1)
    return final
