"""NPG's knobs (chapter 2): the KL budget δ the natural step is scaled to, and conjugate gradient.

The defaults reach 400+ on the cart-pole within 200k steps.
"""

from __future__ import annotations

from dataclasses import dataclass

from algorithms.config.fields import (
    COUNT,
    NON_NEGATIVE,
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
    total_steps: int = total_steps(200_000)
    seed: int = seed()
    delta: float = knob(0.02, "the KL budget: each step Δ is scaled so that ½ΔᵀFΔ = δ",
                        symbol="δ", chapter=2, domain=POSITIVE)
    num_envs: int = knob(8, "parallel envs; batch = N·T", symbol="N", domain=COUNT)
    num_steps: int = knob(128, "steps per env per update; batch = N·T", symbol="T", domain=COUNT)
    gamma: float = knob(0.99, "discount of future rewards", symbol="γ", domain=UNIT)
    gae_lambda: float = knob(0.97, "GAE's λ: 0 is one-step TD, 1 is Monte Carlo", symbol="λ",
                             chapter=4, domain=UNIT)
    cg_iters: int = knob(10, "conjugate-gradient iterations solving F x = g", chapter=3,
                         domain=COUNT)
    cg_damping: float = knob(0.1, "F + damping·I in the Fisher-vector products keeps CG stable "
                             "where F is nearly singular", domain=NON_NEGATIVE)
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
