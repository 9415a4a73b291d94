"""Chapter 6's overestimation claim, measured: DDPG's and TD3's critics against observed returns.

Every off-policy run logs, at each update, ``q_estimate`` = mean Q(s₀, μ(s₀)) over the start states
of the last 10 training episodes and ``observed_return`` = the mean discounted return
Σₜ γᵗ rₜ actually collected from those same start states (by the exploring policy of the time).
Their difference is the critic's bias. This runs DDPG and TD3 with the same seeds on the same env
and prints both biases side by side, per phase of training.

    python bench/overestimation.py                       # continuous cart-pole, 20k steps, seeds 0 1 2
    python bench/overestimation.py --env Pendulum-v1 --steps 10000 --seeds 0

Caveats, stated with the numbers: the observed return belongs to the behaviour policy (with its
exploration noise) and to episodes that began up to 10 episodes ago, so it lags a fast-improving
policy; an episode cut by the time limit stops the sum at the cut (γ^500 ≈ 0.007 on cart-pole).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from algorithms import ddpg, td3
from algorithms.interface import UpdateEvent
from mini_envs.catalog import CARTPOLE_CONTINUOUS


def measure(module, env_id: str, steps: int, seed: int) -> list[tuple[int, float, float]]:
    """(step, q_estimate, observed_return) at every update of one run."""
    config = dataclasses.replace(module.Config(), total_steps=steps, seed=seed)
    out = []
    for event in module.train(config, env_id):
        if isinstance(event, UpdateEvent) and "q_estimate" in event.metrics:
            out.append((event.step, event.metrics["q_estimate"], event.metrics["observed_return"]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default=CARTPOLE_CONTINUOUS)
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--phases", type=int, default=4, help="training split into this many phases")
    args = parser.parse_args()

    edges = np.linspace(0, args.steps, args.phases + 1)
    table: dict[str, np.ndarray] = {}
    start = time.perf_counter()
    for name, module in (("ddpg", ddpg), ("td3", td3)):
        per_seed = []
        for seed in args.seeds:
            rows = np.asarray(measure(module, args.env, args.steps, seed))
            phase = []
            for lo, hi in zip(edges[:-1], edges[1:], strict=True):
                sel = rows[(rows[:, 0] > lo) & (rows[:, 0] <= hi)]
                phase.append((sel[:, 1].mean(), sel[:, 2].mean()) if len(sel) else (np.nan, np.nan))
            per_seed.append(phase)
        table[name] = np.asarray(per_seed)  # (seed, phase, [q, G])

    print(f"# overestimation on {args.env}, {args.steps:,} steps, seeds {args.seeds} "
          f"({time.perf_counter() - start:.0f} s)")
    print("mean over seeds of the per-update means within each phase; bias = Q(s0, mu(s0)) - observed G0")
    print("| phase (env steps) | DDPG Q(s0) | DDPG G0 | DDPG bias | TD3 Q(s0) | TD3 G0 | TD3 bias |")
    print("|---|---|---|---|---|---|---|")
    for p, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        cells = []
        for name in ("ddpg", "td3"):
            q, g = np.nanmean(table[name][:, p, 0]), np.nanmean(table[name][:, p, 1])
            cells += [f"{q:.1f}", f"{g:.1f}", f"{q - g:+.1f}"]
        print(f"| {int(lo):,}–{int(hi):,} | " + " | ".join(cells) + " |")
    print("\nper seed, last phase: bias (Q - G0)")
    for name in ("ddpg", "td3"):
        biases = table[name][:, -1, 0] - table[name][:, -1, 1]
        print(f"  {name}: " + ", ".join(f"seed {s}: {b:+.1f}" for s, b in zip(args.seeds, biases, strict=True)))


if __name__ == "__main__":
    main()
