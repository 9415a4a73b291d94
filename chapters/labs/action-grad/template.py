"""Code lab `action-grad` (chapter 6): ∇aQ by central differences.

DDPG's actor climbs ∇aQ(s, a). Here the critic is a black box q(a)
you can only evaluate. `xp` is numpy in the checks (jax.numpy in the
jax check): build vectors with xp, never by assigning into an array.

    tutor lab check action-grad        tutor lab hint action-grad
"""


def action_gradient(xp, q, a, h):
    """For every coordinate i of the action:

        ∂Q/∂aᵢ ≈ (Q(a + h·eᵢ) − Q(a − h·eᵢ)) / 2h

    q  the critic at a fixed state: q(a) is a number
    a  the actor's action (an array of n numbers)
    h  the nudge (a float)

    Returns the n slopes, shaped like a.
    """
    raise NotImplementedError("write action_gradient")
