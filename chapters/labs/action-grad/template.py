"""Code lab `action-grad` (chapter 6): the critic's slope in action space.

DDPG's actor climbs the critic's slope in a. Here the critic is a black
box q(a) you can only evaluate. `xp` is numpy in the checks (jax.numpy
in the jax check): build vectors with xp, never by assigning into an
array.

    tutor lab check action-grad        tutor lab hint action-grad
"""


def action_gradient(xp, q, a, h):
    """The critic's slope at a in every action coordinate, from values
    of the critic alone (chapter 6, "Checking the slope numerically").

    q  the critic at a fixed state: q(a) is one number
    a  the actor's action (an array of n numbers)
    h  how far to nudge a coordinate (a float)

    Returns the n slopes, shaped like a, exact up to rounding when the
    critic is quadratic in a.
    """
    raise NotImplementedError("write action_gradient")
