"""Code lab `td3-target` (chapter 6): the target of TD3's critics.

`xp` is numpy in the checks and jax.numpy when TD3 trains the
continuous cart-pole with your functions: compute with xp's functions,
and use `done` as a number, never in an `if`.

    tutor lab check td3-target        tutor lab hint td3-target
"""


def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):
    """TD3's second patch: the target actor's action at s′, jittered by
    noise of bounded size and kept inside the action box (chapter 6,
    "TD3: three patches").

    mu_next    the target actor's actions μ′(s′) (an array)
    z          standard-normal draws, one per action entry
    sigma      the noise scale σ (a float)
    c          the largest size the noise may have (a float)
    low, high  the action box (floats)

    Returns the actions the target critics are asked about, shaped like
    mu_next.
    """
    raise NotImplementedError("write smoothed_target_action")


def td3_target(xp, r, gamma, done, q1, q2):
    """TD3's Bellman target for both critics, with its first patch, the
    cautious pair of critics (chapter 6, "TD3: three patches").

    r       rewards (an array)
    gamma   the discount γ (a float)
    done    1.0 where s′ is terminal, else 0.0 (an array; a time-limit
            cut keeps 0.0: s′ still had a future)
    q1, q2  the two target critics at (s′, the smoothed action)

    Returns one target per sample, shaped like r.
    """
    raise NotImplementedError("write td3_target")
