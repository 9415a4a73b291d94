"""Env steps per second: the mini envs on both physics paths, and Gymnasium's CartPole-v1.

Each mini env runs twice: on its default fast path (`mini_envs/_fast_step.py`) and with
``public_physics=True``, the plain-pymunk reference, so the run shows what the fast path buys.
Every env is made with `gymnasium.make` (so each carries the same TimeLimit, OrderEnforcing and
PassiveEnvChecker wrappers) and driven by uniformly random actions drawn beforehand, resetting
whenever an episode ends, so the figures include resets at their natural rate. Time is this
process's CPU time, so other jobs on a shared machine are not counted; the envs also take turns in
short rounds and each ratio is the median of the per-round ratios, which is steadier than comparing
two long runs made at different moments.

    python bench/env_steps.py            # 9 rounds of 20 000 steps per env and path
    python bench/env_steps.py --rounds 3 --steps 5000
    python bench/env_steps.py --unwrapped   # the envs alone, without make's wrappers

It prints steps/s per env and path, then the ratios behind the goals in bench/RESULTS.md (our
CartPole-v0 >= 1.0x CartPole-v1, the reacher's step time <= 2.0x our cart-pole's) on each path and
each env's fast-path speed-up over its public path.

    python bench/env_steps.py --vector 8 64   # the cart-pole and the reacher as the rollouts step them

``--vector N ...`` times the vector envs of N sub-envs instead (``--vector-envs`` picks the env
ids, the cart-pole and the reacher by default): SyncVectorEnv over `gymnasium.make` (what the
rollouts stepped before) against the batched env `make_vector_env` picks
(`mini_envs.cartpole_vector`, `mini_envs.reacher_vector`: what they step now, bit for bit the same
numbers), in env steps (N per vector step) per second of CPU time, interleaved rounds, both on the
fast physics path.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pymunk

import mini_envs
from mini_envs.catalog import CARTPOLE, CARTPOLE_CONTINUOUS, GYM_CARTPOLE, REACHER  # noqa: E402

mini_envs.register()

OURS = {
    "cartpole": CARTPOLE,
    "cartpole_continuous": CARTPOLE_CONTINUOUS,
    "reacher": REACHER,
}
PATHS = {"fast": False, "public": True}  # path name -> the envs' public_physics argument


def random_actions(env: gym.Env, count: int, seed: int) -> list:
    """`count` uniform actions from the env's action space, as the types an agent would pass."""
    rng = np.random.default_rng(seed)
    space = env.action_space
    if isinstance(space, gym.spaces.Discrete):
        return rng.integers(0, space.n, size=count).tolist()
    draws = rng.uniform(space.low, space.high, size=(count, *space.shape)).astype(space.dtype)
    return list(draws)


class _Limited:
    """env.unwrapped plus a bare step counter, so episodes still end at the registered limit."""

    def __init__(self, env: gym.Env, limit: int) -> None:
        self.env, self.limit, self.count = env, limit, 0
        self.action_space = env.action_space

    def reset(self, **kwargs):
        self.count = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.count += 1
        return obs, reward, terminated, truncated or self.count >= self.limit, info

    def close(self) -> None:
        self.env.close()


def steps_per_second(env: gym.Env, actions: list, seed: int) -> float:
    step, reset = env.step, env.reset
    reset(seed=seed)
    start = time.process_time()
    for action in actions:
        _, _, terminated, truncated, _ = step(action)
        if terminated or truncated:
            reset()
    return len(actions) / (time.process_time() - start)


def vector_rates(env_id: str, num_envs: int, rounds: int, steps: int, seed: int) -> dict[str, list[float]]:
    """Env steps per CPU second of an env's two vector envs at ``num_envs`` sub-envs: SyncVectorEnv
    over ``gymnasium.make`` and the batched one ``make_vector_env`` picks; each round runs ``steps``
    env steps (rounded to whole vector steps) of each, alternating."""
    import os

    from algorithms.common.envs import VECTOR_ENV_VARIABLE, make_vector_env

    os.environ.pop(VECTOR_ENV_VARIABLE, None)
    envs = {
        "SyncVectorEnv": gym.vector.SyncVectorEnv([lambda: gym.make(env_id) for _ in range(num_envs)],
                                                  autoreset_mode=gym.vector.AutoresetMode.SAME_STEP),
        "batched": make_vector_env(env_id, num_envs),
    }
    count = max(1, steps // num_envs)
    space = envs["batched"].action_space
    space.seed(seed)
    actions = [space.sample() for _ in range(count)]  # uniformly random, drawn beforehand
    rates: dict[str, list[float]] = {name: [] for name in envs}
    for round_index in range(rounds + 1):  # round 0 warms up
        for name, env in (envs.items() if round_index % 2 else reversed(envs.items())):
            env.reset(seed=seed + round_index)
            start = time.process_time()
            for action in actions:
                env.step(action)
            if round_index:
                rates[name].append(count * num_envs / (time.process_time() - start))
    for env in envs.values():
        env.close()
    return rates


def vector_main(env_ids: list[str], sizes: list[int], rounds: int, steps: int, seed: int) -> None:
    print(f"python {platform.python_version()}, gymnasium {gym.__version__}, pymunk {pymunk.version}, "
          f"numpy {np.__version__}; vector envs, {rounds} rounds x {steps} env steps "
          "of uniformly random actions per vector env, fast physics path; env steps per CPU second")
    print(f"{'env':26} {'sub-envs':>8} {'SyncVectorEnv median':>21} {'batched median':>15} {'ratio':>7}")
    for env_id in env_ids:
        for n in sizes:
            rates = vector_rates(env_id, n, rounds, steps, seed)
            ratio = statistics.median(b / a for a, b in zip(rates["SyncVectorEnv"], rates["batched"],
                                                             strict=True))
            print(f"{env_id:26} {n:>8} {statistics.median(rates['SyncVectorEnv']):>21,.0f} "
                  f"{statistics.median(rates['batched']):>15,.0f} {ratio:>6.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=9)
    parser.add_argument("--steps", type=int, default=20_000, help="steps per env per round")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--unwrapped", action="store_true", help="time env.unwrapped (the loop still ends episodes at the step limit)"
    )
    parser.add_argument("--vector", type=int, nargs="+", metavar="N",
                        help="time the vector envs at these numbers of sub-envs instead")
    parser.add_argument("--vector-envs", default=f"{CARTPOLE},{REACHER}",
                        help="with --vector: the env ids, comma-separated")
    args = parser.parse_args()
    if args.vector:
        vector_main(args.vector_envs.split(","), args.vector, args.rounds, args.steps, args.seed)
        return

    # name -> (label, env); "cartpole/fast" is our CartPole-v0 on the fast path
    made = {"gymnasium": (GYM_CARTPOLE, gym.make(GYM_CARTPOLE))}
    for short, env_id in OURS.items():
        for path, public in PATHS.items():
            made[f"{short}/{path}"] = (f"{env_id} {path}", gym.make(env_id, public_physics=public))
    labels = {name: label for name, (label, _) in made.items()}
    envs = {name: env for name, (_, env) in made.items()}
    if args.unwrapped:  # the envs alone, without make's TimeLimit/OrderEnforcing/PassiveEnvChecker
        envs = {name: _Limited(env.unwrapped, env.spec.max_episode_steps) for name, env in envs.items()}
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
        f"numpy {np.__version__}; {args.rounds} rounds x {args.steps} random-action steps per env; "
        + ("env.unwrapped" if args.unwrapped else "gymnasium.make with its default wrappers")
    )
    print(f"{'env':40} {'median steps/s':>15} {'min':>10} {'max':>10}")
    for name, label in labels.items():
        r = rates[name]
        print(f"{label:40} {statistics.median(r):15,.0f} {min(r):10,.0f} {max(r):10,.0f}")

    def ratios(a: str, b: str, goal: Callable[[float], bool] | None = None) -> str:
        """`a`'s rate over `b`'s on each path (Gymnasium's env has one); '!' marks a missed goal."""
        cells = []
        for path in PATHS:
            ratio = median_ratio(f"{a}/{path}", b if b == "gymnasium" else f"{b}/{path}")
            cells.append(f"{ratio:.2f}x" + ("!" if goal and not goal(ratio) else ""))
        return f"{cells[0]:>7} {cells[1]:>7}"

    print(f"{'ratio (median over rounds)':56} {'fast':>7} {'public':>7}")
    print(f"{'ours CartPole-v0 / Gymnasium CartPole-v1 (goal >= 1.0x)':56} {ratios('cartpole', 'gymnasium', lambda r: r >= 1.0)}")
    print(f"{'ours CartPoleContinuous-v0 / Gymnasium CartPole-v1':56} {ratios('cartpole_continuous', 'gymnasium')}")
    # our cart-pole's rate over the reacher's = the reacher's step time over the cart-pole's
    print(f"{'Reacher-v0 step time / our CartPole-v0 (goal <= 2.0x)':56} {ratios('cartpole', 'reacher', lambda r: r <= 2.0)}")
    for short, env_id in OURS.items():
        print(f"{env_id + ' fast path / public path':56} {median_ratio(f'{short}/fast', f'{short}/public'):>6.2f}x")
    print("('!' marks a ratio that misses its goal)")
    for env in envs.values():
        env.close()


if __name__ == "__main__":
    main()
