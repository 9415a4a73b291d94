"""What the probes cost: training wall time with probes at their default cadence against none.

Each (row, setting) trains in a fresh process through the trainer into a scratch run directory,
with a warm JAX compilation cache filled beforehand for both settings (probes change the compiled
update, so each setting has its own entry), so the times compare training, not compiling. The
two settings alternate, ``--repeats`` times each, and the ratio compares their medians.
Goal: at most 5% more wall time with probes (issue 17).

    python bench/probe_cost.py [--rows reinforce npg trpo ppo ddpg td3 sac] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mini_envs.catalog import CARTPOLE, CARTPOLE_CONTINUOUS

REPO = Path(__file__).resolve().parents[1]
ROWS = {
    # 100k: the smallest budget among bench/train_onpolicy.py's training rows (PPO's), so the
    # probed program's one-off start-up (tracing a larger update) weighs as it does there
    "reinforce": ("reinforce", CARTPOLE, 100_000),
    "npg": ("npg", CARTPOLE, 100_000),
    "trpo": ("trpo", CARTPOLE, 100_000),
    "ppo": ("ppo", CARTPOLE, 100_000),
    # 20k: the smallest budget among bench/train_offpolicy.py's rows (Pendulum's), so the probed
    # update's one-off start-up (tracing its program, ~0.3 s) weighs as it does there
    "ddpg": ("ddpg", CARTPOLE_CONTINUOUS, 20_000),
    "td3": ("td3", CARTPOLE_CONTINUOUS, 20_000),
    "sac": ("sac", CARTPOLE_CONTINUOUS, 20_000),
}


def worker(row: str, probe_every: int, out: str) -> dict:
    from algorithms import trainer
    from algorithms.config import parse_config

    algo, env, steps = ROWS[row]
    config = parse_config(algo, [f"probe_every={probe_every}"], steps=steps)
    start = time.perf_counter()
    state = trainer.train_run(algo, env, config, Path(out), eval_episodes=1, handle_sigint=False)
    return {"wall": time.perf_counter() - start, "steps": state.steps}


def run(row: str, probe_every: int, cache: str, scratch: Path) -> float:
    out = tempfile.mkdtemp(dir=scratch)
    env = dict(os.environ, RL_TUTOR_JAX_CACHE=cache, PYTHONPATH=str(REPO))
    proc = subprocess.run([sys.executable, __file__, "--worker", row, str(probe_every), out],
                          capture_output=True, text=True, env=env, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])["wall"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", nargs="+", default=list(ROWS), choices=list(ROWS))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--worker", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        row, every, out = args.worker
        print(json.dumps(worker(row, int(every), out)))
        return
    from algorithms.config import config_class

    with tempfile.TemporaryDirectory() as tmp:
        scratch, cache = Path(tmp), str(Path(tmp) / "jax-cache")
        print(f"# bench/probe_cost.py  repeats {args.repeats}; warm cache; wall time of "
              "train_run (training, periodic and final evaluation)")
        print(f"{'row':<6} {'with probes (s)':>22} {'without (s)':>22}  ratio")
        for row in args.rows:
            default = config_class(ROWS[row][0])().probe_every
            for every in (default, 0):  # fill the cache for both programs
                run(row, every, cache, scratch)
            walls: dict[int, list[float]] = {default: [], 0: []}
            for i in range(args.repeats):
                for every in ((default, 0) if i % 2 == 0 else (0, default)):
                    walls[every].append(run(row, every, cache, scratch))
            with_, without = statistics.median(walls[default]), statistics.median(walls[0])
            ratio = with_ / without
            print(f"{row:<6} {' '.join(f'{w:.2f}' for w in walls[default]):>22} "
                  f"{' '.join(f'{w:.2f}' for w in walls[0]):>22}  {ratio:.3f} "
                  f"({'PASS' if ratio <= 1.05 else 'FAIL'}: goal ≤ 1.05)", flush=True)


if __name__ == "__main__":
    main()
