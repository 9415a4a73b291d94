"""The chapters' experiments: which runs each `::: try NAME` block starts, as trainer commands.

Each run is an algorithm, an env, a step budget and knob settings (``--set key=value``), turned
into the algorithm's validated ``Config`` by the same parser the CLI uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field

CARTPOLE = "mini_envs/CartPole-v0"
CARTPOLE_CONT = "mini_envs/CartPoleContinuous-v0"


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

    def config(self):
        """The run's Config (ConfigError if a setting breaks its knob's rule)."""
        from algorithms.config import parse_config

        settings = [f"{k}={v}" for k, v in self.overrides.items()]
        return parse_config(self.algo, settings, steps=self.steps)

    def spec(self, experiment: str = "", **kw):
        from algorithms.rundir import new_run_dir
        from tutor.training.worker import RunSpec

        return RunSpec(self.algo, self.env, self.config(), out=str(new_run_dir(self.algo)),
                       label=self.label, experiment=experiment, **kw)


@dataclass(frozen=True)
class Experiment:
    title: str
    question: str
    runs: tuple[Run, ...]

    def commands(self) -> list[str]:
        return [run.command() for run in self.runs]


def _times(algo: str, name: str, factor: float) -> str:
    """``factor`` times the Config default of ``algo.name``."""
    from algorithms.config import config_class

    return repr(getattr(config_class(algo)(), name) * factor)


EXPERIMENTS: dict[str, Experiment] = {
    "cliff": Experiment(
        "the cliff, for real",
        "REINFORCE with a ten times larger step rises, then collapses; PPO's clip holds.",
        (Run("reinforce", CARTPOLE, label="REINFORCE, default step"),
         Run("reinforce", CARTPOLE, None, {"learning_rate": _times("reinforce", "learning_rate", 10)},
             "REINFORCE, step ×10"),
         Run("ppo", CARTPOLE, label="PPO")),
    ),
    "trpo-vs-ppo": Experiment(
        "TRPO against PPO on the cart-pole",
        "Both keep each update's KL small: one with a hard cap, one with a clip. Compare KL per update.",
        (Run("trpo", CARTPOLE, label="TRPO"), Run("ppo", CARTPOLE, label="PPO")),
    ),
    "ppo-eps": Experiment(
        "PPO with ε = 0.1, 0.2 and 0.4",
        "A wider band lets each update move further: faster, until it is not.",
        tuple(Run("ppo", CARTPOLE, None, {"clip_eps": eps}, f"PPO ε = {eps}")
              for eps in ("0.1", "0.2", "0.4")),
    ),
    "ddpg-vs-td3": Experiment(
        "DDPG against TD3 on the continuous cart-pole",
        "Watch each critic's estimate against the return actually observed: who overestimates?",
        (Run("ddpg", CARTPOLE_CONT, 50_000, label="DDPG"),
         Run("td3", CARTPOLE_CONT, 50_000, label="TD3")),
    ),
    "sac-alpha": Experiment(
        "SAC with a fixed α against automatic α",
        "The tuned α steers entropy to its target −dim(A); a fixed α only fixes entropy's price, "
        "so the entropy drifts wherever the rewards pull it.",
        (Run("sac", CARTPOLE_CONT, None, {"autotune_alpha": "false", "alpha": "0.2"},
             "SAC, α = 0.2 fixed"),
         Run("sac", CARTPOLE_CONT, label="SAC, automatic α")),
    ),
    "quadrants": Experiment(
        "one algorithm per filled quadrant, same env and budget",
        "Sample efficiency against wall-clock time: plot both x-axes.",
        (Run("ppo", CARTPOLE_CONT, 30_000, label="PPO (on-policy, stochastic)"),
         Run("sac", CARTPOLE_CONT, 30_000, label="SAC (off-policy, stochastic)"),
         Run("td3", CARTPOLE_CONT, 30_000, label="TD3 (off-policy, deterministic)")),
    ),
}
