"""The knobs REINFORCE, NPG, TRPO and PPO share, declared once (as ``config.ddpg`` declares the
off-policy family's): each Config calls these, so a shared knob reads the same in every
algorithm's form, ``--knobs`` and docstring.

Standard library only.
"""

from __future__ import annotations

from typing import Any

from algorithms.config.fields import COUNT, LOG_STD, NON_NEGATIVE, POSITIVE, UNIT, knob


def num_envs(default: int = 8) -> Any:
    return knob(default, "parallel envs stepped together; batch = N·T", symbol="N", domain=COUNT)


def num_steps(default: int) -> Any:
    return knob(default, "steps per env per rollout; batch = N·T", symbol="T", domain=COUNT)


def gamma(default: float = 0.99, chapter: int = 4) -> Any:
    return knob(default, "discount of future rewards", symbol="γ", chapter=chapter, domain=UNIT)


def gae_lambda(default: float) -> Any:
    return knob(default, "GAE's λ: 0 is the one-step TD advantage, 1 the Monte Carlo return "
                "minus V", symbol="λ", chapter=4, domain=UNIT)


def normalize_advantages(default: bool = True, over: str = "the batch") -> Any:
    return knob(default, f"Â ← (Â − mean) / std over {over}")


def value_learning_rate(default: float = 1e-3) -> Any:
    return knob(default, "Adam's step size for the critic V_φ", domain=POSITIVE)


def value_epochs(default: int = 5) -> Any:
    return knob(default, "passes over the batch fitting V_φ", domain=COUNT)


def value_minibatches(default: int = 8) -> Any:
    return knob(default, "minibatches per pass fitting V_φ", domain=COUNT)


def cg_iters(default: int = 10) -> Any:
    return knob(default, "conjugate-gradient iterations solving F x = g", chapter=3,
                domain=COUNT)


def cg_damping(default: float = 0.1) -> Any:
    return knob(default, "F + damping·I in the Fisher-vector products keeps CG stable where F "
                "is nearly singular", domain=NON_NEGATIVE)


def normalize_rewards(default: bool = False) -> Any:
    return knob(default, "divide each reward by the running std of the discounted return, so the "
                "critic learns returns of about unit size (episode returns are reported unscaled)")


def log_std_floor(default: float | None = None) -> Any:
    return knob(default, "a Gaussian policy's log σ is held at or above this, so exploration "
                "never shrinks below σ = e^floor (none: no floor)", symbol="log σ_min",
                domain=LOG_STD)
