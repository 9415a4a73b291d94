"""NPG's knobs (chapter 2): the KL budget δ the natural step is scaled to, and conjugate gradient.

The defaults reach 400+ on the cart-pole within 200k steps; on the reacher ``config/tuned.py``
adds the settings it needs there (bench/RESULTS.md, section train_onpolicy).
"""

from __future__ import annotations

from dataclasses import dataclass

from algorithms.config import onpolicy
from algorithms.config.fields import (
    POSITIVE,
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
    total_steps: int = total_steps(200_000, program=False)
    seed: int = seed()
    delta: float = knob(0.02, "the KL budget: each step Δ is scaled so that ½ΔᵀFΔ = δ",
                        symbol="δ", chapter=2, domain=POSITIVE)
    num_envs: int = onpolicy.num_envs()
    num_steps: int = onpolicy.num_steps(128)
    gamma: float = onpolicy.gamma()
    gae_lambda: float = onpolicy.gae_lambda(0.97)
    cg_iters: int = onpolicy.cg_iters()
    cg_damping: float = onpolicy.cg_damping()
    normalize_advantages: bool = onpolicy.normalize_advantages()
    value_learning_rate: float = onpolicy.value_learning_rate()
    value_epochs: int = onpolicy.value_epochs()
    value_minibatches: int = onpolicy.value_minibatches()
    normalize_obs: bool = normalize_obs()
    normalize_rewards: bool = onpolicy.normalize_rewards()
    hidden_sizes: tuple[int, ...] = hidden_sizes()
    init_log_std: float = init_log_std()
    log_std_floor: float | None = onpolicy.log_std_floor()
    eval_every: int = eval_every(10_000)
    eval_episodes: int = eval_episodes()
    probe_every: int = probe_every()
    probe_samples: int = probe_samples()

    def __post_init__(self) -> None:
        check_fields(self)
