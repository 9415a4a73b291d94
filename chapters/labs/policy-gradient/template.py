"""Code lab `policy-gradient` (chapter 3): REINFORCE's estimator.

`xp` is numpy in the checks and jax.numpy when REINFORCE trains the
cart-pole with your functions: build arrays with xp (a jax array cannot
be assigned in place) and keep Python `if` away from arrays.

    tutor lab check policy-gradient        tutor lab hint policy-gradient
"""


def reward_to_go(xp, rewards, dones, last_value, gamma):
    """The discounted return from each step to the end of its episode,
    over a rollout of fixed length that crosses episode ends (chapter 3,
    "At the old policy, the surrogate climbs as J does": the Ât of
    REINFORCE is this return minus a baseline).

    rewards     the reward of step t, shape [T] or [T, N] (time first)
    dones       1.0 where the episode ended after step t, else 0.0
    last_value  the critic's value of the state after the rollout's last
                step, shape [] or [N]: the episode running there goes on
    gamma       the discount γ (a float)

    Returns the rewards-to-go, shaped like rewards.
    """
    raise NotImplementedError("write reward_to_go")


def pg_loss(xp, logp, returns, values):
    """REINFORCE's loss: one number whose gradient is minus the
    policy-gradient estimate, with the critic's value as the baseline.

    logp     log πθ(at|st) of the actions taken (an array; when training,
             the gradient flows through it)
    returns  the rewards-to-go of those steps (shaped like logp)
    values   the critic's V(st), the baseline (shaped like logp)

    Returns one number, to be minimised.
    """
    raise NotImplementedError("write pg_loss")
