"""REINFORCE's knobs (chapter 0): the hand-set step size α that makes or breaks vanilla PG.

The defaults end at a return of 500 on the cart-pole after 300k steps (seeds 0-9), and
``learning_rate=3.0`` (×10) shows the collapse chapter 0 describes on each of those seeds: a brief
rise, then a policy that drops the pole in about 9 steps for the rest of the run. Chosen from a
sweep (bench/RESULTS.md, section experiments): with 250 steps per env and V_φ's step 1e-3, α = 0.3
fell off the cliff itself on seed 8 and ×10 collapsed on 3 seeds of 5; 500 steps per env alone
made ×10 collapse on 5 of 5, but then α = 0.3 itself ended near 9 on 2 of 5; a V_φ learning three
times faster kept α = 0.3 working. On the reacher ``config/tuned.py`` switches to Adam on
normalised advantages (with the family's reacher settings): SGD on the raw Ĝ − V is the cart-pole's
lesson, not a way to hold a fingertip within 2 cm.
"""

from __future__ import annotations

from dataclasses import dataclass

from algorithms.config import onpolicy
from algorithms.config.fields import (
    POSITIVE,
    Domain,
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
    total_steps: int = total_steps(300_000, program=False)
    seed: int = seed()
    learning_rate: float = knob(0.3, "the hand-set step size; ×10 (3.0) shows the collapse",
                                symbol="α", chapter=0, domain=POSITIVE)
    optimizer: str = knob("sgd", "sgd is chapter 0's θ ← θ + αĝ; adam rescales each coordinate",
                          chapter=0, domain=Domain(choices=("sgd", "adam")))
    num_envs: int = onpolicy.num_envs()
    num_steps: int = onpolicy.num_steps(500)
    gamma: float = onpolicy.gamma(chapter=0)
    # off, so α acts on the raw ĝ (chapter 0's cliff is about that step size)
    normalize_advantages: bool = onpolicy.normalize_advantages(False)
    value_learning_rate: float = onpolicy.value_learning_rate(3e-3)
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
