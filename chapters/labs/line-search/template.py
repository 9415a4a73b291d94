"""Code lab `line-search` (chapter 3): TRPO's backtracking line search.

`xp` is numpy in the checks and jax.numpy when TRPO trains the
cart-pole with your search, inside its jitted update: there the tests'
outcomes are not known while the code is traced, so a Python `if` or
`break` on them fails. Keep every candidate's verdict as an array and
choose with xp.where.

    tutor lab check line-search        tutor lab hint line-search
"""


def line_search(xp, surrogate, kl, theta, step, delta, shrink,
                max_backtracks):
    """TRPO's step after the natural direction is known: try shorter
    and shorter fractions of the full step and take the first that keeps
    the trust region and improves the surrogate (chapter 3, "Climbing
    inside the circle, with a line search").

    surrogate       a function: surrogate(θ′) is the surrogate objective
                    at θ′ (one number)
    kl              a function: kl(θ′) is the measured mean KL from the
                    policy at theta to the one at θ′ (one number)
    theta           the current parameters (an array)
    step            the full proposed step (shaped like theta)
    delta           the KL budget δ (a float); a KL equal to δ is allowed
    shrink          the factor c in (0, 1) between one candidate's
                    fraction of the step and the next one's (a float)
    max_backtracks  how many candidates to try at most, the full step
                    first (an int)

    Returns (theta_new, backtracks, accepted): the parameters taken
    (theta itself when no candidate passes); how many candidates were
    rejected before the one taken (max_backtracks when none passed); and
    whether one passed (True or False).
    """
    raise NotImplementedError("write line_search")
