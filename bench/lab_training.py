"""Train with your code, and with each named mistake: where each parts from the library's curve.

For every lab that trains, at the lab's own budget, env and seed (what `tutor lab train NAME`
runs): the library's run, the reference solution in place of the library's functions, and one
run per named mistake, each from the learner-style wrong file of tests/lab_mistakes.py (a debug
lab's planted file and its wrong fixes). All runs of a lab share one seed and Config and go
through the run queue side by side (`tutor.runs.queue`, one process per core), each learner run
installed as `tutor lab train` installs it (RunSpec.setup).

    python bench/lab_training.py                         # every trainable lab, every mistake
    python bench/lab_training.py --labs clip debug-sac   # some labs
    python bench/lab_training.py --reference-only        # the reference solutions only

It prints one row per run (markdown): where its episode returns first differ from the
library's (episode and step), the mean return of the last 10 episodes and of the final
deterministic evaluation, both beside the library's, the gap (the library's final evaluation
minus the run's), and the verdict: a mistake *shows* when its run ends at least 10% of the env's
goal below the library's (final evaluation or last 10 episodes), or fails, or misses a goal the
library reaches, or reaches it at least 1.5 times later; otherwise it does not show at this scale
(and its lab says why in lab.toml's [quiet]); a mistake whose returns equal the reference
solution's, episode for episode, never changed a decision of the run. The reference rows say
whether the curves are equal to the library's episode for episode.

After the table, each figure a debug lab's summary tells the learner (lab.toml's [[symptom]],
`tutor.labs.symptoms`) is measured on that lab's runs, the planted file's and the library's, and
said to hold or not.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def verdict(lab, name: str, result, library, yours, reference=None) -> str:
    """What the row says: equal / parts, for the reference; shows / does not show, for a mistake.

    A mistake shows when its run fails, or ends at least 10% of the env's goal below the
    library's (in the final evaluation or in the last 10 episodes), or misses the goal the
    library reaches, or reaches it at least 1.5 times later. A run that parts and ends higher by
    as much on both counts is said so: on one seed a mistake can happen to help.
    """
    if yours.status in ("error", "nan", "interrupted"):
        return f"**shows**: the run ended with {yours.status}"
    if name == "reference":
        return "equal curves" if result.equal else "parts (float32 rounding)"
    goal = library.goal.value if library.goal is not None else None
    margin = 0.1 * goal if goal is not None else 0.0
    gaps = [lib - run for lib, run in (result.final_eval, result.recent)
            if lib is not None and run is not None]
    reasons = []
    if any(gap >= margin for gap in gaps):
        reasons.append("ends lower")
    lib_goal, your_goal = result.goal_steps
    if lib_goal is not None and your_goal is None:
        reasons.append("never reaches the goal")
    elif lib_goal is not None and your_goal is not None and your_goal >= 1.5 * lib_goal:
        reasons.append("reaches the goal later")
    if reasons:
        return "**shows**: " + ", ".join(reasons)
    quiet = " (lab says why)" if name in lab.quiet else " (**not in [quiet]**)"
    if reference is not None and reference.equal:
        return "the reference's curve, episode for episode" + quiet
    if result.equal:
        return "equal curves" + quiet
    if gaps and all(gap <= -margin for gap in gaps):
        return "parts, ends higher on this seed" + quiet
    return "parts, ends alike" + quiet


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--labs", nargs="+", default=None)
    parser.add_argument("--reference-only", action="store_true")
    parser.add_argument("--seed", type=int, default=None, help="default: each lab's own")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="rl-tutor-lab-bench-"))
    os.environ.setdefault("RL_TUTOR_RUNS", str(work / "runs"))
    os.environ.setdefault("RL_TUTOR_JAX_CACHE", str(work / "jax"))
    sys.path.insert(0, str(HERE.parent / "tests"))

    from lab_mistakes import DEBUG_WRONG, WRONG

    from tutor.labs import comparison, symptoms, training
    from tutor.labs.catalog import labs
    from tutor.runs.headless import follow
    from tutor.runs.queue import RunQueue

    names = args.labs or [n for n, lab in labs().items() if lab.trains]
    told: list[str] = []
    print(f"# python bench/lab_training.py {' '.join(sys.argv[1:])}".rstrip())
    print("| lab | run | parts at (episode, step) | last 10 episodes: library / run | final "
          "evaluation: library / run | gap | verdict |")
    print("|---|---|---|---|---|---|---|")
    for name in names:
        lab = labs()[name]
        seed = lab.seed if args.seed is None else args.seed
        library = training.library_spec(lab, seed=seed)
        runs = [("reference", lab.solution())]
        if not args.reference_only:
            runs += (DEBUG_WRONG if lab.debug else WRONG).get(name, [])
        specs = [library]
        for label, text in runs:
            path = work / "labs" / f"{name}-{label}" / lab.file_name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            specs.append(training.learner_spec(lab, path, library, label))
        started = time.monotonic()
        queue = RunQueue()
        sessions = queue.submit(specs)
        follow(queue, sessions)
        wall = time.monotonic() - started
        base, reference = sessions[0].data, sessions[1].data
        for (label, _), session in zip(runs, sessions[1:], strict=True):
            data = session.data
            result = comparison.compare(base, data)
            same = comparison.compare(reference, data) if label != "reference" else None
            first = ("none" if result.first_difference is None else
                     f"{result.first_difference + 1}, {result.part_step:,}"
                     if result.part_step is not None else f"{result.first_difference + 1}")
            recent = " / ".join(comparison.number_text(x) for x in result.recent)
            final = " / ".join(comparison.number_text(x) for x in result.final_eval)
            gap = comparison.number_text(result.gap)
            print(f"| {name} | {label} | {first} | {recent} | {final} | {gap} | "
                  f"{verdict(lab, label, result, base, data, same)} |", flush=True)
        planted = dict(zip((label for label, _ in runs), sessions[1:], strict=True)).get("planted")
        for claim in lab.symptom if planted is not None else ():
            run = planted.data if claim.run == "yours" else base
            value = symptoms.measure(claim, run, library.config)
            shown = "none" if value is None else comparison.number_text(value)
            told.append(f"- {name}, “{claim.says}” ({claim.run}, {claim.measure}): {shown}, "
                        f"claimed {claim.range_text()} -> {'holds' if claim.holds(value) else 'FAILS'}")
        print(f"| {name} | (library: {library.algo} on {library.env_id}, "
              f"{library.config.total_steps:,} steps, seed {seed}; {len(specs)} runs in "
              f"{wall:.0f} s) | | | | | |", flush=True)
    if told:
        print("\nThe debug labs' symptoms, figure by figure, on the runs above:")
        print("\n".join(told))


if __name__ == "__main__":
    main()
