"""Benchmark: the on-policy family on our mini envs, three seeds, deterministic evaluation.

    python bench/train_onpolicy.py                       # every row, seeds 0 1 2
    python bench/train_onpolicy.py --rows ppo-cartpole,sb3-ppo-cartpole --seeds 0

Each (row, seed) runs in a fresh worker process, one after another, so its wall time includes
Python and JAX start-up and compilation. The speed row, ppo-cartpole, runs every seed twice: with
an empty JAX compilation cache (cold: a user's very first run) and again with the cache that run
filled (warm: every later PPO run with the same shapes). The other rows share one cache that starts
empty for the invocation, so their first seed compiles cold and later seeds hit the cache.
During training the deterministic policy is evaluated every --eval-every env steps over 10
episodes; "steps to goal" is the first evaluation whose mean return reaches the row's goal, and
"wall to goal" is the time from the worker's first line to that evaluation *minus the time spent
evaluating* (the evaluations are the bench's instrument, not training; both sides are measured
this way). For the speed ratio each seed then gets --repeats more runs of ours (warm and cold) and
of SB3 that stop at the goal, interleaved, and the ratio compares per-seed medians (single runs on
this machine vary by about ±30%). The SB3 row runs Stable-Baselines3's PPO with rl-baselines3-zoo's CartPole-v1 settings
on the same env with the same evaluation; it needs the optional ``compare`` extra and says so when
it is missing.
"""

from __future__ import annotations

import time

_T0 = time.perf_counter()  # before any heavy import: wall times include start-up

import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

from mini_envs.catalog import goal_of  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
from mini_envs.catalog import CARTPOLE, REACHER  # noqa: E402
from mini_envs.catalog import CARTPOLE_CONTINUOUS as CONTINUOUS  # noqa: E402

EVAL_EPISODES = 10
EVAL_SEED = 10_000  # evaluation episodes are seeded EVAL_SEED + i, away from the training seeds
SOLVED = goal_of(CARTPOLE).value  # the cart-poles' goal in mini_envs/catalog.py (return 475)
# NPG and REINFORCE rows keep the bar issue 5 set for them, below the env's goal: a learning
# check on their slower methods, not a claim that they solve the env within the budget
LOWER_BAR = 400

ROWS: dict[str, dict] = {
    "ppo-cartpole": dict(algo="ppo", env=CARTPOLE, steps=100_000, goal=SOLVED, need=3),
    "trpo-cartpole": dict(algo="trpo", env=CARTPOLE, steps=150_000, goal=SOLVED, need=3),
    "npg-cartpole": dict(algo="npg", env=CARTPOLE, steps=200_000, goal=LOWER_BAR, need=3),
    "reinforce-cartpole": dict(algo="reinforce", env=CARTPOLE, steps=300_000, goal=LOWER_BAR, need=2),
    "reinforce-x10": dict(
        algo="reinforce", env=CARTPOLE, steps=150_000, goal=None, need=None, step_multiplier=10.0
    ),
    "ppo-continuous": dict(algo="ppo", env=CONTINUOUS, steps=200_000, goal=goal_of(CONTINUOUS).value, need=3),
    "ppo-reacher": dict(
        algo="ppo", env=REACHER, steps=500_000, goal=None, need=None, eval_every=50_000,
        overrides=dict(normalize_obs=True, gamma=0.99, gae_lambda=0.95, num_steps=64,
                       num_minibatches=8, learning_rate=3e-4, anneal_lr=False, init_log_std=-0.5),
    ),
    "sb3-ppo-cartpole": dict(algo="sb3-ppo", env=CARTPOLE, steps=100_000, goal=SOLVED, need=None),
}


# --- workers (one process per row and seed) --------------------------------------------------------
def evaluate(policy, env_id: str) -> dict:
    import numpy as np

    from algorithms.common.evaluation import evaluate_policy

    result = evaluate_policy(policy, env_id, EVAL_EPISODES, EVAL_SEED)
    out = {"return": float(np.mean(result["returns"]))}
    if "successes" in result:
        out["success"] = float(np.mean(result["successes"]))
    return out


def worker(row_name: str, seed: int, eval_every: int, stop_at_goal: bool = False) -> dict:
    import dataclasses

    import numpy as np

    from algorithms import interface
    from algorithms.common.jax_setup import configure_jax

    configure_jax()
    row = ROWS[row_name]
    module = interface.load_algorithm(row["algo"])
    overrides = dict(row.get("overrides", {}))
    if "step_multiplier" in row:
        overrides["learning_rate"] = module.Config().learning_rate * row["step_multiplier"]
    config = module.Config(
        total_steps=row["steps"], seed=seed, eval_every=row.get("eval_every", eval_every),
        eval_episodes=EVAL_EPISODES, **overrides,
    )
    evals, curve, returns = [], [], []
    eval_seconds = 0.0
    for event in module.train(config, row["env"]):
        if event.kind == "episode":
            returns.append(event.episode_return)
        elif event.kind == "update":
            if returns:
                curve.append((event.step, float(np.mean(returns[-10:]))))
            if "eval_return" in event.metrics:
                eval_seconds += event.metrics["eval_seconds"]
                evals.append({
                    "step": event.step, "return": event.metrics["eval_return"],
                    "success": event.metrics.get("eval_success"),
                    "wall": time.perf_counter() - _T0 - eval_seconds,
                })
                if stop_at_goal and evals[-1]["return"] >= row["goal"]:
                    return {"evals": evals, "wall": time.perf_counter() - _T0}
    final = evaluate(module.make_policy(event.params, row["env"], config), row["env"])
    return {
        "config": dataclasses.asdict(config), "evals": evals, "curve": curve, "final": final,
        "wall": time.perf_counter() - _T0, "steps": event.step, "reason": event.reason,
    }


def sb3_worker(row_name: str, seed: int, eval_every: int, stop_at_goal: bool = False) -> dict:
    """SB3 PPO with rl-baselines3-zoo's CartPole-v1 hyperparameters, evaluated like ours."""
    try:
        import gymnasium as gym
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.env_util import make_vec_env
    except ImportError as exc:
        return {"missing": f"stable-baselines3 is not installed ({exc}); "
                           "pip install -e '.[compare]' to run this row"}
    import numpy as np
    import torch

    import mini_envs

    mini_envs.register()
    torch.set_num_threads(1)
    row = ROWS[row_name]
    gym.make(row["env"])  # fail early on an unknown id

    def linear(start):
        return lambda progress: progress * start

    # rl-baselines3-zoo hyperparams/ppo.yml, CartPole-v1
    model = PPO(
        "MlpPolicy", make_vec_env(row["env"], n_envs=8, seed=seed), n_steps=32, batch_size=256,
        gae_lambda=0.8, gamma=0.98, n_epochs=20, ent_coef=0.0, learning_rate=linear(0.001),
        clip_range=linear(0.2), seed=seed, device="cpu", verbose=0,
    )
    evals: list[dict] = []
    eval_seconds = [0.0]

    def policy(obs):
        return model.predict(obs, deterministic=True)[0]

    class Evaluate(BaseCallback):
        def __init__(self):
            super().__init__()
            self.next_eval = eval_every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_eval:
                # once the goal has been reached, evaluate ten times less often (SB3's
                # per-step predict makes each evaluation cost about a second)
                reached = any(e["return"] >= (row["goal"] or float("inf")) for e in evals)
                self.next_eval += eval_every * (10 if reached else 1)
                start = time.perf_counter()
                result = evaluate(policy, row["env"])
                eval_seconds[0] += time.perf_counter() - start
                evals.append({"step": self.num_timesteps, "return": result["return"],
                              "wall": time.perf_counter() - _T0 - eval_seconds[0]})
                if stop_at_goal and result["return"] >= row["goal"]:
                    return False  # stops model.learn
            return True

    model.learn(total_timesteps=row["steps"], callback=Evaluate())
    if stop_at_goal:
        return {"evals": evals, "wall": time.perf_counter() - _T0}
    final = evaluate(policy, row["env"])
    return {"evals": evals, "curve": [], "final": final, "wall": time.perf_counter() - _T0,
            "steps": row["steps"], "reason": "budget", "torch": torch.__version__,
            "np": np.__version__}


# --- the driver ----------------------------------------------------------------------------------------
def run_worker(row: str, seed: int, eval_every: int, cache: str, stop_at_goal: bool = False) -> dict:
    env = dict(os.environ, RL_TUTOR_JAX_CACHE=cache, PYTHONPATH=str(REPO))
    command = [sys.executable, __file__, "--worker", row, str(seed), "--eval-every", str(eval_every)]
    proc = subprocess.run(
        command + (["--stop-at-goal"] if stop_at_goal else []),
        capture_output=True, text=True, env=env, cwd=REPO,
    )
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def steps_to_goal(result: dict, goal: float) -> tuple[int | None, float | None]:
    for e in result["evals"]:
        if e["return"] >= goal:
            return e["step"], e["wall"]
    return None, None


def sparkline(values: list[float], lo: float = 0.0, hi: float = 500.0, width: int = 60) -> str:
    blocks = "▁▂▃▄▅▆▇█"
    if not values:
        return ""
    step = max(1, len(values) // width)
    picked = [max(values[i:i + step]) for i in range(0, len(values), step)]
    return "".join(blocks[min(7, int((v - lo) / (hi - lo) * 8))] for v in picked)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", default=",".join(ROWS), help="comma-separated row names")
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--eval-every", type=int, default=1_000)
    parser.add_argument(
        "--repeats", type=int, default=2,
        help="extra runs per seed for the speed ratio, each stopping at the goal (ours warm, "
             "ours cold, SB3, interleaved); the ratio uses each seed's median",
    )
    parser.add_argument("--worker", nargs=2, metavar=("ROW", "SEED"))
    parser.add_argument("--stop-at-goal", action="store_true")
    args = parser.parse_args()
    if args.worker:
        row, seed = args.worker[0], int(args.worker[1])
        fn = sb3_worker if ROWS[row]["algo"] == "sb3-ppo" else worker
        print(json.dumps(fn(row, seed, args.eval_every, args.stop_at_goal)))
        return

    rows = [r.strip() for r in args.rows.split(",") if r.strip()]
    unknown = [r for r in rows if r not in ROWS]
    if unknown:
        parser.error(f"unknown rows {unknown}; choose from {list(ROWS)}")
    seeds = [int(s) for s in args.seeds.split(",")]
    shared_cache = tempfile.mkdtemp(prefix="rl-tutor-bench-jax-")
    print(f"# bench/train_onpolicy.py  seeds {seeds}  eval every {args.eval_every} steps, "
          f"{EVAL_EPISODES} deterministic episodes; wall to goal excludes evaluation time")
    print("# JAX compilation cache: ppo-cartpole runs each seed twice, cold (a fresh cache) then "
          "warm (the cache that run filled); other rows share one cache, fresh for this "
          f"invocation ({shared_cache})")
    print(f"{'row':20} {'seed':>4} {'goal':>5} {'budget':>8} {'steps to goal':>13} "
          f"{'wall to goal':>12} {'final eval':>10} {'wall':>7}  note")
    summary: dict[str, list] = {}
    seed_caches: dict[int, str] = {}
    for row_name in rows:
        row = ROWS[row_name]
        labels = ["cold", "warm"] if row_name == "ppo-cartpole" else [None]
        for label in labels:
            name = f"{row_name} {label}" if label else row_name
            for seed in seeds:
                if label is None:
                    cache = shared_cache
                elif label == "cold":
                    cache = seed_caches[seed] = tempfile.mkdtemp(prefix=f"rl-tutor-bench-jax-{seed}-")
                else:
                    cache = seed_caches[seed]  # the one its cold run filled
                result = run_worker(row_name, seed, args.eval_every, cache)
                summary.setdefault(name, []).append(result)
                print_result(name, row, seed, result)
            if row.get("step_multiplier"):
                done = [r for r in summary[name] if "curve" in r]
                print(f"{'':20} the collapse (rise, then the second half below half the peak): "
                      f"{sum(collapsed(r['curve']) for r in done)}/{len(done)} seeds")
            if row.get("need"):
                ok = sum(
                    1 for r in summary[name]
                    if "evals" in r and steps_to_goal(r, row["goal"])[0] is not None
                )
                verdict = ("PASS" if ok >= row["need"] else "FAIL") if len(seeds) >= 3 else (
                    "no verdict (the goal is stated for 3 seeds)")
                print(f"{'':20} goal {row['goal']} within {row['steps']:,} steps: {ok}/{len(seeds)} "
                      f"seeds (needs {row['need']}/3) -> {verdict}")
    if "ppo-cartpole" in rows and "sb3-ppo-cartpole" in rows:
        speed(summary, seeds, seed_caches, args.eval_every, args.repeats)


def speed(summary: dict, seeds: list[int], caches: dict[int, str], eval_every: int,
          repeats: int) -> None:
    """The speed goal. Single runs on this machine vary by ±30%, so each seed gets ``repeats``
    more runs of each kind that stop at the goal, interleaved (the order alternates by round),
    and the ratio compares per-seed medians: mean over seeds of ours / mean over seeds of SB3's."""
    kinds = {"ours warm": "ppo-cartpole warm", "ours cold": "ppo-cartpole cold",
             "SB3": "sb3-ppo-cartpole"}
    walls = {kind: {seed: [] for seed in seeds} for kind in kinds}
    for kind, name in kinds.items():
        for seed, result in zip(seeds, summary.get(name, []), strict=False):
            if "evals" in result:
                walls[kind][seed].append(steps_to_goal(result, SOLVED)[1])
    for round_ in range(repeats):
        for seed in seeds:
            order = list(kinds) if round_ % 2 else list(reversed(kinds))
            for kind in order:
                row = "sb3-ppo-cartpole" if kind == "SB3" else "ppo-cartpole"
                cache = (tempfile.mkdtemp(prefix=f"rl-tutor-bench-jax-{seed}-") if kind == "ours cold"
                         else caches.get(seed, ""))
                result = run_worker(row, seed, eval_every, cache, stop_at_goal=True)
                if "evals" in result:
                    walls[kind][seed].append(steps_to_goal(result, SOLVED)[1])
    print(f"\n# speed: wall to 475 per run (the first from the table above, then {repeats} more "
          "that stop at the goal), per-seed median after the arrow")
    print(f"{'seed':>4}  " + "  ".join(f"{kind:>28}" for kind in kinds))
    medians: dict[str, list[float]] = {kind: [] for kind in kinds}
    for seed in seeds:
        cells = []
        for kind in kinds:
            runs = walls[kind][seed]
            if runs and None not in runs:
                medians[kind].append(statistics.median(runs))
                cells.append(" ".join(f"{w:.2f}" for w in runs) + f" -> {medians[kind][-1]:.2f}")
            else:
                cells.append("missing or not reached")
        print(f"{seed:>4}  " + "  ".join(f"{c:>28}" for c in cells))
    theirs = medians["SB3"]
    # issue 12's goals: at most 0.25x SB3's wall time with a warm cache, 0.5x on a first run
    for kind, label, goal in (("ours warm", "warm", 0.25), ("ours cold", "cold", 0.5)):
        ours = medians[kind]
        if len(ours) == len(theirs) == len(seeds):
            ratio = (sum(ours) / len(ours)) / (sum(theirs) / len(theirs))
            print(f"speed, {label} cache: our PPO reaches 475 in {ratio:.2f}x SB3 PPO's wall time "
                  f"(per-seed medians, mean over seeds; goal ≤ {goal}) -> "
                  f"{'PASS' if ratio <= goal else 'FAIL'}")
        else:
            print(f"speed, {label} cache: no ratio (a run did not reach 475 or SB3 is missing)")


def collapsed(curve: list[tuple[int, float]]) -> bool:
    """Chapter 0's cliff in a return curve (10-episode moving average by env step): it rises to
    at least twice where it started, that peak comes in the first half of the run, and the whole
    second half stays below half of the peak."""
    values = [v for _, v in curve]
    if len(values) < 4:
        return False
    half = len(values) // 2
    peak = max(values[:half])
    return peak >= 2 * values[0] and max(values[half:]) < 0.5 * peak


def print_result(name: str, row: dict, seed: int, result: dict) -> None:
    if "missing" in result or "error" in result:
        print(f"{name:20} {seed:>4}  {result.get('missing') or result.get('error')}", flush=True)
        return
    goal = row["goal"]
    reached, wall_goal = steps_to_goal(result, goal) if goal else (None, None)
    final = result["final"]
    note = ""
    if row.get("step_multiplier"):
        values = [v for _, v in result["curve"]]
        peak = max(values)
        peak_at = result["curve"][values.index(peak)][0]
        tail = values[len(values) // 2:]
        note = (f"{'collapse' if collapsed(result['curve']) else 'no clean collapse'}: "
                f"peak {peak:.0f} at {peak_at:,} steps, then max {max(tail):.0f} / "
                f"mean {sum(tail) / len(tail):.1f} over the second half  "
                f"{sparkline(values)}")
    if "success" in final:
        note += f"success rate {final['success']:.0%}"
    print(
        f"{name:20} {seed:>4} {goal or '-':>5} {row['steps']:>8,} "
        f"{(f'{reached:,}' if reached else ('-' if not goal else 'not reached')):>13} "
        f"{(f'{wall_goal:.2f} s' if wall_goal else '-'):>12} {final['return']:>10.1f} "
        f"{result['wall']:>6.1f}s  {note}",
        flush=True,
    )


if __name__ == "__main__":
    main()
