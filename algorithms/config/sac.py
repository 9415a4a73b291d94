"""SAC's knobs (chapter 7): the temperature α, learned toward a target entropy or held fixed.

The defaults solve mini_envs/CartPoleContinuous-v0; τ = 0.05 for the reason given in
``config.ddpg``.
"""

from __future__ import annotations

from dataclasses import dataclass

from algorithms.config import ddpg
from algorithms.config.fields import (
    ANY_FINITE,
    POSITIVE,
    check_fields,
    eval_episodes,
    eval_every,
    hidden_sizes,
    knob,
    normalize_obs,
    probe_every,
    probe_samples,
    seed,
    total_steps,
)


@dataclass(frozen=True)
class Config:
    total_steps: int = total_steps(30_000, program=False)
    seed: int = seed()
    autotune_alpha: bool = knob(True, "learn α so that the policy's entropy approaches the "
                                "target; false holds α fixed", chapter=7)
    alpha: float = knob(0.2, "the temperature: the fixed α, or where learning starts",
                        symbol="α", chapter=7, domain=POSITIVE)
    target_entropy: float | None = knob(None, "the entropy α steers toward (none: −dim(A), "
                                        "the usual choice)", symbol="H̄", chapter=7,
                                        domain=ANY_FINITE)
    tau: float = ddpg.tau()
    gamma: float = ddpg.gamma()
    actor_lr: float = ddpg.actor_lr()
    critic_lr: float = ddpg.critic_lr()
    alpha_lr: float = knob(1e-3, "Adam's step size for log α (when α is learned)", chapter=7,
                           domain=POSITIVE)
    hidden_sizes: tuple[int, ...] = hidden_sizes()
    batch_size: int = ddpg.batch_size()
    buffer_size: int = ddpg.buffer_size()
    warmup_steps: int = ddpg.warmup_steps()
    update_every: int = ddpg.update_every()
    updates_per_step: float = ddpg.updates_per_step()
    probe_episodes: int = ddpg.probe_episodes()
    normalize_obs: bool = normalize_obs()
    eval_every: int = eval_every(5_000)
    eval_episodes: int = eval_episodes()
    probe_every: int = probe_every()
    probe_samples: int = probe_samples()

    def __post_init__(self) -> None:
        check_fields(self)
