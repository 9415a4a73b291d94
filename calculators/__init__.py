"""Pure math with step-by-step derivations: every number the tutor shows comes from here.

No jax, textual or pymunk; the standard library only, so ``tutor calc`` starts fast. Names are
loaded on first use (PEP 562), so a command pays only for the calculator it runs. No module is
named like a function it exports, so importing a submodule never shadows a name here.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_WHERE = {
    "action_grad": "critic", "quadratic_q": "critic",
    "first_order_step": "budget", "race": "budget", "replay_use": "budget", "robot_time": "budget",
    "alpha_step": "temperature", "squash": "temperature",
    "CalcInputError": "checks",
    "Derivation": "derivation", "Step": "derivation", "Table": "derivation", "fmt": "derivation",
    "categorical_entropy": "information", "categorical_kl": "information",
    "categorical_kl_logp": "information", "squashed_gaussian_log_prob": "information",
    "entropy": "information", "entropy_gaussian": "information", "gaussian_kl_1d": "information",
    "kl": "information", "kl_gaussian": "information", "softmax": "information",
    "npg": "natural_gradient", "quadratic_kl": "natural_gradient", "solve_spd": "natural_gradient",
    "clip": "policy", "clip_table": "policy", "clip_value": "policy",
    "clipped_objective": "policy", "clipped_objective_grad": "policy", "ratio": "policy",
    "ppo_loss": "policy", "ratio_batch": "policy",
    "gae": "advantages", "gae_episodes": "advantages", "returns": "advantages",
    "sac_target": "targets", "td3_target": "targets",
    "cliff": "scenes", "cliff_return": "scenes", "cliff_slope": "scenes",
    "fisher_ellipse": "scenes", "ellipse_points": "scenes",
    "trust_region_step": "scenes", "surface_return": "scenes", "surface_grad": "scenes",
    "clip_region": "scenes", "temperature_policy": "scenes", "gae_lambda": "scenes",
    "line_search": "scenes",
    "quadrant": "scenes", "placement": "scenes", "quadrant_algorithms": "scenes",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'calculators' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"calculators.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__


if TYPE_CHECKING:  # pragma: no cover - for type checkers and editors
    from calculators.advantages import gae, gae_episodes, returns  # noqa: F401
    from calculators.budget import first_order_step, race, replay_use, robot_time  # noqa: F401
    from calculators.checks import CalcInputError  # noqa: F401
    from calculators.critic import action_grad, quadratic_q  # noqa: F401
    from calculators.derivation import Derivation, Step, Table, fmt  # noqa: F401
    from calculators.information import (  # noqa: F401
        categorical_entropy,
        categorical_kl,
        categorical_kl_logp,
        entropy,
        entropy_gaussian,
        gaussian_kl_1d,
        kl,
        kl_gaussian,
        softmax,
        squashed_gaussian_log_prob,
    )
    from calculators.natural_gradient import npg, quadratic_kl, solve_spd  # noqa: F401
    from calculators.policy import (  # noqa: F401
        clip,
        clip_table,
        clip_value,
        clipped_objective,
        clipped_objective_grad,
        ppo_loss,
        ratio,
        ratio_batch,
    )
    from calculators.targets import sac_target, td3_target  # noqa: F401
    from calculators.temperature import alpha_step, squash  # noqa: F401
