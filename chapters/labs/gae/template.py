"""Code lab `gae` (chapter 4): advantages, backward in time.

`xp` is numpy in the checks and jax.numpy when PPO trains the
cart-pole with your function: build arrays with xp (jax arrays cannot
be assigned in place) and keep Python `if` away from arrays.

    tutor lab check gae        tutor lab hint gae
"""


def gae(xp, rewards, values, next_values, terminated, truncated,
        gamma, lam):
    """Advantages Ât and value targets Ât + V(st), time first.

    Each array has the shape [T] (one env) or [T, N] (N envs):
    rewards      rt
    values       V(st)
    next_values  V(st+1), the state step t reached; after a time-
                 limit cut, the episode's last state (not the next
                 episode's first)
    terminated   1.0 where st+1 is terminal, else 0.0
    truncated    1.0 where the time limit cut the episode after t
    gamma, lam   γ and λ (floats)

      δt = rt + γ(1 − terminatedt)·V(st+1) − V(st)
      Ât = δt + γλ(1 − terminatedt)(1 − truncatedt)·Ât+1
      and Â after the last step is 0.

    Returns (advantages, returns), both shaped like rewards.
    """
    raise NotImplementedError("write gae")
