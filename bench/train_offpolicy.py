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
    # chosen from seed-0 trials of SAC only; the trials and the 64x64 rows are in bench/RESULTS.md;
    # the same as algorithms/config/tuned.py's (what the Train form and `tutor train` use there)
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


def cost_worker(name: str, calls: int = 40) -> dict:
    """What the row's compiled update costs, by XLA's own count: the FLOPs of one gradient update
    (``cost_analysis`` of the algorithm's ``update_one`` compiled alone), the seconds one update
    takes alone (``calls`` timed calls on random batches, after a
    warm-up call), and the CPU's float32 peak two ways: on paper (cores x clock x 32 FLOPs per
    cycle: two 256-bit FMA units, as AVX2 cores since Intel's Haswell and AMD's Zen 2 have) and
    as XLA reaches it on a 1024x1024 matmul."""
    import dataclasses
    import importlib

    import jax
    import jax.numpy as jnp
    import numpy as np

    from algorithms.common.envs import make_env
    from algorithms.common.jax_setup import set_xla_flags
    from algorithms.common.offpolicy import ActionBox
    from algorithms.common.replay import ReplayBuffer

    set_xla_flags()
    row = ROWS[name]
    module = importlib.import_module(f"algorithms.{row.algo}")
    config = dataclasses.replace(module.Config(), total_steps=row.budget, **row.overrides)
    env = make_env(row.env_id)
    obs_dim, box = int(np.prod(env.observation_space.shape)), ActionBox.of(env.action_space)
    rng = np.random.default_rng(0)
    state = module.init_state(config, rng, obs_dim, box)
    buffer = ReplayBuffer(obs_dim, box.dim, 10_000, seed=0)
    for _ in range(2_000):
        buffer.add(rng.normal(size=obs_dim).astype(np.float32), rng.uniform(box.low, box.high),
                   float(rng.normal()), rng.normal(size=obs_dim).astype(np.float32), False)
    fused = max(1, round(config.update_every * config.updates_per_step))
    batches = jax.device_put(buffer.sample(config.batch_size, fused))
    compiled = module.update.lower(state, batches, config, box).compile()
    # one gradient update alone (``update_one``, what the fused call scans over): XLA counts a
    # loop's body once, whatever its trip count, so the fused program's count is not per call
    one = jax.jit(module.update_one, static_argnames=("config", "box"))
    single = jax.tree.map(lambda x: x[0], batches)
    analysis = one.lower(state, single, config, box).compile().cost_analysis()
    analysis = analysis[0] if isinstance(analysis, list | tuple) else analysis
    flops = float(analysis["flops"])
    jax.block_until_ready(compiled(state, batches))
    start = time.perf_counter()
    for _ in range(calls):
        state, _metrics = compiled(state, batches)
    jax.block_until_ready(state)
    alone = (time.perf_counter() - start) / (calls * fused)

    a = jnp.asarray(rng.normal(size=(1024, 1024)), jnp.float32)
    matmul = jax.jit(lambda x: x @ x).lower(a).compile()
    jax.block_until_ready(matmul(a))
    start = time.perf_counter()
    for _ in range(20):
        out = matmul(a)
    jax.block_until_ready(out)
    matmul_rate = 20 * 2 * 1024 ** 3 / (time.perf_counter() - start)
    cores = os.cpu_count() or 1
    mhz = None
    with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
        for line in cpuinfo:
            if line.startswith("cpu MHz"):
                mhz = float(line.split(":")[1])
                break
    return {"flops_per_update": flops, "fused": fused, "seconds_per_update_alone": alone,
            "paper_peak": cores * (mhz or 0.0) * 1e6 * 32, "matmul_rate": matmul_rate,
            "cores": cores, "mhz": mhz}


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
    parser.add_argument("--cost-worker", metavar="ROW", help=argparse.SUPPRESS)
    parser.add_argument("--cost-only", action="store_true",
                        help="only XLA's cost analysis of sac-pendulum-256's update, timed alone")
    args = parser.parse_args()
    if args.cost_worker:
        print(json.dumps(cost_worker(args.cost_worker)))
        return
    if args.cost_only:
        cost_line([])
        return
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
                       f"; goal ≤ 0.5x at SB3's network size -> {'PASS' if ratio <= 0.5 else 'FAIL'}")
            print(f"{name} / SB3 wall-time ratio for the same 20k steps: {ratio:.2f}x{verdict}")
    if ours.get("sac-pendulum-256") and not any("error" in r for r in ours["sac-pendulum-256"]):
        cost_line(ours["sac-pendulum-256"])


def cost_line(results: list[dict]) -> None:
    """The second figure for SAC at 256x256: the fraction of the CPU's float32 peak it reaches,
    since arithmetic, not SB3, is the limit there."""
    cost = _spawn(["--cost-worker", "sac-pendulum-256"])
    if "error" in cost:
        print(f"cost analysis failed: {cost['error']}")
        return
    row = ROWS["sac-pendulum-256"]
    updates = gradient_updates(row)
    flops, peak, reached = cost["flops_per_update"], cost["paper_peak"], cost["matmul_rate"]
    alone_rate = flops / cost["seconds_per_update_alone"]
    print(f"\n# XLA's cost analysis of sac-pendulum-256's gradient update (update_one compiled "
          f"alone): {flops / 1e9:.3f} GFLOP; the loop fuses {cost['fused']} per call")
    print(f"# float32 peak: on paper {peak / 1e9:.0f} GFLOP/s ({cost['cores']} cores x "
          f"{cost['mhz']:.0f} MHz x 32 FLOPs/cycle, two 256-bit FMA units); XLA on a 1024x1024 "
          f"matmul {reached / 1e9:.0f} GFLOP/s")
    print(f"the update alone: {cost['seconds_per_update_alone'] * 1e3:.2f} ms, "
          f"{alone_rate / 1e9:.0f} GFLOP/s = {alone_rate / peak:.0%} of the paper peak, "
          f"{alone_rate / reached:.0%} of the matmul's")
    if results:
        run_rate = flops * updates / (sum(r["wall_train"] for r in results) / len(results))
        print(f"the whole run ({updates:,} updates in the train wall time, start-up, compilation "
              f"and acting included): {run_rate / 1e9:.0f} GFLOP/s = {run_rate / peak:.0%} of the "
              f"paper peak, {run_rate / reached:.0%} of the matmul's")


def gradient_updates(row: Row) -> int:
    """The gradient updates a full-budget run makes: updates_per_step for each step after the
    warm-up, in calls of update_every steps."""
    import dataclasses
    import importlib

    config = dataclasses.replace(importlib.import_module(f"algorithms.config.{row.algo}").Config(),
                                 **row.overrides)
    calls = sum(1 for step in range(config.warmup_steps, row.budget + 1)
                if step % config.update_every == 0)
    return calls * max(1, round(config.update_every * config.updates_per_step))


if __name__ == "__main__":
    main()
