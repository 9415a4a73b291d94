"""TD3's knobs (chapter 6): DDPG's, plus one switch per patch, so each can be taken away alone.

With all three patches off (``twin_critics=false, target_policy_smoothing=false,
policy_delay=1``) TD3 computes DDPG. τ = 0.05 for the reason given in ``config.ddpg``.
"""

from __future__ import annotations

from dataclasses import dataclass

from algorithms.config import ddpg
from algorithms.config.fields import (
    COUNT,
    NON_NEGATIVE,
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
    # 40k, not 30k: with acting on numpy's random stream, seed 0 needs 34k steps to reach 475
    # (seeds 0-6: 12-34k; bench/RESULTS.md)
    total_steps: int = total_steps(40_000, program=False)
    seed: int = seed()
    twin_critics: bool = knob(True, "patch 1: bootstrap from the smaller of two critics, "
                              "min(Q′₁, Q′₂)", chapter=6)
    target_policy_smoothing: bool = knob(True, "patch 2: add clipped noise to the target "
                                         "action a′", chapter=6)
    policy_delay: int = knob(2, "patch 3: one actor and target update per this many critic "
                             "updates (1: no delay)", chapter=6, domain=COUNT)
    target_noise: float = knob(0.2, "σ of the target-action noise, in half-Box units",
                               symbol="σ̃", chapter=6, domain=NON_NEGATIVE)
    target_noise_clip: float = knob(0.5, "the target noise is clipped to [−c, c] (half-Box "
                                    "units)", symbol="c", chapter=6, domain=NON_NEGATIVE)
    tau: float = ddpg.tau()
    # 0.2, not DDPG's 0.1: the delayed, smoothed TD3 stalled below 475 on 1 of 3 cart-pole seeds
    exploration_noise: float = ddpg.exploration_noise(0.2)
    gamma: float = ddpg.gamma()
    actor_lr: float = ddpg.actor_lr()
    critic_lr: float = ddpg.critic_lr()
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
