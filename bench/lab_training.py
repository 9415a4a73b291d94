"""Train with your code, at full length: each trainable lab's reference solution in place of the
library's function, beside the library's own run on the same seed, to the bench goal.

    python bench/lab_training.py                     # clip, gae and td3-target, seed 0
    python bench/lab_training.py --labs clip --seeds 0 1 2

For each pair it prints both runs' status, the step at which the deterministic evaluation first
reached 475, and whether every episode return of the learner's run equals the library's (the
check the Train screen's status line gives). The goal: both reach 475 (PPO on
mini_envs/CartPole-v0, TD3 on mini_envs/CartPoleContinuous-v0) with equal curves.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--labs", nargs="+", default=["clip", "gae", "td3-target"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--steps", type=int, default=None, help="default: each Config's budget")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="rl-tutor-lab-bench-"))
    os.environ.setdefault("RL_TUTOR_RUNS", str(work / "runs"))
    os.environ.setdefault("RL_TUTOR_JAX_CACHE", str(work / "jax"))

    from algorithms import rundir
    from tutor.cli.lab import train_headless
    from tutor.labs import training
    from tutor.labs.catalog import lab

    ok = True
    for name in args.labs:
        for seed in args.seeds:
            the_lab = lab(name)
            path = work / "labs" / the_lab.file_name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(the_lab.solution(), encoding="utf-8")
            specs = training.specs(the_lab, path, steps=args.steps, seed=seed)
            print(f"== {name}, seed {seed}: {specs[0].algo} on {specs[0].env_id}, "
                  f"{specs[0].config.total_steps:,} steps each", flush=True)
            started = time.monotonic()
            code = train_headless(specs)

            runs = [rundir.read_history(Path(s.out)) for s in specs]
            result = training.compare(*runs)
            reached = all(r.goal_step is not None for r in runs)
            ok &= code == 0 and result.equal and reached
            print(f"   {'PASS' if code == 0 and result.equal and reached else 'FAIL'}: "
                  f"both reach the goal: {reached}; equal curves: {result.equal} "
                  f"({result.episodes} episodes); {time.monotonic() - started:.0f} s", flush=True)
    raise SystemExit(0 if ok else 1)


if __name__ == "__main__":
    main()
