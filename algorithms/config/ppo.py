"""PPO's knobs (chapters 4 and 5): the clipped surrogate's ε, GAE's γ and λ, and the SGD around them.

With the defaults the cart-pole reaches 475 well inside the 100k-step budget (4-12k steps on the
bench seeds, bench/RESULTS.md). On the reacher ``config/tuned.py`` adds its settings (normalised
observations, γ 0.95, 64 envs x 50 steps, α 2e-3, a floor under log σ), with which PPO reaches 80%
success in 150-250k steps, well before SAC in wall time.
"""

from __future__ import annotations

from dataclasses import dataclass

from algorithms.config import onpolicy
from algorithms.config.fields import (
    COUNT,
    NON_NEGATIVE,
    OPEN_UNIT,
    POSITIVE,
    ConfigError,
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
    total_steps: int = total_steps(100_000)
    seed: int = seed()
    clip_eps: float = knob(0.2, "half-width of the band [1−ε, 1+ε] the ratio r is clipped to",
                           symbol="ε", chapter=4, domain=OPEN_UNIT)
    learning_rate: float = knob(1e-3, "Adam's step size", symbol="α", chapter=4, domain=POSITIVE)
    target_kl: float | None = knob(None, "stop the epochs of an update once the approximate KL "
                                   "from the rollout's policy exceeds this (none: never)",
                                   chapter=4, domain=POSITIVE)
    ent_coef: float = knob(0.0, "weight of the entropy bonus, which keeps the policy exploring",
                           symbol="c_H", chapter=4, domain=NON_NEGATIVE)
    vf_coef: float = knob(0.5, "weight of the value loss ½(V − R̂)² in the total loss",
                          symbol="c_v", chapter=4, domain=NON_NEGATIVE)
    max_grad_norm: float = knob(0.5, "the gradient is rescaled when its global norm exceeds "
                                "this", chapter=4, domain=POSITIVE)
    num_envs: int = onpolicy.num_envs()
    num_steps: int = onpolicy.num_steps(32)
    gamma: float = onpolicy.gamma(0.98)
    gae_lambda: float = onpolicy.gae_lambda(0.8)
    anneal_lr: bool = knob(True, "decay α linearly to 0 over the run")
    update_epochs: int = knob(10, "passes of minibatch SGD over each rollout", symbol="K",
                              chapter=4, domain=COUNT)
    num_minibatches: int = knob(4, "minibatches per pass; must divide N·T", domain=COUNT)
    normalize_advantages: bool = onpolicy.normalize_advantages(over="each minibatch")
    normalize_obs: bool = normalize_obs()
    normalize_rewards: bool = onpolicy.normalize_rewards()
    hidden_sizes: tuple[int, ...] = hidden_sizes()
    init_log_std: float = init_log_std()
    log_std_floor: float | None = onpolicy.log_std_floor()
    eval_every: int = eval_every(5_000)
    eval_episodes: int = eval_episodes()
    probe_every: int = probe_every()
    probe_samples: int = probe_samples()

    def __post_init__(self) -> None:
        check_fields(self)
        batch = self.num_envs * self.num_steps
        if batch % self.num_minibatches:
            raise ConfigError("num_minibatches", f"must divide num_envs·num_steps = {batch} "
                              f"(got {self.num_minibatches})")
