"""Experience replay: a NumPy ring buffer, and the collect-and-learn loop DDPG, TD3 and SAC share.

Off-policy methods (chapter 6) learn from every transition many times. The buffer keeps the last
``capacity`` transitions ``(s, a, r, s', done)`` in preallocated arrays; when it is full the oldest
transition is overwritten, so memory never grows past

    capacity * (2 * obs_dim + act_dim + 2) * 4 bytes     (float32 everywhere)

e.g. 100 000 transitions of a 4-d observation and 1-d action take 4.4 MB.

``done`` stores *termination* only (the MDP ended, so the target does not bootstrap). An episode cut
by a time limit (Gymnasium's ``truncated``) is not terminal: its last transition bootstraps from
Q(s', a') like any other, which is why the caller passes ``terminated``, not ``terminated or
truncated``.

``run_off_policy`` is the part of chapter 6's pseudo-code that is the same for all three algorithms:
act (uniformly at random during warm-up, then with the algorithm's exploration), store the
transition, and every ``update_every`` steps run ``update_every · updates_per_step`` fused gradient
updates on minibatches drawn from the buffer. It also measures overestimation: the critic's
Q(s₀, μ(s₀)) on the start states of the last few episodes next to the discounted return
Σₜ γᵗ rₜ actually observed from them.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from algorithms.common.normalize import RunningMeanStd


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


def check_continuous_spaces(observation_space, action_space) -> None:
    """Raise ValueError unless both spaces are Boxes and the action Box is bounded.

    The message names the offending space and stands alone as one line (the trainer prefixes
    "<algo> cannot train on <env>: ").
    """
    import gymnasium as gym

    if not isinstance(action_space, gym.spaces.Box):
        raise ValueError(
            f"its action space {action_space} is not a continuous Box; DDPG, TD3 and SAC need "
            "continuous actions (use reinforce, npg, trpo or ppo for discrete ones)"
        )
    if not (np.all(np.isfinite(action_space.low)) and np.all(np.isfinite(action_space.high))):
        raise ValueError(
            f"its action space {action_space} is unbounded; actions are squashed into the Box bounds"
        )
    if not isinstance(observation_space, gym.spaces.Box):
        raise ValueError(f"its observation space {observation_space} is not a Box")


def make_continuous_env(env_id: str, algorithm: str):
    """``gymnasium.make(env_id)`` after ``check_continuous_spaces``.

    Raises ValueError("<algorithm> cannot train on <env_id>: ...") naming the action space, e.g.
    for a Discrete env.
    """
    import gymnasium as gym

    import mini_envs  # noqa: F401  (registers the mini_envs/... ids)

    env = gym.make(env_id)
    try:
        check_continuous_spaces(env.observation_space, env.action_space)
    except ValueError as exc:
        env.close()
        raise ValueError(f"{algorithm} cannot train on {env_id}: {exc}") from None
    return env


@dataclass
class OffPolicyAgent:
    """What ``run_off_policy`` needs from an algorithm: its state and three jitted functions.

    Attributes:
        state: the algorithm's training state (params, targets, optimiser states, PRNG key).
        explore: ``(state, obs) -> (action, state)``, one exploration action for one observation.
        update: ``(state, batches) -> (state, metrics)``, several updates fused with ``lax.scan``
            over batches of shape ``(n_updates, batch_size, ...)``; metrics are means over them.
        q_value: ``(state, obs) -> Q(s, μ(s))`` for a batch of states (the first critic).
        export: ``state -> flat dict of numpy arrays`` (what ``Finished.params`` carries).
    """

    state: Any
    explore: Callable[[Any, np.ndarray], tuple[np.ndarray, Any]]
    update: Callable[[Any, dict], tuple[Any, dict]]
    q_value: Callable[[Any, np.ndarray], Any]
    export: Callable[[Any], dict[str, np.ndarray]]


def run_off_policy(env, agent: OffPolicyAgent, config) -> Iterator:
    """Collect transitions into a replay buffer and learn from it; yields the interface's events.

    A ``StopTraining`` thrown in at any yield ends the run with ``Finished(reason="stopped")``
    carrying the current parameters.

    ``config`` must have the fields ``total_steps, seed, gamma, batch_size, buffer_size,
    warmup_steps, update_every, updates_per_step, probe_episodes``; with a true
    ``normalize_observations`` the networks see running-normalised observations, and the
    statistics travel with the parameters as ``obs_norm/mean``, ``obs_norm/var``, ``obs_norm/count``.
    """
    from algorithms.interface import (
        SNAPSHOT_SECONDS,
        EpisodeEvent,
        Finished,
        StopTraining,
        UpdateEvent,
    )

    start_time = time.perf_counter()
    obs_dim = int(np.prod(env.observation_space.shape))
    act_dim = int(np.prod(env.action_space.shape))
    buffer = ReplayBuffer(obs_dim, act_dim, config.buffer_size, seed=config.seed)
    env.action_space.seed(config.seed)
    # (start state, discounted return observed from it) of the last few finished episodes
    probes: deque[tuple[np.ndarray, float]] = deque(maxlen=config.probe_episodes)
    probe_obs = np.zeros((config.probe_episodes, obs_dim), dtype=np.float32)
    updates_per_call = max(1, round(config.update_every * config.updates_per_step))
    low, high = env.action_space.low, env.action_space.high

    # optional running observation normalisation s ↦ (s − mean) / std; D keeps the raw observations
    obs_norm = RunningMeanStd((obs_dim,)) if getattr(config, "normalize_observations", False) else None

    def norm(x):
        return x if obs_norm is None else obs_norm.normalize(x)

    def export(state):
        params = agent.export(state)
        if obs_norm is not None:
            params.update({f"obs_norm/{k}": v for k, v in obs_norm.state().items()})
        return params

    state = agent.state
    obs = np.asarray(env.reset(seed=config.seed)[0], dtype=np.float32).reshape(-1)
    if obs_norm is not None:
        obs_norm.update(obs[None])
    start_obs, ep_return, ep_discounted, discount, ep_length = obs, 0.0, 0.0, 1.0, 0
    step, n_updates, reason, message = 0, 0, "budget", ""
    last_snapshot = -math.inf
    try:
        for step in range(1, config.total_steps + 1):
            if step <= config.warmup_steps:
                action = env.action_space.sample()
            else:
                action, state = agent.explore(state, norm(obs))
                action = np.clip(np.asarray(action), low, high)
            next_obs, reward, terminated, truncated, info = env.step(action.reshape(env.action_space.shape))
            next_obs = np.asarray(next_obs, dtype=np.float32).reshape(-1)
            buffer.add(obs, action, float(reward), next_obs, bool(terminated))
            if obs_norm is not None:
                obs_norm.update(next_obs[None])
            ep_return += float(reward)
            ep_discounted += discount * float(reward)  # G₀ = Σₜ γᵗ rₜ
            discount *= config.gamma
            ep_length += 1
            obs = next_obs
            if terminated or truncated:
                extra = {"is_success": float(info["is_success"])} if "is_success" in info else {}
                yield EpisodeEvent(step, ep_return, ep_length, time.perf_counter() - start_time, extra)
                probes.append((start_obs, ep_discounted))
                obs = np.asarray(env.reset()[0], dtype=np.float32).reshape(-1)
                if obs_norm is not None:
                    obs_norm.update(obs[None])
                start_obs, ep_return, ep_discounted, discount, ep_length = obs, 0.0, 0.0, 1.0, 0

            if step >= config.warmup_steps and step % config.update_every == 0:
                batches = buffer.sample(config.batch_size, updates_per_call)
                batches["obs"], batches["next_obs"] = norm(batches["obs"]), norm(batches["next_obs"])
                state, metrics = agent.update(state, batches)
                metrics = {k: float(v) for k, v in metrics.items()}
                n_updates += updates_per_call
                if probes:
                    k = len(probes)
                    probe_obs[:k] = np.stack([p[0] for p in probes])
                    q = np.asarray(agent.q_value(state, norm(probe_obs)))[:k]
                    metrics["q_estimate"] = float(q.mean())  # Q(s₀, μ(s₀)) averaged over start states
                    metrics["observed_return"] = float(np.mean([p[1] for p in probes]))
                    metrics["overestimation"] = metrics["q_estimate"] - metrics["observed_return"]
                elapsed = time.perf_counter() - start_time
                snapshot = None
                if elapsed - last_snapshot >= SNAPSHOT_SECONDS:  # for live views; one copy
                    last_snapshot, snapshot = elapsed, export(state)
                yield UpdateEvent(step, n_updates, elapsed, metrics, params=snapshot)
                if not all(math.isfinite(v) for v in metrics.values()):
                    reason, message = "nan", f"non-finite metric after {n_updates} updates at step {step}"
                    break
    except StopTraining:  # thrown in at a yield: finish with the current parameters
        reason, message = "stopped", f"stopped at step {step} after {n_updates} updates"
    finally:
        env.close()
    yield Finished(step, time.perf_counter() - start_time, export(state), reason, message)


def observation_normalizer(params: dict[str, Any]) -> Callable[[np.ndarray], np.ndarray]:
    """The observation transform a trained policy expects: identity, or the run's saved statistics."""
    if "obs_norm/mean" not in params:
        return lambda obs: np.asarray(obs, np.float32)
    rms = RunningMeanStd.from_state({k: params[f"obs_norm/{k}"] for k in ("mean", "var", "count")})
    return rms.normalize
