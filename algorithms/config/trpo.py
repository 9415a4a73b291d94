"""TRPO's knobs (chapter 3): NPG's δ and CG, plus the backtracking line search that enforces KL ≤ δ.

The defaults reach 475+ on the cart-pole within 150k steps; on the reacher ``config/tuned.py``
adds the settings it needs there (bench/RESULTS.md, section train_onpolicy).
"""

from __future__ import annotations

from dataclasses import dataclass

from algorithms.config import onpolicy
from algorithms.config.fields import (
    COUNT,
    OPEN_UNIT,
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
    total_steps: int = total_steps(150_000, program=False)
    seed: int = seed()
    delta: float = knob(0.02, "the trust region: an accepted step has measured mean KL ≤ δ",
                        symbol="δ", chapter=3, domain=POSITIVE)
    max_backtracks: int = knob(10, "candidates θ + cʲΔ the line search tries, j = 0, 1, ...",
                               chapter=3, domain=COUNT)
    backtrack_coef: float = knob(0.5, "the line search's shrink factor", symbol="c", chapter=3,
                                 domain=OPEN_UNIT)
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
