"""Code lab `npg-step` (chapter 2): the natural-gradient step.

`xp` is numpy in the checks (jax.numpy in the jax check): xp.linalg,
xp.sqrt and xp.sum are there.

    tutor lab check npg-step        tutor lab hint npg-step
"""


def natural_step(xp, F, g, delta):
    """The natural-gradient step that spends the KL budget exactly
    (chapter 2, "The natural gradient step"; TRPO's full step in chapter 3).

    F      the Fisher matrix, symmetric positive definite (n×n)
    g      the policy gradient ∇θJ (n numbers)
    delta  the KL budget δ (a float)

    Returns (x, alpha, step): the natural direction, which F maps onto g;
    the step size (one number) at which the quadratic KL estimate of the
    step, as F measures it, equals δ; and the step itself.
    """
    raise NotImplementedError("write natural_step")
