"""Measures env steps per second of the mini envs and of Gymnasium's CartPole-v1 in one process.

Every env is made with `gymnasium.make` (so each carries the same TimeLimit, OrderEnforcing and
PassiveEnvChecker wrappers) and driven by uniformly random actions drawn beforehand, resetting
whenever an episode ends, so the figures include resets at their natural rate. The envs take turns
in short rounds and each ratio is the median of the per-round ratios: on a shared, noisy machine
that is steadier than comparing two long runs made at different moments.

    python bench/env_steps.py            # 9 rounds of 20 000 steps per env
    python bench/env_steps.py --rounds 3 --steps 5000
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import gymnasium as gym
import numpy as np
import pymunk

import mini_envs  # noqa: F401  (the import registers the envs)

GYM_CARTPOLE = "CartPole-v1"
OURS = {
    "cartpole": "mini_envs/CartPole-v0",
    "cartpole_continuous": "mini_envs/CartPoleContinuous-v0",
    "reacher": "mini_envs/Reacher-v0",
}


def random_actions(env: gym.Env, count: int, seed: int) -> list:
    """`count` uniform actions from the env's action space, as the types an agent would pass."""
    rng = np.random.default_rng(seed)
    space = env.action_space
    if isinstance(space, gym.spaces.Discrete):
        return rng.integers(0, space.n, size=count).tolist()
    draws = rng.uniform(space.low, space.high, size=(count, *space.shape)).astype(space.dtype)
    return list(draws)


def steps_per_second(env: gym.Env, actions: list, seed: int) -> float:
    step, reset = env.step, env.reset
    reset(seed=seed)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = step(action)
        if terminated or truncated:
            reset()
    return len(actions) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=9)
    parser.add_argument("--steps", type=int, default=20_000, help="steps per env per round")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    ids = {"gymnasium_cartpole": GYM_CARTPOLE, **OURS}
    envs = {name: gym.make(env_id) for name, env_id in ids.items()}
    actions = {name: random_actions(env, args.steps, args.seed) for name, env in envs.items()}
    for name, env in envs.items():  # warm-up: imports, first-call checks of the passive checker
        steps_per_second(env, actions[name][:1000], args.seed)

    rates: dict[str, list[float]] = {name: [] for name in envs}
    for round_index in range(args.rounds):
        for name, env in envs.items():
            rates[name].append(steps_per_second(env, actions[name], args.seed + round_index))

    def median_ratio(a: str, b: str) -> float:
        return statistics.median(x / y for x, y in zip(rates[a], rates[b], strict=True))

    print(
        f"python {platform.python_version()}, gymnasium {gym.__version__}, pymunk {pymunk.version}, "
        f"numpy {np.__version__}; {args.rounds} rounds x {args.steps} random-action steps per env"
    )
    print(f"{'env':34} {'median steps/s':>15} {'min':>10} {'max':>10}")
    for name, env_id in ids.items():
        r = rates[name]
        print(f"{env_id:34} {statistics.median(r):15,.0f} {min(r):10,.0f} {max(r):10,.0f}")
    vs_gym = median_ratio("cartpole", "gymnasium_cartpole")
    continuous_vs_gym = median_ratio("cartpole_continuous", "gymnasium_cartpole")
    reacher_slowdown = median_ratio("cartpole", "reacher")
    print(f"ours CartPole-v0 / Gymnasium CartPole-v1:            {vs_gym:.2f}x  (goal >= 1.0x: {'met' if vs_gym >= 1.0 else 'NOT met'})")
    print(f"ours CartPoleContinuous-v0 / Gymnasium CartPole-v1:  {continuous_vs_gym:.2f}x")
    print(
        f"Reacher-v0 step time / our CartPole-v0 step time:    {reacher_slowdown:.2f}x  "
        f"(goal <= 2.0x: {'met' if reacher_slowdown <= 2.0 else 'NOT met'})"
    )
    for env in envs.values():
        env.close()


if __name__ == "__main__":
    main()
