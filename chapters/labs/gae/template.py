"""Code lab `gae` (chapter 4): advantages, backward in time.

`xp` is numpy in the checks and jax.numpy when PPO trains the
cart-pole with your function: build arrays with xp (jax arrays cannot
be assigned in place) and keep Python `if` away from arrays.

    tutor lab check gae        tutor lab hint gae
"""


def gae(xp, rewards, values, next_values, terminated, truncated,
        gamma, lam):
    """Generalised advantage estimates over a rollout, and the critic's
    targets, as PPO computes them before its epochs (chapter 4, "Where Â
    comes from: advantages and GAE").

    Each array has the shape [T] (one env) or [T, N] (N envs side by
    side), time first:
    rewards      the reward of step t
    values       the critic's value of the state step t started from
    next_values  the critic's value of the state step t reached; after a
                 time-limit cut, the cut episode's last state (not the
                 next episode's first)
    terminated   1.0 where step t ended its episode for real, else 0.0
    truncated    1.0 where the time limit cut the episode after step t
    gamma, lam   the discount γ and GAE's λ (floats)

    Returns (advantages, returns), both shaped like rewards: Ât, and the
    λ-returns the critic regresses on.
    """
    raise NotImplementedError("write gae")
