"""The chapters' experiments: which runs each `::: try NAME` block starts, and what they showed.

Each run is an algorithm, an env, a step budget and knob settings (``--set key=value``), turned
into the algorithm's validated ``Config`` by the same parser the CLI uses. Each caption states
what the runs show on every seed ``bench/experiments.py`` checks (0-4; bench/RESULTS.md), and
``outcome`` writes one line on what a finished set of runs did.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mini_envs.catalog import CARTPOLE, REACHER
from mini_envs.catalog import CARTPOLE_CONTINUOUS as CARTPOLE_CONT


@dataclass(frozen=True)
class Run:
    algo: str
    env: str
    steps: int | None = None  # None: the algorithm's default budget (its Config.total_steps)
    overrides: dict[str, str] = field(default_factory=dict)
    label: str = ""

    def command(self) -> str:
        steps = f" --steps {self.steps}" if self.steps else ""
        sets = "".join(f" --set {k}={v}" for k, v in self.overrides.items())
        return f"tutor train {self.algo} --env {self.env}{steps}{sets} --headless"

    def config(self, seed: int | None = None):
        """The run's Config, with ``seed`` if given (ConfigError if a setting breaks its rule)."""
        from algorithms.config import parse_config

        settings = [f"{k}={v}" for k, v in self.overrides.items()]
        return parse_config(self.algo, settings, steps=self.steps, seed=seed, env_id=self.env)

    def spec(self, experiment: str = "", seed: int | None = None, group: str = "", **kw):
        from algorithms.rundir import new_run_dir
        from tutor.runs.spec import RunSpec

        label = self.label if seed is None else f"{self.label} s{seed}"
        return RunSpec(self.algo, self.env, self.config(seed), out=str(new_run_dir(self.algo)),
                       label=label, experiment=experiment, group=group, **kw)


@dataclass(frozen=True)
class Experiment:
    title: str
    question: str
    runs: tuple[Run, ...]
    #: seeds each run is trained on side by side; with more than one, the Train screen draws each
    #: run's seeds as their spread, so one lucky seed cannot carry the lesson
    seeds: tuple[int, ...] = (0,)
    #: the charts' x axis starts in wall-clock seconds instead of env steps (`k` switches)
    by_time: bool = False

    def commands(self) -> list[str]:
        if len(self.seeds) == 1:
            return [run.command() for run in self.runs]
        seeds = f"{self.seeds[0]}-{self.seeds[-1]}" if self.seeds == tuple(
            range(self.seeds[0], self.seeds[-1] + 1)) else ",".join(map(str, self.seeds))
        return [run.command().replace(" --headless", f" --seeds {seeds} --headless")
                for run in self.runs]

    def specs(self, name: str) -> list:
        """Every run on every seed; with several seeds each run's seeds form a group."""
        if len(self.seeds) == 1:
            return [run.spec(experiment=name, seed=self.seeds[0]) for run in self.runs]
        from tutor.runs.seeds import seed_group

        return [spec for i, run in enumerate(self.runs)
                for spec in seed_group(run.spec(experiment=name), list(self.seeds),
                                       group=f"{name}-{i}")]


def _times(algo: str, name: str, factor: float) -> str:
    """``factor`` times the Config default of ``algo.name``."""
    from algorithms.config import config_class

    return repr(getattr(config_class(algo)(), name) * factor)


EXPERIMENTS: dict[str, Experiment] = {
    "cliff": Experiment(
        "the cliff, for real",
        "At its default step REINFORCE ends balancing the pole; at ten times that step it climbs "
        "for a moment, then drops below half its best and stays there; PPO reaches 475 and ends "
        "there.",
        (Run("reinforce", CARTPOLE, label="REINFORCE, default step"),
         Run("reinforce", CARTPOLE, None, {"learning_rate": _times("reinforce", "learning_rate", 10)},
             "REINFORCE, step ×10"),
         Run("ppo", CARTPOLE, label="PPO")),
        seeds=(0, 1, 2),
    ),
    "trpo-vs-ppo": Experiment(
        "TRPO against PPO on the cart-pole",
        "Compare the KL per update: TRPO's never passes δ; PPO's is usually smaller than TRPO's, "
        "but the clip is no cap and a few updates go past δ. Both end at 475 or more.",
        (Run("trpo", CARTPOLE, label="TRPO"), Run("ppo", CARTPOLE, label="PPO")),
    ),
    "ppo-eps": Experiment(
        "PPO with ε = 0.1, 0.2 and 0.4",
        "A wider band lets each update move further: the KL per update, typical and largest, "
        "grows with ε. On the cart-pole that buys no speed: ε = 0.1 reaches 475 soonest on "
        "average, and all three end there.",
        tuple(Run("ppo", CARTPOLE, None, {"clip_eps": eps}, f"PPO ε = {eps}")
              for eps in ("0.1", "0.2", "0.4")),
        seeds=(0, 1, 2),
    ),
    "ddpg-vs-td3": Experiment(
        "DDPG against TD3 on the continuous cart-pole",
        "Each critic's estimate against the return actually observed: DDPG's climbs past any "
        "return the cart-pole can pay, TD3's stays within a few points of what was observed.",
        (Run("ddpg", CARTPOLE_CONT, 50_000, label="DDPG"),
         Run("td3", CARTPOLE_CONT, 50_000, label="TD3")),
    ),
    "sac-alpha": Experiment(
        "SAC with a fixed α against automatic α",
        "Automatic α steers the policy's entropy down to its target (−1 for one action) and "
        "shrinks α on the way; with α fixed at 0.2 nothing steers it, and the entropy rises as "
        "the run goes on.",
        (Run("sac", CARTPOLE_CONT, None, {"autotune_alpha": "false", "alpha": "0.2"},
             "SAC, α = 0.2 fixed"),
         Run("sac", CARTPOLE_CONT, label="SAC, automatic α")),
    ),
    "race": Experiment(
        "PPO against SAC on the reacher, in seconds",
        "Side by side, one CPU each, charted in wall-clock seconds: SAC needs far fewer env "
        "steps to reach 80% success, yet PPO, stepping 64 arms at once, gets there sooner on "
        "the clock.",
        (Run("ppo", REACHER, 300_000, label="PPO (on-policy, 64 arms at once)"),
         Run("sac", REACHER, 60_000, label="SAC (off-policy, replay)")),
        by_time=True,
    ),
    "quadrants": Experiment(
        "one algorithm per filled quadrant, same env and budget",
        "Plot both x-axes: in env steps none of the three is ahead on every seed; in seconds PPO "
        "reaches 475 several times sooner than SAC or TD3 (a cheap simulator favours "
        "on-policy).",
        (Run("ppo", CARTPOLE_CONT, 40_000, label="PPO (on-policy, stochastic)"),
         Run("sac", CARTPOLE_CONT, 40_000, label="SAC (off-policy, stochastic)"),
         Run("td3", CARTPOLE_CONT, 40_000, label="TD3 (off-policy, deterministic)")),
    ),
}


# --- what happened: one line when an experiment ends ----------------------------------------------
# Pure functions of the runs' histories (``algorithms.rundir.RunHistory``, duck-typed here so this
# module stays light): the same series the Train screen draws, so the line and the charts agree.

#: Training episodes in the moving average the line describes (the return chart's smoothing).
SMOOTH = 10
#: After first reaching the goal, a curve "held" if its moving average never fell below this
#: fraction of the goal.
HELD = 0.8


def smoothed(xs: list[float], ys: list[float], n: int = SMOOTH) -> list[tuple[float, float]]:
    """(x, mean of the last ``n`` ys) from the ``n``-th point on (all points' running mean when
    there are fewer than ``n``)."""
    out, total = [], 0.0
    for i, (x, y) in enumerate(zip(xs, ys, strict=True)):
        total += y
        if i >= n:
            total -= ys[i - n]
        out.append((x, total / min(i + 1, n)))
    return out if len(ys) < n else out[n - 1:]


def returns_curve(run) -> list[tuple[float, float]]:
    """(env step, moving average of the training episodes' returns)."""
    return smoothed(run.returns.xs, run.returns.ys)


def first_reach(curve: list[tuple[float, float]], level: float) -> float | None:
    """The first x where the curve is at or above ``level`` (None if never)."""
    return next((x for x, y in curve if y >= level), None)


def collapsed(curve: list[tuple[float, float]]) -> bool:
    """Chapter 0's cliff: the curve rises to at least twice where it started, its peak comes in the
    first half of the run, and the whole second half stays below half of that peak."""
    if len(curve) < 4:
        return False
    half = len(curve) // 2
    peak = max(y for _, y in curve[:half])
    return peak >= 2 * curve[0][1] and max(y for _, y in curve[half:]) < 0.5 * peak


def head_tail(series, fraction: float = 0.1) -> tuple[float, float] | None:
    """Mean of a metric series over the first and over the last ``fraction`` of its points."""
    ys = list(series.ys) if series is not None else []
    if not ys:
        return None
    k = max(1, int(len(ys) * fraction))
    return sum(ys[:k]) / k, sum(ys[-k:]) / k


def second_half_mean(series) -> float | None:
    """Mean of a metric series over the updates in the second half of its env steps."""
    if series is None or not series.xs:
        return None
    middle = series.xs[-1] / 2
    ys = [y for x, y in zip(series.xs, series.ys, strict=True) if x > middle]
    return sum(ys) / len(ys) if ys else None


def median(values: list[float]) -> float:
    ordered = sorted(values)
    mid = len(ordered) // 2
    return ordered[mid] if len(ordered) % 2 else (ordered[mid - 1] + ordered[mid]) / 2


def steps_text(step: float) -> str:
    """An env-step count as the line writes it: 640, 6.1k, 11k, 1.2M."""
    if step >= 1_000_000:
        return f"{step / 1_000_000:.1f}M"
    if step >= 10_000:
        return f"{step / 1000:.0f}k"
    if step >= 1000:
        return f"{step / 1000:.1f}k"
    return f"{step:.0f}"


def return_story(run, goal: float | None) -> str:
    """How one run's return went: "PPO reached 475 at 11k steps and held", "REINFORCE, step ×10
    peaked at 164 at 6.1k steps, then fell to 9", ..."""
    curve = returns_curve(run)
    if not curve:
        return f"{run.title} finished no episode"
    peak_at, peak = max(curve, key=lambda p: p[1])
    last = curve[-1][1]
    reached = first_reach(curve, goal) if goal is not None else None
    if reached is not None:
        low = min(y for x, y in curve if x >= reached)
        head = f"{run.title} reached {goal:g} at {steps_text(reached)} steps"
        if low >= HELD * goal:
            return f"{head} and held"
        if last >= HELD * goal:
            return f"{head}, dipped to {low:.0f}, ended at {last:.0f}"
        if last < 0.5 * peak:
            return f"{head}, then fell to {last:.0f}"
        return f"{head}, ended at {last:.0f}"
    if last < 0.5 * peak:
        return f"{run.title} peaked at {peak:.0f} at {steps_text(peak_at)} steps, then fell to {last:.0f}"
    if peak_at == curve[-1][0]:
        return f"{run.title} climbed to {peak:.0f} by {steps_text(peak_at)} steps"
    return f"{run.title} peaked at {peak:.0f} at {steps_text(peak_at)} steps, ended at {last:.0f}"


def _goal(run_def: Run) -> float | None:
    from mini_envs.catalog import ENVS

    info = ENVS.get(run_def.env)
    return info.reward_threshold if info else None


def _kl_text(run) -> str:
    key = "kl" if "kl" in run.metrics and "approx_kl" not in run.metrics else "approx_kl"
    series = run.metrics.get(key)
    if series is None or not series.ys:
        return f"{run.title}: no KL yet"
    return f"{run.title}'s KL per update median {median(series.ys):.3g}, largest {max(series.ys):.3g}"


def _cliff(experiment: Experiment, runs: list) -> list[str]:
    return [return_story(run, _goal(d)) for d, run in zip(experiment.runs, runs, strict=False)]


def _kl(experiment: Experiment, runs: list) -> list[str]:
    parts = []
    for d, run in zip(experiment.runs, runs, strict=False):
        text = _kl_text(run)
        if d.algo == "trpo":
            text += f" (δ = {d.config().delta:g})"
        parts.append(f"{text}; {return_story(run, _goal(d)).removeprefix(run.title + ' ')}")
    return parts


def _overestimation(experiment: Experiment, runs: list) -> list[str]:
    biases = []
    for run in runs:
        bias = second_half_mean(run.metrics.get("overestimation"))
        biases.append(f"{run.title} {bias:+.0f}" if bias is not None else
                      f"{run.title} not measured yet")
    line = "critic's estimate minus the observed return over the second half: " + ", ".join(biases)
    return [line] + _cliff(experiment, runs)


def _entropy(experiment: Experiment, runs: list) -> list[str]:
    parts = []
    for d, run in zip(experiment.runs, runs, strict=False):
        entropy, alpha = head_tail(run.metrics.get("entropy")), head_tail(run.metrics.get("alpha"))
        if entropy is None:
            parts.append(f"{run.title}: no entropy yet")
            continue
        text = f"{run.title}: entropy {entropy[0]:.2f} → {entropy[1]:.2f}"
        if alpha is not None and abs(alpha[1] - alpha[0]) > 1e-9:
            text += f", α {alpha[0]:.3g} → {alpha[1]:.3g}"
        parts.append(f"{text}; {return_story(run, _goal(d)).removeprefix(run.title + ' ')}")
    return parts


def _quadrants(experiment: Experiment, runs: list) -> list[str]:
    parts = []
    for d, run in zip(experiment.runs, runs, strict=False):
        goal = _goal(d)
        steps = first_reach(returns_curve(run), goal) if goal is not None else None
        if steps is None:
            best = max((y for _, y in returns_curve(run)), default=None)
            parts.append(f"{run.title} did not reach {goal:g}" +
                         (f" (best {best:.0f})" if best is not None else ""))
            continue
        seconds = first_reach(smoothed(run.returns_by_time.xs, run.returns_by_time.ys), goal)
        parts.append(f"{run.title} reached {goal:g} at {steps_text(steps)} steps, {seconds:.0f} s")
    return parts


def goal_reached(run) -> tuple[float, float] | None:
    """(env step, wall-clock second) of the first evaluation that reached the run's goal."""
    goal = getattr(run, "goal", None)
    if goal is None:
        return None
    series = run.metrics.get(goal.eval_metric)
    if series is None:
        return None
    for x, y in zip(series.xs, series.ys, strict=True):
        if y >= goal.value:
            return x, run.seconds_at_step.get(x, math.nan)
    return None


def _race(experiment: Experiment, runs: list) -> list[str]:
    parts, seconds = [], []
    for d, run in zip(experiment.runs, runs, strict=False):
        name = run.title.split(" (")[0]
        reached = goal_reached(run)
        goal = run.goal
        if reached is None:
            series = run.metrics.get(goal.eval_metric) if goal is not None else None
            best = max(series.ys, default=None) if series is not None else None
            words = f"{goal.value:.0%} success" if goal is not None else "the goal"
            parts.append(f"{name} did not reach {words} in {steps_text(d.steps or 0)} steps"
                         + (f" (best {best:.0%})" if best is not None else ""))
            continue
        step, second = reached
        seconds.append((second, name))
        parts.append(f"{name} reached {run.goal.value:.0%} success in {second:.0f} s "
                     f"({steps_text(step)} steps)")
    if len(seconds) == 2:
        (first, winner), (later, _) = sorted(seconds)
        parts.append(f"{winner} first, {later / max(first, 1e-9):.1f}× sooner")
    return parts


_OUTCOMES = {"cliff": _cliff, "trpo-vs-ppo": _kl, "ppo-eps": _kl, "ddpg-vs-td3": _overestimation,
             "sac-alpha": _entropy, "quadrants": _quadrants, "race": _race}


def outcome(name: str, runs: list) -> str:
    """One line on what experiment ``name`` showed, computed from its runs' histories (in the order of
    ``EXPERIMENTS[name].runs``): "PPO reached 475 at 11k steps and held; REINFORCE, step ×10 peaked
    at 164 at 6.1k steps, then fell to 9"."""
    experiment = EXPERIMENTS[name]
    return "; ".join(_OUTCOMES[name](experiment, list(runs))) + "."
