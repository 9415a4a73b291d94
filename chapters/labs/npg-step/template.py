"""Code lab `npg-step` (chapter 2): the natural-gradient step.

`xp` is numpy in the checks (jax.numpy in the jax check): use
xp.linalg.solve, xp.sqrt and xp.sum.

    tutor lab check npg-step        tutor lab hint npg-step
"""


def natural_step(xp, F, g, delta):
    """The natural direction, its step size and the step:

        x = F⁻¹g,   α = √(2δ / gᵀF⁻¹g),   step = α·x

    F      the Fisher matrix, symmetric positive definite (n×n)
    g      the policy gradient ∇θJ (n numbers)
    delta  δ, the KL budget (a float)

    Returns (x, alpha, step).
    """
    raise NotImplementedError("write natural_step")
