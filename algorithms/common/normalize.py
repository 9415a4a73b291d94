"""Running normalisation on the host: observations s ↦ clip((s − μ) / √(σ² + ε), −c, c), and
rewards r ↦ r / √(Var[G] + ε) with G each env's running discounted return."""

from __future__ import annotations

import numpy as np


class RunningMeanStd:
    """Mean and variance of everything seen so far, merged batch by batch (Chan et al.'s formula)."""

    def __init__(self, shape: tuple[int, ...], clip: float = 10.0, epsilon: float = 1e-8) -> None:
        self.mean = np.zeros(shape, np.float64)
        self.var = np.ones(shape, np.float64)
        self.count = 1e-4
        self.clip = clip
        self.epsilon = epsilon

    def update(self, batch: np.ndarray) -> None:
        batch_mean = batch.mean(axis=0)
        batch_var = batch.var(axis=0)
        n = batch.shape[0]
        delta = batch_mean - self.mean
        total = self.count + n
        # μ ← μ + δ n / N;  M2 ← M2_a + M2_b + δ² n_a n_b / N
        self.mean = self.mean + delta * n / total
        m2 = self.var * self.count + batch_var * n + delta**2 * self.count * n / total
        self.var = m2 / total
        self.count = total

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        z = (obs - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(z, -self.clip, self.clip).astype(np.float32)

    def state(self) -> dict[str, np.ndarray]:
        return {
            "mean": self.mean.astype(np.float32),
            "var": self.var.astype(np.float32),
            "count": np.asarray(self.count, np.float64),
        }

    @classmethod
    def from_state(cls, state: dict[str, np.ndarray], clip: float = 10.0) -> RunningMeanStd:
        rms = cls(np.shape(state["mean"]), clip=clip)
        rms.mean = np.asarray(state["mean"], np.float64)
        rms.var = np.asarray(state["var"], np.float64)
        rms.count = float(state["count"])
        return rms


class RewardScaler:
    """r ↦ r / √(Var[G] + ε), where G ← γG + r is each env's discounted return so far (0 again
    once its episode ends) and Var[G] is the running variance of every G seen. The rewards keep
    their sign and their zero (no mean is subtracted), only their scale changes, so the critic
    learns returns of about unit size whatever the env pays per step."""

    def __init__(self, num_envs: int, gamma: float, epsilon: float = 1e-8) -> None:
        self.returns = np.zeros(num_envs, np.float64)
        self.statistics = RunningMeanStd(())
        self.gamma = gamma
        self.epsilon = epsilon

    def __call__(self, rewards: np.ndarray, dones: np.ndarray) -> np.ndarray:
        """The scaled rewards of one step of every env; ``dones`` marks the episodes it ended."""
        self.returns = self.gamma * self.returns + rewards
        self.statistics.update(self.returns)
        scaled = rewards / np.sqrt(self.statistics.var + self.epsilon)
        self.returns[np.asarray(dones, bool)] = 0.0
        return scaled.astype(np.float32)


#: Where the statistics travel in a run's flat parameters (``obs_norm/mean`` ...); runs saved
#: before the two loop families agreed on a name used ``obs_rms/``.
PARAMS_PREFIX = "obs_norm"
_OLD_PREFIX = "obs_rms"


def statistics_params(rms: RunningMeanStd | None) -> dict[str, np.ndarray]:
    """The statistics as flat parameters (empty without normalisation)."""
    if rms is None:
        return {}
    return {f"{PARAMS_PREFIX}/{k}": v for k, v in rms.state().items()}


def from_params(params: dict[str, np.ndarray]) -> RunningMeanStd | None:
    """The saved statistics of a run's flat parameters, or None if it did not normalise."""
    for prefix in (PARAMS_PREFIX, _OLD_PREFIX):
        if f"{prefix}/mean" in params:
            return RunningMeanStd.from_state(
                {k: params[f"{prefix}/{k}"] for k in ("mean", "var", "count")})
    return None
