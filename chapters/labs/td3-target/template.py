"""Code lab `td3-target` (chapter 6): the target of TD3's critics.

`xp` is numpy in the checks and jax.numpy when TD3 trains the
continuous cart-pole with your functions: compute with xp.clip and
xp.minimum, and use `done` as a number, never in an `if`.

    tutor lab check td3-target        tutor lab hint td3-target
"""


def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):
    """Target policy smoothing, for every sample:

        ã = clip(μ′(s′) + clip(σ·z, −c, c), low, high)

    mu_next    μ′(s′), the target actor's actions (an array)
    z          standard-normal draws (shaped like mu_next)
    sigma, c   the noise scale σ and its clip c (floats)
    low, high  the action box (floats)
    """
    raise NotImplementedError("write smoothed_target_action")


def td3_target(xp, r, gamma, done, q1, q2):
    """y = r + γ(1 − d)·min(Q1′(s′, ã), Q2′(s′, ã)) for every sample.

    r       rewards (an array)
    gamma   γ (a float)
    done    1.0 where the episode ended at s′, else 0.0 (an array)
    q1, q2  the two target critics at (s′, ã) (arrays)
    """
    raise NotImplementedError("write td3_target")
