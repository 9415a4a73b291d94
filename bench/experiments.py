"""Benchmark: each chapter experiment's caption, as measurable claims checked seed by seed.

    python bench/experiments.py                                  # every experiment, seeds 0-4
    python bench/experiments.py --experiments cliff sac-alpha --seeds 0 1
    python bench/experiments.py --out /tmp/exp-runs              # keep the run directories

Every run of an experiment (``tutor/experiments.py``: the algorithm, env, budget and ``--set``
overrides a chapter's ``t`` starts) trains with each seed in a fresh process through
``algorithms.trainer.train_run``, the trainer ``tutor train`` and the Train screen use, one after
another. A run directory that ``--out`` already holds, complete, for the same algorithm, env and
Config is read back instead of trained again (so the claims can be re-checked without
re-training); runs that two experiments share (the default PPO of "cliff" and "trpo-vs-ppo")
train once. The runs share one JAX compilation cache, fresh for the invocation.

The measurements come from what the run recorded: the training episodes' returns (their 10-episode
moving average, as the Train screen's return chart draws it), the update events' metrics (``kl``,
``approx_kl``, ``overestimation``, ``entropy``, ``alpha``, and ``eval_return`` from the
algorithm's own periodic evaluation) and the final deterministic evaluation in ``summary.json``
(10 episodes on the trainer's evaluation seeds). Each experiment prints, per seed, its measured
quantities, PASS or FAIL for each claim and the one line ``tutor.runs.experiments.outcome`` writes for
those runs; then how many seeds each claim held on.
"""

from __future__ import annotations

import time

_T0 = time.perf_counter()

import argparse  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from algorithms import rundir  # noqa: E402
from tutor.runs import experiments as ex  # noqa: E402


# --- one run, in its own process ------------------------------------------------------------------
def worker(name: str, index: int, seed: int, run_dir: str) -> None:
    from algorithms.trainer import train_run

    run = ex.EXPERIMENTS[name].runs[index]
    train_run(run.algo, run.env, run.config(seed), Path(run_dir))


def run_dir_for(out: Path, run: ex.Run, seed: int) -> Path:
    """One directory per (algorithm, env, Config): equal runs of two experiments share it."""
    from algorithms.config import config_to_dict

    key = json.dumps([run.algo, run.env, config_to_dict(run.config(seed))], sort_keys=True)
    return out / f"{run.algo}-{hashlib.sha1(key.encode()).hexdigest()[:10]}-s{seed}"


@dataclass
class Recorded:
    """A finished run as the claims read it."""

    data: Any  # the run's algorithms.rundir.RunHistory, titled with its label
    final: float | None  # the final deterministic evaluation's mean return
    config: Any
    wall: float  # seconds the worker process took (start-up and compilation included)
    trained: bool  # False: read back from an earlier invocation's directory

    def evals(self) -> list[tuple[float, float]]:
        series = self.data.metrics.get("eval_return")
        return list(zip(series.xs, series.ys, strict=True)) if series else []

    def metric(self, key: str) -> list[float]:
        series = self.data.metrics.get(key)
        return list(series.ys) if series else []


def complete(run_dir: Path) -> bool:
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return summary.get("status") == "budget" and summary.get("eval") is not None


def record(name: str, index: int, seed: int, out: Path, cache: str) -> Recorded:

    run = ex.EXPERIMENTS[name].runs[index]
    run_dir = run_dir_for(out, run, seed)
    trained, wall = False, 0.0
    if not complete(run_dir):
        if run_dir.exists():
            import shutil

            shutil.rmtree(run_dir)
        start = time.perf_counter()
        env = dict(os.environ, RL_TUTOR_JAX_CACHE=cache, PYTHONPATH=str(REPO))
        proc = subprocess.run([sys.executable, __file__, "--worker", name, str(index), str(seed),
                               str(run_dir)], capture_output=True, text=True, env=env, cwd=REPO)
        wall, trained = time.perf_counter() - start, True
        if proc.returncode != 0:
            lines = proc.stderr.strip().splitlines() or ["failed"]
            raise RuntimeError(f"{name} run {index} seed {seed}: {lines[-1]}")
    summary = json.loads((run_dir / "summary.json").read_text())
    if not trained:
        wall = float(summary.get("wall_time", 0.0))
    data = rundir.read_history(run_dir, title=run.label)
    final = (summary.get("eval") or {}).get("mean_return")
    return Recorded(data, final, run.config(seed), wall, trained)


# --- the claims -----------------------------------------------------------------------------------
Measures = dict[str, Any]


@dataclass(frozen=True)
class Claim:
    text: str
    test: Callable[[Measures], bool]

    def holds(self, measures: Measures) -> bool:
        try:
            return bool(self.test(measures))
        except TypeError:  # a comparison with None: the quantity was never reached or measured
            return False


def _fmt(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        return f"{value:.3g}" if abs(value) < 10 else f"{value:,.0f}"
    return str(value)


def curve_measures(prefix: str, rec: Recorded) -> Measures:
    """The return curve's landmarks (10-episode moving average of training returns)."""
    curve = ex.returns_curve(rec.data)
    peak_at, peak = max(curve, key=lambda p: p[1])
    half = len(curve) // 2
    return {
        f"{prefix} peak": peak, f"{prefix} peak at": int(peak_at),
        f"{prefix} 2nd-half max": max(y for _, y in curve[half:]),
        f"{prefix} last": curve[-1][1],
        f"{prefix} collapsed": ex.collapsed(curve),
        f"{prefix} final eval": rec.final,
    }


def first_eval_at(rec: Recorded, level: float) -> int | None:
    return next((int(x) for x, y in rec.evals() if y >= level), None)


def measure_cliff(runs: list[Recorded]) -> Measures:
    default, times10, ppo = runs
    m: Measures = {"REINFORCE first eval ≥ 400 at": first_eval_at(default, 400),
                   "REINFORCE final eval": default.final}
    m.update(curve_measures("×10", times10))
    m["PPO final eval"] = ppo.final
    return m


def measure_kl(runs: list[Recorded]) -> Measures:
    trpo, ppo = runs
    kl, approx = trpo.metric("kl"), ppo.metric("approx_kl")
    delta = trpo.config.delta
    return {
        "δ": delta, "TRPO KL max": max(kl), "TRPO KL median": ex.median(kl),
        "TRPO steps rejected": sum(a == 0 for a in trpo.metric("accepted")),
        "PPO KL max": max(approx), "PPO KL median": ex.median(approx),
        "PPO updates with KL > δ": sum(v > delta for v in approx), "PPO updates": len(approx),
        "TRPO first eval ≥ 475 at": first_eval_at(trpo, 475), "TRPO final eval": trpo.final,
        "PPO first eval ≥ 475 at": first_eval_at(ppo, 475), "PPO final eval": ppo.final,
    }


def measure_eps(runs: list[Recorded]) -> Measures:
    m: Measures = {}
    for rec in runs:
        eps = f"ε={rec.config.clip_eps:g}"
        reached = first_eval_at(rec, 475)
        after = [y for x, y in rec.evals() if reached is not None and x >= reached]
        m[f"{eps} KL median"] = ex.median(rec.metric("approx_kl"))
        m[f"{eps} KL max"] = max(rec.metric("approx_kl"))
        m[f"{eps} steps to 475"] = ex.first_reach(ex.returns_curve(rec.data), 475)
        m[f"{eps} clip frac median"] = ex.median(rec.metric("clip_fraction"))
        m[f"{eps} first eval ≥ 475 at"] = reached
        m[f"{eps} lowest eval after"] = min(after) if after else None
        m[f"{eps} final eval"] = rec.final
    return m


def measure_overestimation(runs: list[Recorded]) -> Measures:
    m: Measures = {}
    for rec in runs:
        name = rec.data.title
        m[f"{name} bias (2nd half)"] = ex.second_half_mean(rec.data.metrics.get("overestimation"))
        m[f"{name} Q (2nd half)"] = ex.second_half_mean(rec.data.metrics.get("q_estimate"))
        m[f"{name} G (2nd half)"] = ex.second_half_mean(rec.data.metrics.get("observed_return"))
        m[f"{name} first eval ≥ 475 at"] = first_eval_at(rec, 475)
        m[f"{name} best eval"] = max((y for _, y in rec.evals()), default=None)
        m[f"{name} final eval"] = rec.final
    return m


def measure_entropy(runs: list[Recorded]) -> Measures:
    m: Measures = {}
    for rec, name in zip(runs, ("fixed", "auto"), strict=True):
        entropy = ex.head_tail(rec.data.metrics.get("entropy"))
        alpha = ex.head_tail(rec.data.metrics.get("alpha"))
        m[f"{name} entropy first"], m[f"{name} entropy last"] = entropy
        m[f"{name} entropy min"] = min(rec.metric("entropy"))
        m[f"{name} α first"], m[f"{name} α last"] = alpha
        m[f"{name} first eval ≥ 475 at"] = first_eval_at(rec, 475)
        m[f"{name} final eval"] = rec.final
    return m


def measure_quadrants(runs: list[Recorded]) -> Measures:
    m: Measures = {}
    for rec in runs:
        name = rec.data.title.split(" ")[0]
        data = rec.data
        m[f"{name} steps to 475"] = ex.first_reach(ex.returns_curve(data), 475)
        m[f"{name} seconds to 475"] = ex.first_reach(
            ex.smoothed(data.returns_by_time.xs, data.returns_by_time.ys), 475)
        m[f"{name} first eval ≥ 475 at"] = first_eval_at(rec, 475)
        m[f"{name} final eval"] = rec.final
        m[f"{name} run seconds"] = data.wall_time
    return m


def measure_race(runs: list[Recorded]) -> Measures:
    m: Measures = {}
    for rec in runs:
        name = rec.data.title.split(" ")[0]
        reached = ex.goal_reached(rec.data)
        m[f"{name} steps to 80%"] = int(reached[0]) if reached else None
        m[f"{name} seconds to 80%"] = reached[1] if reached else None
        success = rec.metric("eval_success")
        m[f"{name} best success"] = max(success, default=None)
        m[f"{name} run seconds"] = rec.data.wall_time
    return m


#: With γ = 0.99 and +1 per step, no cart-pole return from a start state can exceed this.
BEST_POSSIBLE = (1 - 0.99 ** 500) / (1 - 0.99)
#: SAC's default target entropy −dim(A): the continuous cart-pole has one action dimension.
SAC_TARGET_ENTROPY = -1.0

CLAIMS: dict[str, list[Claim]] = {
    "cliff": [
        Claim("REINFORCE at the default step ends with a working policy (final eval ≥ 400)",
              lambda m: m["REINFORCE final eval"] >= 400),
        Claim("REINFORCE at ten times the step rises, then collapses: its peak, in the first "
              "half, is ≥ 2× where it started and the whole second half stays below half of it",
              lambda m: m["×10 collapsed"]),
        Claim("PPO ends ≥ 475 (final eval)", lambda m: m["PPO final eval"] >= 475),
    ],
    "trpo-vs-ppo": [
        Claim("TRPO: no update's KL exceeds δ", lambda m: m["TRPO KL max"] <= m["δ"]),
        Claim("PPO: its median KL per update is below TRPO's",
              lambda m: m["PPO KL median"] < m["TRPO KL median"]),
        Claim("PPO: the clip is no cap: some updates' KL exceed δ",
              lambda m: m["PPO updates with KL > δ"] >= 1),
        Claim("both end ≥ 475 (final eval)",
              lambda m: min(m["TRPO final eval"], m["PPO final eval"]) >= 475),
    ],
    "ppo-eps": [
        Claim("the median KL per update grows with ε",
              lambda m: m["ε=0.1 KL median"] < m["ε=0.2 KL median"] < m["ε=0.4 KL median"]),
        Claim("the largest KL of one update grows with ε",
              lambda m: m["ε=0.1 KL max"] < m["ε=0.2 KL max"] < m["ε=0.4 KL max"]),
        Claim("all three end ≥ 475 (final eval)",
              lambda m: min(m[f"ε={e} final eval"] for e in ("0.1", "0.2", "0.4")) >= 475),
    ],
    "ddpg-vs-td3": [
        Claim("DDPG's critic overestimates more than TD3's (Q − observed return, second half)",
              lambda m: m["DDPG bias (2nd half)"] > m["TD3 bias (2nd half)"]),
        Claim(f"DDPG's estimate passes any return the cart-pole can pay ({BEST_POSSIBLE:.1f})",
              lambda m: m["DDPG Q (2nd half)"] > BEST_POSSIBLE),
        Claim("TD3's estimate stays within 10 of the observed return (second half)",
              lambda m: abs(m["TD3 bias (2nd half)"]) <= 10),
    ],
    "sac-alpha": [
        Claim("automatic α: the entropy ends within 0.1 of its target −1 (last tenth of updates)",
              lambda m: abs(m["auto entropy last"] - SAC_TARGET_ENTROPY) <= 0.1),
        Claim("automatic α: α shrinks (last tenth below the first)",
              lambda m: m["auto α last"] < m["auto α first"]),
        Claim("α fixed: the entropy rises over the run (last tenth above the first) and ends "
              "above automatic α's",
              lambda m: m["fixed entropy first"] < m["fixed entropy last"] > m["auto entropy last"]),
        Claim("both reach 475 in a periodic evaluation",
              lambda m: m["fixed first eval ≥ 475 at"] is not None
              and m["auto first eval ≥ 475 at"] is not None),
    ],
    "race": [
        Claim("both reach 80% success in a periodic evaluation",
              lambda m: None not in (m["PPO seconds to 80%"], m["SAC seconds to 80%"])),
        Claim("SAC needs fewer env steps to get there",
              lambda m: m["SAC steps to 80%"] < m["PPO steps to 80%"]),
        Claim("PPO gets there sooner in wall-clock seconds",
              lambda m: m["PPO seconds to 80%"] < m["SAC seconds to 80%"]),
    ],
    "quadrants": [
        Claim("all three reach 475 within the budget (moving average of training returns)",
              lambda m: None not in (m["PPO steps to 475"], m["SAC steps to 475"],
                                     m["TD3 steps to 475"])),
        Claim("in seconds PPO gets there at least 3× sooner than SAC and than TD3",
              lambda m: 3 * m["PPO seconds to 475"] <= min(m["SAC seconds to 475"],
                                                          m["TD3 seconds to 475"])),
    ],
}


@dataclass(frozen=True)
class AcrossSeeds:
    """A claim about all the seeds together (a mean, a count), checked once the seeds are in."""

    text: str
    value: Callable[[list[Measures]], str]
    test: Callable[[list[Measures]], bool]

    def holds(self, per_seed: list[Measures]) -> bool:
        try:
            return bool(self.test(per_seed))
        except TypeError:
            return False


def _mean(ms: list[Measures], key: str) -> float | None:
    values = [m[key] for m in ms]
    return None if None in values else sum(values) / len(values)


def _fewest_steps(m: Measures) -> str | None:
    steps = {a: m[f"{a} steps to 475"] for a in ("PPO", "SAC", "TD3")}
    reached = {a: s for a, s in steps.items() if s is not None}
    return min(reached, key=reached.get) if reached else None


ACROSS: dict[str, list[AcrossSeeds]] = {
    "quadrants": [
        AcrossSeeds(
            "in env steps no algorithm needs the fewest on every seed",
            lambda ms: "fewest steps per seed: " + ", ".join(str(_fewest_steps(m)) for m in ms),
            lambda ms: len(ms) > 1 and len({_fewest_steps(m) for m in ms}) > 1),
    ],
    "ppo-eps": [
        AcrossSeeds(
            "a wider band buys no speed: ε = 0.1 reaches 475 soonest on average (steps, moving "
            "average of training returns)",
            lambda ms: ", ".join(f"ε = {e}: {_fmt(_mean(ms, f'ε={e} steps to 475'))}"
                                 for e in ("0.1", "0.2", "0.4")),
            lambda ms: _mean(ms, "ε=0.1 steps to 475") < min(
                _mean(ms, "ε=0.2 steps to 475"), _mean(ms, "ε=0.4 steps to 475"))),
    ],
}


MEASURES: dict[str, Callable[[list[Recorded]], Measures]] = {
    "cliff": measure_cliff, "trpo-vs-ppo": measure_kl, "ppo-eps": measure_eps,
    "ddpg-vs-td3": measure_overestimation, "sac-alpha": measure_entropy,
    "quadrants": measure_quadrants, "race": measure_race,
}


# --- the driver -----------------------------------------------------------------------------------
def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiments", nargs="+", default=list(ex.EXPERIMENTS),
                        choices=list(ex.EXPERIMENTS), metavar="NAME")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--out", help="directory for the run directories (default: a new "
                        "temporary one); complete runs found there are read back, not retrained")
    parser.add_argument("--worker", nargs=4, metavar=("NAME", "INDEX", "SEED", "RUN_DIR"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        name, index, seed, run_dir = args.worker
        worker(name, int(index), int(seed), run_dir)
        return

    out = Path(args.out or tempfile.mkdtemp(prefix="rl-tutor-experiments-"))
    out.mkdir(parents=True, exist_ok=True)
    cache = tempfile.mkdtemp(prefix="rl-tutor-bench-jax-")
    print(f"# bench/experiments.py  experiments {' '.join(args.experiments)}  seeds "
          f"{' '.join(map(str, args.seeds))}\n# run directories in {out}; one fresh process per "
          f"run, one at a time; JAX cache fresh for this invocation ({cache})")
    totals: dict[str, dict[str, list[bool]]] = {}
    for name in args.experiments:
        experiment = ex.EXPERIMENTS[name]
        print(f"\n## {name}: {experiment.title}\n# caption: {experiment.question}")
        for i, run in enumerate(experiment.runs):
            print(f"#   run {i}: {run.label}: {run.command()}")
        claims = CLAIMS.get(name, [])
        per_seed: list[Measures] = []
        for seed in args.seeds:
            runs = [record(name, i, seed, out, cache) for i in range(len(experiment.runs))]
            measures = MEASURES[name](runs)
            per_seed.append(measures)
            walls = ", ".join(f"{r.wall:.0f} s" + ("" if r.trained else " (recorded)") for r in runs)
            print(f"seed {seed}  (runs' wall: {walls})")
            print("  " + "; ".join(f"{k} {_fmt(v)}" for k, v in measures.items()))
            for claim in claims:
                ok = bool(claim.holds(measures))
                totals.setdefault(name, {}).setdefault(claim.text, []).append(ok)
                print(f"  {'PASS' if ok else 'FAIL'}  {claim.text}")
            print(f"  outcome: {ex.outcome(name, [r.data for r in runs])}", flush=True)
        for claim in ACROSS.get(name, []):
            ok = bool(claim.holds(per_seed))
            totals.setdefault(name, {}).setdefault(f"{claim.text} (over the seeds)", []).append(ok)
            print(f"over seeds {' '.join(map(str, args.seeds))}: {'PASS' if ok else 'FAIL'}  "
                  f"{claim.text}: {claim.value(per_seed)}")
    print("\n# summary: seeds each claim held on")
    for name, per_claim in totals.items():
        for text, oks in per_claim.items():
            verdict = "PASS" if all(oks) else "FAIL"
            count = "" if text.endswith("(over the seeds)") else f": {sum(oks)}/{len(oks)} seeds"
            print(f"{verdict}  {name}: {text}{count}")
    print(f"# {time.perf_counter() - _T0:.0f} s")


if __name__ == "__main__":
    main()
