"""The Config fields of each algorithm, read from its source without importing it (no jax in the UI).

The train form shows, per algorithm, the knobs the chapters talk about (step size, ε, δ, τ, α, the
TD3 switches) with each field's default and the one-line comment the Config gives it.
"""

from __future__ import annotations

import ast
import importlib.util
from dataclasses import dataclass
from functools import cache

from algorithms.interface import ALGORITHMS, ON_POLICY

#: The knobs that matter per algorithm, in the order the form shows them.
KNOBS: dict[str, tuple[str, ...]] = {
    "reinforce": ("learning_rate", "optimizer"),
    "npg": ("delta",),
    "trpo": ("delta", "max_backtracks"),
    "ppo": ("clip_eps", "learning_rate", "target_kl", "ent_coef"),
    "ddpg": ("tau", "exploration_noise"),
    "td3": ("twin_critics", "target_policy_smoothing", "policy_delay", "tau"),
    "sac": ("autotune_alpha", "alpha", "tau"),
}

ENVS: tuple[str, ...] = ("mini_envs/CartPole-v0", "mini_envs/CartPoleContinuous-v0",
                         "mini_envs/Reacher-v0")


@dataclass(frozen=True)
class ConfigField:
    name: str
    annotation: str
    default: str
    doc: str


@cache
def config_fields(algo: str) -> tuple[ConfigField, ...]:
    """Every field of ``algo``'s Config with its default and comment, from the module's source."""
    spec = importlib.util.find_spec(ALGORITHMS[algo])
    if spec is None or spec.origin is None:
        return ()
    source = open(spec.origin, encoding="utf-8").read()  # noqa: SIM115 - read once, small file
    lines = source.splitlines()
    for node in ast.parse(source).body:
        if isinstance(node, ast.ClassDef) and node.name == "Config":
            out = []
            for item in node.body:
                if isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    line = lines[item.lineno - 1]
                    doc = line.split("#", 1)[1].strip() if "#" in line else ""
                    default = ast.unparse(item.value) if item.value is not None else ""
                    if isinstance(item.value, ast.Constant) and isinstance(item.value.value, int | float):
                        default = repr(item.value.value)  # 100_000 -> 100000
                    out.append(ConfigField(item.target.id, ast.unparse(item.annotation), default, doc))
            return tuple(out)
    return ()


def knobs_for(algo: str) -> list[ConfigField]:
    fields = {f.name: f for f in config_fields(algo)}
    return [fields[name] for name in KNOBS.get(algo, ()) if name in fields]


def default_of(algo: str, name: str) -> str:
    for f in config_fields(algo):
        if f.name == name:
            return f.default
    raise KeyError(f"{algo} has no config field {name!r}")


def default_steps(algo: str) -> str:
    for f in config_fields(algo):
        if f.name == "total_steps":
            return f.default
    return "100000"


def envs_for(algo: str) -> tuple[str, ...]:
    """Envs the algorithm can train on: on-policy ones take all, off-policy need Box actions."""
    return ENVS if algo in ON_POLICY else tuple(e for e in ENVS if e != "mini_envs/CartPole-v0")
