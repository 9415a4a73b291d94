"""Off-policy benchmarks (issue 6): steps to the goal and wall time for DDPG, TD3 and SAC.

Each (row, seed) trains in a fresh Python process, so its wall time includes Python and JAX
start-up and every compilation (no persistent compilation cache). Every ``--eval-every`` env steps
the loop's periodic evaluation runs the deterministic actor over 10 episodes (seeds 10 000 +
seed + i, as the trainer does); the first evaluation that meets the goal gives "steps to goal". Evaluation time is
measured and left out of the training wall time. Rows with a speed comparison (Pendulum-v1) always
run their full budget; the others stop at the goal.

    python bench/train_offpolicy.py                          # every row, seeds 0 1 2
    python bench/train_offpolicy.py --rows sac-cartpole td3-pendulum --seeds 0
    python bench/train_offpolicy.py --rows sac-pendulum --sb3  # + SB3 SAC, rl-baselines3-zoo settings

``--sb3`` needs the optional ``compare`` extra (stable-baselines3 + torch==2.13.0); without it the
comparison is skipped and the output says so.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field

_T0 = time.perf_counter()  # the worker's clock starts before jax is imported

from mini_envs.catalog import CARTPOLE_CONTINUOUS as CARTPOLE  # noqa: E402
from mini_envs.catalog import PENDULUM, REACHER, Goal, goal_of  # noqa: E402  # noqa: E402


@dataclass(frozen=True)
class Row:
    algo: str
    env_id: str
    budget: int  # env steps
    seeds_needed: int  # of the seeds run
    overrides: dict = field(default_factory=dict)  # Config fields changed from the defaults
    full_budget: bool = False  # run the whole budget even after the goal (speed comparisons)

    @property
    def goal(self) -> Goal:
        """The env's goal, as mini_envs/catalog.py states it for every part of the tutor."""
        return goal_of(self.env_id)


ROWS: dict[str, Row] = {
    "sac-cartpole": Row("sac", CARTPOLE, 30_000, 3),
    "td3-cartpole": Row("td3", CARTPOLE, 40_000, 3),
    "ddpg-cartpole": Row("ddpg", CARTPOLE, 50_000, 2),
    # γ = 0.95 (a 1-second episode without terminal states) and 128x128 networks on the reacher,
    # chosen from seed-0 trials of SAC only; the trials and the 64x64 rows are in bench/RESULTS.md
    "sac-reacher": Row("sac", REACHER, 100_000, 3, {"gamma": 0.95, "hidden_sizes": (128, 128)}),
    "td3-reacher": Row("td3", REACHER, 100_000, 3, {"gamma": 0.95, "hidden_sizes": (128, 128)}),
    "sac-pendulum": Row("sac", PENDULUM, 20_000, 3, full_budget=True),
    "td3-pendulum": Row("td3", PENDULUM, 20_000, 3, full_budget=True),
    # the same 256x256 networks as SB3's MlpPolicy, for a like-for-like speed comparison
    "sac-pendulum-256": Row("sac", PENDULUM, 20_000, 3, {"hidden_sizes": (256, 256)}, full_budget=True),
}


def worker(name: str, seed: int, eval_every: int, settings: list[str] = ()) -> dict:
    """Train one row with one seed in this process; returns the measurements as a dict.

    The algorithm's own periodic evaluation (``config.eval_every``, 10 episodes on the trainer's
    evaluation seeds) gives the scores; its time is left out of the wall times."""
    import dataclasses
    import importlib

    from algorithms.common.jax_setup import set_xla_flags
    from algorithms.config import parse_config

    set_xla_flags()  # the trainer's XLA options, without the persistent cache (every run is cold)
    row = ROWS[name]
    module = importlib.import_module(f"algorithms.{row.algo}")
    base = dataclasses.replace(module.Config(), total_steps=row.budget, seed=seed,
                               eval_every=eval_every, eval_episodes=10, **row.overrides)
    config = parse_config(row.algo, settings, base=base)  # --set as `tutor train` reads it
    eval_seconds, evals, goal_step, goal_wall = 0.0, [], None, None
    events = module.train(config, row.env_id)
    for event in events:
        if event.kind != "update" or "eval_return" not in event.metrics:
            continue
        metrics = event.metrics
        eval_seconds += metrics["eval_seconds"]
        score = metrics["eval_success"] if row.goal.metric == "success" else metrics["eval_return"]
        evals.append((event.step, score))
        if goal_step is None and score >= row.goal.value:
            goal_step, goal_wall = event.step, time.perf_counter() - _T0 - eval_seconds
            if not row.full_budget:
                events.close()
                break
    return {
        "row": name,
        "seed": seed,
        "steps_to_goal": goal_step,
        "wall_to_goal": goal_wall,
        "wall_train": time.perf_counter() - _T0 - eval_seconds,
        "eval_seconds": eval_seconds,
        "final_score": evals[-1][1] if evals else None,
        "evals": evals,
    }


def sb3_worker(seed: int) -> dict:
    """SB3 SAC on Pendulum-v1 with rl-baselines3-zoo's settings (20k steps, learning_rate 1e-3,
    SB3 defaults otherwise), then the same deterministic 10-episode evaluation."""
    import numpy as np
    from stable_baselines3 import SAC

    from algorithms.common.evaluation import EVAL_SEED_OFFSET, evaluate_policy

    model = SAC("MlpPolicy", PENDULUM, learning_rate=1e-3, seed=seed, verbose=0, device="cpu")
    model.learn(total_timesteps=20_000)
    wall = time.perf_counter() - _T0

    def policy(obs):
        return model.predict(obs, deterministic=True)[0]

    result = evaluate_policy(policy, PENDULUM, 10, seed + EVAL_SEED_OFFSET)
    return {"row": "sb3-sac-pendulum", "seed": seed, "wall_train": wall,
            "final_score": float(np.mean(result["returns"]))}


def _spawn(args: list[str]) -> dict:
    here = os.path.dirname(os.path.abspath(__file__))
    env = dict(os.environ, PYTHONPATH=os.path.dirname(here) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, os.path.abspath(__file__), *args], capture_output=True,
                          text=True, env=env)
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _fmt_steps(results: list[dict]) -> str:
    return ", ".join("—" if r.get("steps_to_goal") is None else f"{r['steps_to_goal']:,}" for r in results)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", nargs="+", default=list(ROWS), choices=list(ROWS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--eval-every", type=int, default=2_000)
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                        help="Config overrides for every row, as `tutor train --set` takes them, "
                             "e.g. hidden_sizes=64,64")
    parser.add_argument("--sb3", action="store_true", help="add SB3 SAC on Pendulum-v1 (compare extra)")
    parser.add_argument("--json", metavar="PATH", help="also write every run's measurements (all evals)")
    parser.add_argument("--worker", nargs=2, metavar=("ROW", "SEED"), help=argparse.SUPPRESS)
    parser.add_argument("--sb3-worker", type=int, metavar="SEED", help=argparse.SUPPRESS)
    args = parser.parse_args()
    settings = [kv for kv in args.set if kv]
    if args.worker:
        print(json.dumps(worker(args.worker[0], int(args.worker[1]), args.eval_every, settings)))
        return
    if args.sb3_worker is not None:
        print(json.dumps(sb3_worker(args.sb3_worker)))
        return

    if settings:
        print(f"# config overrides for every row: {settings}")
    print(f"# off-policy benchmarks, seeds {args.seeds}, deterministic eval (10 episodes) every "
          f"{args.eval_every:,} steps; wall time per run includes start-up and compilation, not eval")
    print("| row | env | goal | budget | steps to goal (per seed) | met | wall to goal s (per seed) "
          "| train wall s (per seed) | last eval (per seed) |")
    print("|---|---|---|---|---|---|---|---|---|")
    ours: dict[str, list[dict]] = {}
    for name in args.rows:
        row = ROWS[name]
        results = [_spawn(["--worker", name, str(s), "--eval-every", str(args.eval_every),
                           "--set", *args.set]) for s in args.seeds]
        ours[name] = results
        errors = [r["error"] for r in results if "error" in r]
        if errors:
            print(f"| {name} | {row.env_id} | — | — | error: {errors[0]} | | | | |", flush=True)
            continue
        met = sum(r["steps_to_goal"] is not None for r in results)
        needed = row.seeds_needed if len(args.seeds) == 3 else len(args.seeds)
        verdict = f"{met}/{len(results)} ({'pass' if met >= needed else 'FAIL'}, need {needed})"
        goal = row.goal.describe()
        to_goal = ", ".join("—" if r["wall_to_goal"] is None else f"{r['wall_to_goal']:.0f}" for r in results)
        train = ", ".join(f"{r['wall_train']:.0f}" for r in results)
        last = ", ".join("—" if r["final_score"] is None else f"{r['final_score']:.2f}" if row.goal.metric == "success"
                         else f"{r['final_score']:.0f}" for r in results)
        print(f"| {name} | {row.env_id} | {goal} | {row.budget:,} | {_fmt_steps(results)} | {verdict} "
              f"| {to_goal} | {train} | {last} |", flush=True)

    if args.json:
        with open(args.json, "w") as fh:
            json.dump(ours, fh, indent=1)
    if not args.sb3:
        return
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError:
        print("\nSB3 comparison skipped: stable-baselines3/torch are not installed "
              "(pip install -e '.[compare]').")
        return
    sb3 = []
    for seed in args.seeds:
        sb3.append(_spawn(["--sb3-worker", str(seed)]))
        print(f"# SB3 seed {seed}: {json.dumps(sb3[-1])}", flush=True)
    print("\n| SAC, Pendulum-v1, 20k steps | train wall s (per seed) | mean | final eval return (per seed) | mean |")
    print("|---|---|---|---|---|")
    labelled = (("rl-tutor (JAX), 64x64 defaults", ours.get("sac-pendulum")),
                ("rl-tutor (JAX), 256x256 like SB3", ours.get("sac-pendulum-256")),
                ("SB3 + torch, zoo settings (256x256)", sb3))
    for label, results in labelled:
        if not results or any("error" in r for r in results):
            print(f"| {label} | not run | | | |")
            continue
        walls = [r["wall_train"] for r in results]
        finals = [r["final_score"] for r in results]
        print(f"| {label} | {', '.join(f'{w:.0f}' for w in walls)} | {sum(walls) / len(walls):.0f} | "
              f"{', '.join(f'{f:.0f}' for f in finals)} | {sum(finals) / len(finals):.0f} |")
    for name in ("sac-pendulum", "sac-pendulum-256"):
        if ours.get(name) and not any("error" in r for r in ours[name] + sb3):
            ratio = sum(r["wall_train"] for r in ours[name]) / sum(r["wall_train"] for r in sb3)
            verdict = ("" if name != "sac-pendulum-256" else
                       f"; goal ≤ 0.1x at SB3's network size -> {'PASS' if ratio <= 0.1 else 'FAIL'}")
            print(f"{name} / SB3 wall-time ratio for the same 20k steps: {ratio:.2f}x{verdict}")


if __name__ == "__main__":
    main()
