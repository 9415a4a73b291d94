"""Code lab `npg-step` (chapter 2): the natural-gradient step with a KL budget δ.

`xp` is numpy in the checks (and jax.numpy for the jax check): use xp.linalg.solve, xp.sqrt,
xp.sum.

    tutor lab check npg-step      tutor lab hint npg-step
"""


def natural_step(xp, F, g, delta):
    """The natural direction, its step size and the step, as chapter 2 writes them:

        x = F⁻¹g,   α = √(2δ / gᵀF⁻¹g),   step = α·x

    F      the Fisher matrix, symmetric positive definite (an n×n array)
    g      the policy gradient ∇θJ (an array of n numbers)
    delta  δ, the KL budget (a float)

    Returns (x, alpha, step).
    """
    raise NotImplementedError("write natural_step")
