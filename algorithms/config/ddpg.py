"""DDPG's knobs (chapter 6): the replay buffer, the target networks' rate τ and the action noise.

The defaults solve mini_envs/CartPoleContinuous-v0. Why τ = 0.05 and not the papers' 0.005 (TD3
and SAC share the reason): the target network lags the critic, so a value near 1/(1 − γ) = 100
(the cart-pole's +1 per step) is approached with a time constant of about 1/(τ(1 − γ)) updates:
20,000 at τ = 0.005, longer than the whole budget, but 2,000 at τ = 0.05. The ``q_estimate``
metric shows the lag.
"""

from __future__ import annotations

from dataclasses import dataclass

from algorithms.config.fields import (
    COUNT,
    NON_NEGATIVE,
    NON_NEGATIVE_INT,
    POSITIVE,
    UNIT,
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


def gamma() -> float:
    return knob(0.99, "discount in the target y = r + γ(1 − done)Q′", symbol="γ", chapter=6,
                domain=UNIT)


def tau() -> float:
    return knob(0.05, "Polyak rate of the target networks, φ′ ← τφ + (1 − τ)φ′", symbol="τ",
                chapter=6, domain=UNIT)


def actor_lr() -> float:
    return knob(1e-3, "Adam's step size for the actor θ", chapter=6, domain=POSITIVE)


def critic_lr() -> float:
    return knob(1e-3, "Adam's step size for the critics φ", chapter=6, domain=POSITIVE)


def batch_size() -> int:
    return knob(256, "transitions per minibatch drawn from the buffer", domain=COUNT)


def buffer_size() -> int:
    return knob(100_000, "replay capacity; the oldest transitions are dropped first", chapter=6,
                domain=COUNT)


def warmup_steps() -> int:
    return knob(1_000, "uniformly random actions before the first update, to fill the buffer",
                chapter=6, domain=NON_NEGATIVE_INT)


def update_every() -> int:
    return knob(50, "env steps between update calls; each call runs update_every · "
                "updates_per_step updates (speed only: the ratio of updates to data is the same)",
                domain=COUNT)


def updates_per_step() -> float:
    return knob(1.0, "gradient updates per env step, the update-to-data ratio", chapter=6,
                domain=POSITIVE)


def probe_episodes() -> int:
    return knob(10, "recent episodes whose start states measure the critic's bias Q(s₀, μ(s₀)) "
                "against the return observed", chapter=6, domain=COUNT)


def exploration_noise(default: float) -> float:
    return knob(default, "σ of the Gaussian noise added to μ(s) while acting, in half-Box units",
                symbol="σ", chapter=6, domain=NON_NEGATIVE)


@dataclass(frozen=True)
class Config:
    total_steps: int = total_steps(50_000, program=False)
    seed: int = seed()
    tau: float = tau()
    exploration_noise: float = exploration_noise(0.1)
    gamma: float = gamma()
    actor_lr: float = actor_lr()
    critic_lr: float = critic_lr()
    hidden_sizes: tuple[int, ...] = hidden_sizes()
    batch_size: int = batch_size()
    buffer_size: int = buffer_size()
    warmup_steps: int = warmup_steps()
    update_every: int = update_every()
    updates_per_step: float = updates_per_step()
    probe_episodes: int = probe_episodes()
    normalize_obs: bool = normalize_obs()
    eval_every: int = eval_every(5_000)
    eval_episodes: int = eval_episodes()
    probe_every: int = probe_every()
    probe_samples: int = probe_samples()

    def __post_init__(self) -> None:
        check_fields(self)
