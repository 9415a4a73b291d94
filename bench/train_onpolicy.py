"""Benchmark: the on-policy family on our mini envs, three seeds, deterministic evaluation.

    python bench/train_onpolicy.py                       # every row, seeds 0 1 2
    python bench/train_onpolicy.py --rows ppo-cartpole,sb3-ppo-cartpole --seeds 0
    python bench/train_onpolicy.py --rows ppo-reacher,sac-reacher --eval-every 5000
    python bench/train_onpolicy.py --rows ppo-reacher --ablation --eval-every 5000

The reacher rows train with the settings tuned for the reacher (``algorithms/config/tuned.py``, as
``tutor train ppo --env mini_envs/Reacher-v0`` does) and count success (fingertip within 2 cm at
the episode's end, ``mini_envs.catalog``'s goal of 80%) instead of return; their final evaluation
is over 100 episodes. The sac-reacher row runs ``bench/train_offpolicy.py``'s worker (its own
settings, stopping at the goal, compiling cold), so PPO's wall time to the goal stands beside
SAC's from the same invocation on the same machine. ``--ablation`` then trains ppo-reacher once
per lever with that one setting put back to PPO's default (or a tried setting added), and prints
what each lever bought.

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
import math  # noqa: E402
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

REACHER_GOAL = goal_of(REACHER).value  # success rate 0.8
FINAL_EPISODES = 10  # the final evaluation's episodes; the reacher rows use REACHER_FINAL_EPISODES
REACHER_FINAL_EPISODES = 100

ROWS: dict[str, dict] = {
    "ppo-cartpole": dict(algo="ppo", env=CARTPOLE, steps=100_000, goal=SOLVED, need=3),
    "trpo-cartpole": dict(algo="trpo", env=CARTPOLE, steps=150_000, goal=SOLVED, need=3),
    "npg-cartpole": dict(algo="npg", env=CARTPOLE, steps=200_000, goal=LOWER_BAR, need=3),
    "reinforce-cartpole": dict(algo="reinforce", env=CARTPOLE, steps=300_000, goal=LOWER_BAR, need=2),
    "reinforce-x10": dict(
        algo="reinforce", env=CARTPOLE, steps=150_000, goal=None, need=None, step_multiplier=10.0
    ),
    "ppo-continuous": dict(algo="ppo", env=CONTINUOUS, steps=200_000, goal=goal_of(CONTINUOUS).value, need=3),
    # steps=None: the budget tuned for the env (config/tuned.py); metric "success": the goal is a
    # success rate, read from the evaluations' eval_success
    "ppo-reacher": dict(algo="ppo", env=REACHER, steps=None, goal=REACHER_GOAL, metric="success", need=3),
    "trpo-reacher": dict(algo="trpo", env=REACHER, steps=None, goal=REACHER_GOAL, metric="success", need=None),
    "npg-reacher": dict(algo="npg", env=REACHER, steps=None, goal=REACHER_GOAL, metric="success", need=None),
    "reinforce-reacher": dict(algo="reinforce", env=REACHER, steps=None, goal=REACHER_GOAL, metric="success",
                              need=None),
    # bench/train_offpolicy.py's row of the same name, run by its own worker (see run_worker)
    "sac-reacher": dict(algo="sac", env=REACHER, steps=100_000, goal=REACHER_GOAL, metric="success",
                        need=3, offpolicy=True),
    "sb3-ppo-cartpole": dict(algo="sb3-ppo", env=CARTPOLE, steps=100_000, goal=SOLVED, need=None),
}
for _row in ROWS.values():
    _row.setdefault("metric", "return")

#: ``--ablation``: ppo-reacher with one lever changed, name -> (Config changes, env variables).
#: Each tuned setting goes back to PPO's default; the last rows add what was tried and not kept.
ABLATIONS: dict[str, tuple[dict, dict]] = {
    "the tuned settings": ({}, {}),
    "SyncVectorEnv, not the batched env": ({}, {"RL_TUTOR_VECTOR_ENV": "sync"}),
    "no log σ floor": (dict(log_std_floor=None), {}),
    "γ = 0.98, PPO's default": (dict(gamma=0.98), {}),
    "λ = 0.8, PPO's default": (dict(gae_lambda=0.8), {}),
    "α = 1e-3, PPO's default": (dict(learning_rate=1e-3), {}),
    "log σ starts at 0, PPO's default": (dict(init_log_std=0.0), {}),
    "no observation normalisation": (dict(normalize_obs=False), {}),
    "8 envs x 32 steps, PPO's default": (dict(num_envs=8, num_steps=32), {}),
    "5 epochs of 2 minibatches": (dict(update_epochs=5, num_minibatches=2), {}),
    "+ reward normalisation": (dict(normalize_rewards=True), {}),
    "+ 128x128 networks": (dict(hidden_sizes=(128, 128)), {}),
    "PPO's defaults (none of the above)": ("defaults", {}),
}


# --- workers (one process per row and seed) --------------------------------------------------------
def evaluate(policy, env_id: str, episodes: int = EVAL_EPISODES) -> dict:
    import numpy as np

    from algorithms.common.evaluation import evaluate_policy

    result = evaluate_policy(policy, env_id, episodes, EVAL_SEED)
    out = {"return": float(np.mean(result["returns"]))}
    if "successes" in result:
        out["success"] = float(np.mean(result["successes"]))
    return out


def row_config(row_name: str, seed: int, eval_every: int, ablation: str | None = None):
    """The Config a row trains with: the algorithm's defaults with the settings tuned for the
    row's env (as ``tutor train ALGO --env ENV``), the row's own changes, and an ablation's."""
    import dataclasses

    from algorithms import interface
    from algorithms.config import parse_config

    row = ROWS[row_name]
    module = interface.load_algorithm(row["algo"])
    base = parse_config(row["algo"], env_id=row["env"])
    overrides = dict(row.get("overrides", {}))
    if ablation is not None:
        changes = ABLATIONS[ablation][0]
        if changes == "defaults":
            base = dataclasses.replace(module.Config(), total_steps=base.total_steps)
        else:
            overrides.update(changes)
    if "step_multiplier" in row:
        overrides["learning_rate"] = module.Config().learning_rate * row["step_multiplier"]
    return dataclasses.replace(
        base, total_steps=row["steps"] or base.total_steps, seed=seed,
        eval_every=row.get("eval_every", eval_every), eval_episodes=EVAL_EPISODES, **overrides,
    )


def worker(row_name: str, seed: int, eval_every: int, stop_at_goal: bool = False,
           ablation: str | None = None) -> dict:
    import dataclasses

    import numpy as np

    from algorithms import interface
    from algorithms.common.jax_setup import configure_jax

    configure_jax()
    row = ROWS[row_name]
    module = interface.load_algorithm(row["algo"])
    config = row_config(row_name, seed, eval_every, ablation)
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
                if stop_at_goal and evals[-1][row["metric"]] >= row["goal"]:
                    return {"evals": evals, "wall": time.perf_counter() - _T0}
    episodes = REACHER_FINAL_EPISODES if row["metric"] == "success" else FINAL_EPISODES
    final = evaluate(module.make_policy(event.params, row["env"], config), row["env"], episodes)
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


#: Seconds the form-start row spends on the Train form before pressing F5 (issue 23: a learner
#: reads the form for a few seconds; the background compile has that long).
FORM_SECONDS = 5.0


def form_worker(seed: int, eval_every: int, seconds: float = FORM_SECONDS) -> dict:
    """The learner's first run from the Train form, with an empty compilation cache: open the
    tutor, press t, set the seed and the bench's evaluation (every ``eval_every`` steps, as the
    other rows), stay on the form ``seconds``, press F5. The wall time counts from F5 (the
    training process's start-up included) to the evaluation that reaches 475, minus the time
    spent evaluating, read from the run's own metrics.jsonl as the Train screen reads it."""
    import asyncio

    async def go() -> dict:
        from algorithms.rundir import read_new_events
        from tutor.runs.warmup import spec_key
        from tutor.tui.app import TutorApp

        home = Path(tempfile.mkdtemp(prefix="rl-tutor-bench-form-"))
        app = TutorApp(progress_path=home / "progress.json")
        async with app.run_test(size=(80, 24)) as pilot:
            await pilot.press("t")
            await pilot.pause()
            form = app.screen
            form.query_one("#steps").value = str(ROWS["ppo-cartpole"]["steps"])
            form.query_one("#seed").value = str(seed)
            form.query_one("#knob-eval_every").value = str(eval_every)
            form.query_one("#knob-eval_episodes").value = str(EVAL_EPISODES)
            await pilot.pause(seconds)
            compiled = spec_key(form.spec()) in app.warmer.done
            await pilot.press("f5")
            pressed = time.perf_counter()
            await pilot.pause()
            session = app.screen.entries[0]
            offset, eval_seconds, evals = 0, 0.0, []
            try:
                while time.perf_counter() - pressed < 600:
                    await pilot.pause(0.05)
                    events, offset = read_new_events(session.run_dir, offset)
                    for event in events:
                        found = event.get("metrics") or {}
                        if event.get("kind") != "update" or "eval_return" not in found:
                            continue
                        eval_seconds += found.get("eval_seconds", 0.0)
                        evals.append({"step": event["step"], "return": found["eval_return"],
                                      "wall": time.perf_counter() - pressed - eval_seconds})
                    if (evals and evals[-1]["return"] >= SOLVED) or not session.running:
                        break
            finally:
                session.kill()
        return {"evals": evals, "compiled_before_f5": compiled,
                "wall": time.perf_counter() - pressed}

    return asyncio.run(go())


# --- the driver ----------------------------------------------------------------------------------------
def run_worker(row: str, seed: int, eval_every: int, cache: str, stop_at_goal: bool = False,
               ablation: str | None = None) -> dict:
    env = dict(os.environ, RL_TUTOR_JAX_CACHE=cache, PYTHONPATH=str(REPO))
    if ROWS[row].get("offpolicy"):
        return offpolicy_worker(row, seed, eval_every, env)
    command = [sys.executable, __file__, "--worker", row, str(seed), "--eval-every", str(eval_every)]
    if ablation is not None:
        env.update(ABLATIONS[ablation][1])
        command += ["--ablation-worker", ablation]
    proc = subprocess.run(
        command + (["--stop-at-goal"] if stop_at_goal else []),
        capture_output=True, text=True, env=env, cwd=REPO,
    )
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run_form_worker(seed: int, eval_every: int) -> dict:
    """form_worker in a fresh process with an empty compilation cache and its own runs folder."""
    env = dict(os.environ, RL_TUTOR_JAX_CACHE=tempfile.mkdtemp(prefix=f"rl-tutor-bench-jax-{seed}-"),
               RL_TUTOR_RUNS=tempfile.mkdtemp(prefix="rl-tutor-bench-runs-"), RL_TUTOR_WARMUP="1",
               PYTHONPATH=str(REPO))
    proc = subprocess.run([sys.executable, __file__, "--form-worker", str(seed), "--eval-every",
                           str(eval_every)], capture_output=True, text=True, env=env, cwd=REPO)
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def offpolicy_worker(row: str, seed: int, eval_every: int, env: dict) -> dict:
    """bench/train_offpolicy.py's worker for the row of the same name, in its own process (no
    compilation cache: it compiles cold, as in its own bench), its result in this bench's terms."""
    command = [sys.executable, str(REPO / "bench" / "train_offpolicy.py"), "--worker", row,
               str(seed), "--eval-every", str(eval_every)]
    proc = subprocess.run(command, capture_output=True, text=True, env=env, cwd=REPO)
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"}
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    metric = ROWS[row]["metric"]
    evals = [{"step": step, metric: score} for step, score in out["evals"]]
    if out["steps_to_goal"] is not None:  # its worker records the wall time of the goal's eval only
        evals[[e["step"] for e in evals].index(out["steps_to_goal"])]["wall"] = out["wall_to_goal"]
    final = {metric: out["final_score"], "episodes": EVAL_EPISODES}
    return {"evals": evals, "curve": [], "final": final, "wall": out["wall_train"],
            "steps": out["evals"][-1][0] if out["evals"] else 0, "reason": "goal or budget"}


def steps_to_goal(result: dict, goal: float, metric: str = "return") -> tuple[int | None, float | None]:
    for e in result["evals"]:
        if e[metric] is not None and e[metric] >= goal:
            return e["step"], e.get("wall")
    return None, None


def sparkline(values: list[float], lo: float = 0.0, hi: float = 500.0, width: int = 60) -> str:
    blocks = "▁▂▃▄▅▆▇█"
    if not values:
        return ""
    step = max(1, len(values) // width)
    picked = [max(values[i:i + step]) for i in range(0, len(values), step)]
    return "".join(blocks[min(7, int((v - lo) / (hi - lo) * 8))] for v in picked)


def budget(row_name: str) -> int:
    """The row's env steps: its own, or the budget tuned for its env."""
    row = ROWS[row_name]
    if row["steps"] is not None:
        return row["steps"]
    from algorithms.config import parse_config

    return parse_config(row["algo"], env_id=row["env"]).total_steps


def goal_text(row: dict) -> str:
    return f"{row['goal']:.0%}" if row["metric"] == "success" else f"{row['goal']:g}"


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
    parser.add_argument("--ablation", action="store_true",
                        help="then train ppo-reacher once per lever of ABLATIONS, for every seed")
    parser.add_argument("--worker", nargs=2, metavar=("ROW", "SEED"))
    parser.add_argument("--ablation-worker", metavar="NAME", help=argparse.SUPPRESS)
    parser.add_argument("--stop-at-goal", action="store_true")
    parser.add_argument("--form-worker", type=int, metavar="SEED", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.form_worker is not None:
        print(json.dumps(form_worker(args.form_worker, args.eval_every)))
        return
    if args.worker:
        row, seed = args.worker[0], int(args.worker[1])
        if ROWS[row]["algo"] == "sb3-ppo":
            result = sb3_worker(row, seed, args.eval_every, args.stop_at_goal)
        else:
            result = worker(row, seed, args.eval_every, args.stop_at_goal, args.ablation_worker)
        print(json.dumps(result))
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
    if any(ROWS[r]["metric"] == "success" for r in rows):
        print(f"# reacher rows: goal = success rate (fingertip within 2 cm at the end) in a periodic "
              f"evaluation of {EVAL_EPISODES} episodes; final eval = success over "
              f"{REACHER_FINAL_EPISODES} episodes (the return in the note); sac-reacher = "
              "bench/train_offpolicy.py's worker, which stops at the goal")
    print(f"{'row':20} {'seed':>4} {'goal':>5} {'budget':>9} {'steps to goal':>13} "
          f"{'wall to goal':>12} {'final eval':>10} {'wall':>7}  note")
    summary: dict[str, list] = {}
    seed_caches: dict[int, str] = {}
    # the race's two rows run seed by seed in turn (ppo, sac, ppo, sac, ...), so a change in the
    # shared machine's load falls on both; their lines print once both are done
    racing = "ppo-reacher" in rows and "sac-reacher" in rows
    for row_name in rows:
        row = ROWS[row_name]
        if racing and row_name == "sac-reacher":
            continue
        if racing and row_name == "ppo-reacher":
            for seed in seeds:
                for name in ("ppo-reacher", "sac-reacher"):
                    summary.setdefault(name, []).append(
                        run_worker(name, seed, args.eval_every, shared_cache))
            for name in ("ppo-reacher", "sac-reacher"):
                for seed, result in zip(seeds, summary[name], strict=True):
                    print_result(name, ROWS[name], seed, result, budget(name))
                print_verdict(name, summary[name], seeds)
            continue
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
                print_result(name, row, seed, result, budget(row_name))
            if row.get("step_multiplier"):
                done = [r for r in summary[name] if "curve" in r]
                print(f"{'':20} the collapse (rise, then the second half below half the peak): "
                      f"{sum(collapsed(r['curve']) for r in done)}/{len(done)} seeds")
            print_verdict(row_name, summary[name], seeds)
    if "ppo-cartpole" in rows and "sb3-ppo-cartpole" in rows:
        speed(summary, seeds, seed_caches, args.eval_every, args.repeats)
    if "ppo-reacher" in rows and "sac-reacher" in rows:
        race(summary["ppo-reacher"], summary["sac-reacher"], seeds)
    if args.ablation:
        ablation(seeds, args.eval_every, shared_cache)


def print_verdict(row_name: str, results: list[dict], seeds: list[int]) -> None:
    """The row's goal line: on how many seeds an evaluation reached the goal, against its bar."""
    row = ROWS[row_name]
    if row["goal"] is None:
        return
    ok = sum(1 for r in results
             if "evals" in r and steps_to_goal(r, row["goal"], row["metric"])[0] is not None)
    if row.get("need"):
        verdict = ("PASS" if ok >= row["need"] else "FAIL") if len(seeds) >= 3 else (
            "no verdict (the goal is stated for 3 seeds)")
        needs = f" (needs {row['need']}/3) -> {verdict}"
    else:
        needs = " (reported, no bar)"
    print(f"{'':20} goal {goal_text(row)} within {budget(row_name):,} steps: "
          f"{ok}/{len(seeds)} seeds{needs}", flush=True)


def race(ppo: list[dict], sac: list[dict], seeds: list[int]) -> None:
    """Chapter 1's claim on the reacher: every PPO seed reaches 80% success in less wall time
    than SAC's median, both measured in this invocation."""
    def walls(results):
        return [steps_to_goal(r, REACHER_GOAL, "success")[1] if "evals" in r else None
                for r in results]

    ours, theirs = walls(ppo), walls(sac)
    print(f"\n# wall time to {REACHER_GOAL:.0%} success on the reacher, this invocation "
          "(start-up and compilation included, evaluations not)")
    for label, values in (("ppo-reacher", ours), ("sac-reacher", theirs)):
        cells = "  ".join(f"seed {s}: " + ("not reached" if w is None else f"{w:.1f} s")
                          for s, w in zip(seeds, values, strict=True))
        reached = [w for w in values if w is not None]
        median = f"median {statistics.median(reached):.1f} s" if len(reached) == len(values) else "—"
        print(f"{label:12} {cells}   {median}")
    if not theirs:
        return
    # a SAC seed that never reached the goal counts as later than any that did
    sac_median = statistics.median(math.inf if w is None else w for w in theirs)
    if math.isinf(sac_median):
        print("no verdict: SAC reached the goal on fewer than half of the seeds")
        return
    ok = all(w is not None and w < sac_median for w in ours)
    slowest = max((w for w in ours if w is not None), default=None)
    ratio = f"; PPO's slowest seed at {slowest / sac_median:.2f}x SAC's median" if slowest else ""
    print(f"every PPO seed below SAC's median ({sac_median:.1f} s): {'PASS' if ok else 'FAIL'}{ratio}")


def ablation(seeds: list[int], eval_every: int, cache: str) -> None:
    """ppo-reacher with one lever at a time changed (ABLATIONS); one process per run as above."""
    print(f"\n# ablation: ppo-reacher with one setting changed, seeds {seeds}; steps and wall "
          f"time to the first evaluation with >= {REACHER_GOAL:.0%} success ({EVAL_EPISODES} "
          f"episodes), final success over {REACHER_FINAL_EPISODES} episodes")
    print(f"{'change':38} {'reached':>7}  {'steps to 80% (per seed)':>27}  "
          f"{'wall to 80% s':>17}  {'final success':>17}  {'run wall s':>14}")
    for name in ABLATIONS:
        results = [run_worker("ppo-reacher", seed, eval_every, cache, ablation=name) for seed in seeds]
        if any("error" in r for r in results):
            print(f"{name:38} error: {next(r['error'] for r in results if 'error' in r)}", flush=True)
            continue
        hits = [steps_to_goal(r, REACHER_GOAL, "success") for r in results]
        steps = ", ".join("—" if s is None else f"{s // 1000}k" for s, _ in hits)
        walls = ", ".join("—" if w is None else f"{w:.0f}" for _, w in hits)
        finals = ", ".join(f"{r['final']['success']:.0%}" for r in results)
        runs = ", ".join(f"{r['wall']:.0f}" for r in results)
        reached = sum(s is not None for s, _ in hits)
        print(f"{name:38} {reached:>3}/{len(seeds):<3}  {steps:>27}  {walls:>17}  {finals:>17}  "
              f"{runs:>14}", flush=True)


def speed(summary: dict, seeds: list[int], caches: dict[int, str], eval_every: int,
          repeats: int) -> None:
    """The speed goal. Single runs on this machine vary by ±30%, so each seed gets ``repeats``
    more runs of each kind that stop at the goal, interleaved (the order alternates by round),
    and the ratio compares per-seed medians: mean over seeds of ours / mean over seeds of SB3's."""
    kinds = {"ours warm": "ppo-cartpole warm", "ours cold": "ppo-cartpole cold",
             f"ours, form {FORM_SECONDS:g} s": None, "SB3": "sb3-ppo-cartpole"}
    form_kind = f"ours, form {FORM_SECONDS:g} s"
    walls = {kind: {seed: [] for seed in seeds} for kind in kinds}
    for kind, name in kinds.items():
        for seed, result in zip(seeds, summary.get(name, []), strict=False):
            if "evals" in result:
                walls[kind][seed].append(steps_to_goal(result, SOLVED)[1])
    not_warm = []  # form runs whose background compile had not finished when F5 was pressed
    for round_ in range(repeats + 1):
        for seed in seeds:
            order = list(kinds) if round_ % 2 else list(reversed(kinds))
            for kind in order:
                if kind == form_kind:
                    result = run_form_worker(seed, eval_every)
                    if "evals" in result:
                        walls[kind][seed].append(steps_to_goal(result, SOLVED)[1])
                        if not result["compiled_before_f5"]:
                            not_warm.append(seed)
                    continue
                if round_ == repeats:
                    continue  # the table's run was the first of the others
                row = "sb3-ppo-cartpole" if kind == "SB3" else "ppo-cartpole"
                cache = (tempfile.mkdtemp(prefix=f"rl-tutor-bench-jax-{seed}-") if kind == "ours cold"
                         else caches.get(seed, ""))
                result = run_worker(row, seed, eval_every, cache, stop_at_goal=True)
                if "evals" in result:
                    walls[kind][seed].append(steps_to_goal(result, SOLVED)[1])
    print(f"\n# speed: wall to 475 per run (the first from the table above, then {repeats} more "
          "that stop at the goal), per-seed median after the arrow")
    print(f"# '{form_kind}': the tutor's Train form opened with an empty compilation cache, "
          f"{FORM_SECONDS:g} s on it (the background compile's time), then F5; counted from F5. "
          f"{repeats + 1} runs per seed; background compile unfinished at F5 in "
          f"{len(not_warm)} of them")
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
    # issue 23's goals: at most 0.2x SB3's wall time with a warm cache, 0.3x for the first run
    # from the form after 5 s on it, 0.5x for a first run from the CLI (an empty cache)
    for kind, label, goal in (("ours warm", "warm cache", 0.2),
                              (form_kind, f"empty cache, {FORM_SECONDS:g} s on the form", 0.3),
                              ("ours cold", "empty cache, from the CLI", 0.5)):
        ours = medians[kind]
        if len(ours) == len(theirs) == len(seeds):
            ratio = (sum(ours) / len(ours)) / (sum(theirs) / len(theirs))
            print(f"speed, {label}: our PPO reaches 475 in {ratio:.2f}x SB3 PPO's wall time "
                  f"(per-seed medians, mean over seeds; goal ≤ {goal}) -> "
                  f"{'PASS' if ratio <= goal else 'FAIL'}")
        else:
            print(f"speed, {label}: no ratio (a run did not reach 475 or SB3 is missing)")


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


def print_result(name: str, row: dict, seed: int, result: dict, steps: int) -> None:
    if "missing" in result or "error" in result:
        print(f"{name:20} {seed:>4}  {result.get('missing') or result.get('error')}", flush=True)
        return
    goal = row["goal"]
    reached, wall_goal = steps_to_goal(result, goal, row["metric"]) if goal else (None, None)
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
    if row["metric"] == "success":
        shown = f"{final['success']:.0%}"
        if final.get("return") is not None:
            note += f"return {final['return']:.2f}; "
        curve = [f"{e['step'] // 1000}k {e['success']:.0%}" for e in result["evals"]]
        note += "success by step: " + " ".join(curve[:: max(1, len(curve) // 8)])
    else:
        shown = f"{final['return']:.1f}"
        if "success" in final:
            note += f"success rate {final['success']:.0%}"
    print(
        f"{name:20} {seed:>4} {goal_text(row) if goal else '-':>5} {steps:>9,} "
        f"{(f'{reached:,}' if reached else ('-' if not goal else 'not reached')):>13} "
        f"{(f'{wall_goal:.2f} s' if wall_goal else '-'):>12} {shown:>10} "
        f"{result['wall']:>6.1f}s  {note}",
        flush=True,
    )


if __name__ == "__main__":
    main()
