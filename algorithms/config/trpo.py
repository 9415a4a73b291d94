"""TRPO's knobs (chapter 3): NPG's δ and CG, plus the backtracking line search that enforces KL ≤ δ.

The defaults reach 475+ on the cart-pole within 150k steps.
"""

from __future__ import annotations

from dataclasses import dataclass

from algorithms.config.fields import (
    COUNT,
    NON_NEGATIVE,
    OPEN_UNIT,
    POSITIVE,
    UNIT,
    check_fields,
    eval_episodes,
    eval_every,
    hidden_sizes,
    init_log_std,
    knob,
    normalize_obs,
    probe_every,
    probe_samples,
    seed,
    total_steps,
)


@dataclass(frozen=True)
class Config:
    total_steps: int = total_steps(150_000)
    seed: int = seed()
    delta: float = knob(0.02, "the trust region: an accepted step has measured mean KL ≤ δ",
                        symbol="δ", chapter=3, domain=POSITIVE)
    max_backtracks: int = knob(10, "candidates θ + βʲΔ the line search tries, j = 0, 1, ...",
                               chapter=3, domain=COUNT)
    backtrack_coef: float = knob(0.5, "the line search's shrink factor", symbol="β", chapter=3,
                                 domain=OPEN_UNIT)
    num_envs: int = knob(8, "parallel envs; batch = N·T", symbol="N", domain=COUNT)
    num_steps: int = knob(128, "steps per env per update; batch = N·T", symbol="T", domain=COUNT)
    gamma: float = knob(0.99, "discount of future rewards", symbol="γ", domain=UNIT)
    gae_lambda: float = knob(0.97, "GAE's λ: 0 is one-step TD, 1 is Monte Carlo", symbol="λ",
                             chapter=4, domain=UNIT)
    cg_iters: int = knob(10, "conjugate-gradient iterations solving F x = g", chapter=3,
                         domain=COUNT)
    cg_damping: float = knob(0.1, "F + damping·I in the Fisher-vector products",
                             domain=NON_NEGATIVE)
    normalize_advantages: bool = knob(True, "Â ← (Â − mean) / std over the batch")
    value_learning_rate: float = knob(1e-3, "Adam's step size for V_φ", domain=POSITIVE)
    value_epochs: int = knob(5, "passes over the batch fitting V_φ", domain=COUNT)
    value_minibatches: int = knob(8, "minibatches per value pass", domain=COUNT)
    normalize_obs: bool = normalize_obs()
    hidden_sizes: tuple[int, ...] = hidden_sizes()
    init_log_std: float = init_log_std()
    eval_every: int = eval_every(10_000)
    eval_episodes: int = eval_episodes()
    probe_every: int = probe_every()
    probe_samples: int = probe_samples()

    def __post_init__(self) -> None:
        check_fields(self)
