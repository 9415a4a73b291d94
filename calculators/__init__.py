"""Pure math with step-by-step derivations: every number the tutor shows comes from here.

No jax, textual or pymunk; the standard library only, so ``tutor calc`` starts fast.
"""

from calculators.action_grad import action_grad, quadratic_q
from calculators.checks import CalcInputError
from calculators.derivation import Derivation, Step, Table, fmt
from calculators.information import (
    categorical_entropy,
    categorical_kl,
    entropy,
    entropy_gaussian,
    gaussian_kl_1d,
    kl,
    kl_gaussian,
    softmax,
)
from calculators.npg import npg, quadratic_kl, solve_spd
from calculators.policy import (
    clip,
    clip_table,
    clip_value,
    clipped_objective,
    clipped_objective_grad,
    ratio,
)
from calculators.returns import gae, returns
from calculators.targets import sac_target, td3_target

__all__ = [
    "CalcInputError", "Derivation", "Step", "Table", "action_grad", "categorical_entropy",
    "categorical_kl", "clip", "clip_table", "clip_value", "clipped_objective",
    "clipped_objective_grad", "entropy", "entropy_gaussian", "fmt", "gae", "gaussian_kl_1d", "kl",
    "kl_gaussian", "npg", "quadratic_kl", "quadratic_q", "ratio", "returns", "sac_target",
    "softmax", "solve_spd", "td3_target",
]
