"""Code lab `gae` (chapter 4): generalised advantage estimation, backward in time.

`xp` is numpy in the checks and jax.numpy when PPO trains the cart-pole with your function, so
build arrays with xp (no in-place assignment: jax arrays cannot be changed), and keep Python `if`
away from arrays.

    tutor lab check gae      runs the checks        tutor lab hint gae     the next hint
"""


def gae(xp, rewards, values, next_values, terminated, truncated, gamma, lam):
    """Advantages Ât and value targets Ât + V(st) for a rollout, time first.

    Every array has the shape [T] (one env) or [T, N] (N envs side by side):

    rewards      rt
    values       V(st)
    next_values  V(st+1), the value of the state step t reached; after a time-limit cut it is
                 the episode's last state, not the next episode's first
    terminated   1.0 where st+1 is terminal (nothing follows it), else 0.0
    truncated    1.0 where the time limit cut the episode after step t, else 0.0
    gamma, lam   γ and λ (floats)

        δt = rt + γ(1 − terminatedt)·V(st+1) − V(st)
        Ât = δt + γλ(1 − terminatedt)(1 − truncatedt)·Ât+1,   Â after the last step = 0

    Returns (advantages, returns), both shaped like rewards.
    """
    raise NotImplementedError("write gae")
