"""Deterministic evaluation of a policy: the same seeded episodes during a run, at its end and in
``tutor eval``, so the numbers can be compared."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from algorithms.common.envs import make_env
from algorithms.common.episodes import play

#: Evaluation episode i of a run with seed s is seeded s + EVAL_SEED_OFFSET + i: never a seed its
#: training envs used.
EVAL_SEED_OFFSET = 10_000


def episode_info(info: dict, i: int) -> dict[str, float]:
    """What a vector env's ``final_info`` says about sub-env i's finished episode (``is_success``)."""
    final_info = info.get("final_info") or {}
    out: dict[str, float] = {}
    for key in ("is_success",):
        if key in final_info and final_info.get(f"_{key}", np.ones(i + 1, bool))[i]:
            out[key] = float(final_info[key][i])
    return out


def evaluate_policy(
    policy: Callable[[np.ndarray], np.ndarray], env_id: str, episodes: int = 10, seed: int = 0
) -> dict[str, list[float]]:
    """Run ``episodes`` episodes at once (env i seeded ``seed + i``) with a deterministic batched
    policy (``common.episodes.play``); the per-episode ``returns``, ``lengths`` and, if the env
    reports it, ``successes``."""
    envs = [make_env(env_id) for _ in range(episodes)]
    returns, lengths = np.zeros(episodes), np.zeros(episodes, np.int64)
    successes: dict[int, float] = {}
    try:
        for steps in play(envs, policy, [seed + i for i in range(episodes)]):
            for step in steps:
                if step.done:
                    returns[step.env], lengths[step.env] = step.episode_return, step.t
                    if "is_success" in step.info:
                        successes[step.env] = float(step.info["is_success"])
    finally:
        for env in envs:
            env.close()
    result = {"returns": returns.tolist(), "lengths": lengths.astype(float).tolist()}
    if successes:
        result["successes"] = [successes.get(i, 0.0) for i in range(episodes)]
    return result


def summarize(result: dict[str, list[float]], seed: int) -> dict:
    """``evaluate_policy``'s result with its means, as summary.json and ``tutor eval`` show it."""
    out = {
        "episodes": len(result["returns"]),
        "seed": seed,
        "mean_return": float(np.mean(result["returns"])),
        "returns": result["returns"],
        "mean_length": float(np.mean(result["lengths"])),
    }
    if "successes" in result:
        out["success_rate"] = float(np.mean(result["successes"]))
    return out


class PeriodicEvaluation:
    """Deterministic evaluation every ``every`` env steps (0 = never), on the run's evaluation
    seeds. Its metrics: ``eval_return``, ``eval_success`` (if the env reports successes) and
    ``eval_seconds`` (so a benchmark can take evaluation out of the training time)."""

    def __init__(self, env_id: str, every: int, episodes: int, seed: int) -> None:
        self.env_id, self.every, self.episodes = env_id, every, episodes
        self.seed = seed + EVAL_SEED_OFFSET
        self.next_step = every

    def due(self, step: int) -> bool:
        return self.every > 0 and step >= self.next_step

    def __call__(self, policy: Callable[[np.ndarray], np.ndarray], step: int) -> dict[str, float]:
        while self.next_step <= step:
            self.next_step += self.every
        start = time.perf_counter()
        result = evaluate_policy(policy, self.env_id, self.episodes, self.seed)
        out = {"eval_return": float(np.mean(result["returns"]))}
        if "successes" in result:
            out["eval_success"] = float(np.mean(result["successes"]))
        out["eval_seconds"] = time.perf_counter() - start
        return out
