"""The envs the tutor trains on and what counts as solving each: the one list every part reads.

Plain data (no gymnasium, no pymunk), so the UI can show it without loading the physics.
``mini_envs/__init__.py`` registers our three envs from it; the Train form, the trainer's live
view, the experiments and the benches read the goals from it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Goal:
    """A run has solved its env once a deterministic evaluation reaches ``value`` of ``metric``."""

    metric: str  # "return" (mean episode return) or "success" (fraction of successful episodes)
    value: float

    @property
    def eval_metric(self) -> str:
        """The periodic evaluation's metric the goal reads: ``eval_success`` or ``eval_return``."""
        return "eval_success" if self.metric == "success" else "eval_return"

    def reached(self, metrics: dict) -> bool:
        """Whether an update's metrics carry an evaluation that reached the goal."""
        value = metrics.get(self.eval_metric)
        return isinstance(value, int | float) and value >= self.value

    def short(self) -> str:
        """The goal in a status line's few characters: "475" (a return) or "80% success"."""
        return f"{self.value:.0%} success" if self.metric == "success" else f"{self.value:g}"

    def describe(self) -> str:
        if self.metric == "success":
            return f"success rate ≥ {self.value:.0%}"
        return f"return ≥ {self.value:g}"


@dataclass(frozen=True)
class EnvInfo:
    id: str
    title: str
    actions: str  # "discrete" or "continuous"
    max_episode_steps: int
    goal: Goal
    ours: bool = True  # one of mini_envs (registered on import), not a Gymnasium env
    short: str = ""  # the name `tutor envs show` takes
    listed: bool = True  # offered by the Train form and `tutor envs` (False: a lab's own)

    @property
    def reward_threshold(self) -> float | None:
        """The return a chart's goal line shows (None when the goal is a success rate)."""
        return self.goal.value if self.goal.metric == "return" else None


#: The ids, named once: every other module that needs one of them takes it from here.
CARTPOLE = "mini_envs/CartPole-v0"
CARTPOLE_CONTINUOUS = "mini_envs/CartPoleContinuous-v0"
REACHER = "mini_envs/Reacher-v0"
#: The cart-pole cut at 100 steps, where most episodes of a learning agent end by the time limit:
#: the gae code lab trains there, so telling a cut from a termination changes the targets.
CARTPOLE_SHORT = "mini_envs/CartPoleShort-v0"
GYM_CARTPOLE = "CartPole-v1"
PENDULUM = "Pendulum-v1"

ENVS: dict[str, EnvInfo] = {info.id: info for info in (
    EnvInfo(CARTPOLE, "cart-pole, push left or right", "discrete", 500,
            Goal("return", 475.0), short="cartpole"),
    EnvInfo(CARTPOLE_CONTINUOUS, "cart-pole, a continuous force", "continuous", 500,
            Goal("return", 475.0), short="cartpole-continuous"),
    EnvInfo(REACHER, "two-link arm reaching a target", "continuous", 50,
            Goal("success", 0.8), short="reacher"),
    EnvInfo(CARTPOLE_SHORT, "cart-pole cut at 100 steps (the gae lab's)", "discrete", 100,
            Goal("return", 95.0), short="cartpole-short", listed=False),
    # Gymnasium's own, for comparisons with other libraries
    EnvInfo(GYM_CARTPOLE, "Gymnasium's cart-pole", "discrete", 500, Goal("return", 475.0),
            ours=False),
    EnvInfo(PENDULUM, "Gymnasium's pendulum swing-up", "continuous", 200,
            Goal("return", -200.0), ours=False),
)}

#: Our envs, in the order the Train form lists them.
OURS: tuple[str, ...] = tuple(env_id for env_id, info in ENVS.items()
                              if info.ours and info.listed)
#: Every env ``mini_envs.register()`` registers: ours, and a lab's own besides.
REGISTERED: tuple[str, ...] = tuple(env_id for env_id, info in ENVS.items() if info.ours)
#: Their short names (`tutor envs show cartpole`) -> ids.
SHORT_NAMES: dict[str, str] = {ENVS[env_id].short: env_id for env_id in OURS}


def goal_success(evaluation: object, env_id: object) -> float | None:
    """A final evaluation's success rate (summary.json's ``eval``) where the env's goal is one,
    else None: the lists of runs show it in place of the return, which does not say whether the
    reacher's arm reached."""
    goal = ENVS[env_id].goal if isinstance(env_id, str) and env_id in ENVS else None
    rate = evaluation.get("success_rate") if isinstance(evaluation, dict) else None
    if goal is None or goal.metric != "success" or not isinstance(rate, int | float):
        return None
    return float(rate)


def resolve(name: str) -> str:
    """The env id for what a user typed: one of our short names, in any case, gives its id
    (``reacher`` -> ``mini_envs/Reacher-v0``); anything else is taken as an id, as it is."""
    return SHORT_NAMES.get(name.strip().lower(), name)


def closest(name: str) -> str | None:
    """The id of the env in this list nearest to ``name``, a mistyped id or short name
    (``Reacher-v0``, ``cartpol``, ``mini_envs/reacher-v1``), or None if none is near."""
    import difflib

    spellings: dict[str, str] = {}
    for env_id, info in ENVS.items():
        if not info.listed:
            continue
        base = env_id.rpartition("/")[2]
        for text in (env_id, base, base.rpartition("-v")[0], info.short):
            if text:
                spellings.setdefault(text.lower(), env_id)
    found = difflib.get_close_matches(name.strip().lower(), list(spellings), n=1, cutoff=0.75)
    return spellings[found[0]] if found else None


def goal_of(env_id: str) -> Goal | None:
    info = ENVS.get(env_id)
    return info.goal if info else None


#: The env each algorithm family trains on when none is named: the cart-pole its actions fit.
DEFAULT_ENVS = {"on-policy": CARTPOLE, "off-policy": CARTPOLE_CONTINUOUS}


def default_env(family: str) -> str:
    """The env ``tutor train`` and the Train form use for ``family`` when none is given."""
    return DEFAULT_ENVS[family]


def envs_for(family: str) -> tuple[str, ...]:
    """Our envs an algorithm family can train on: on-policy takes all, off-policy continuous ones."""
    return tuple(e for e in OURS if family == "on-policy" or ENVS[e].actions == "continuous")
