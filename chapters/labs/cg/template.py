"""Code lab `cg` (chapter 3): conjugate gradient, TRPO's inner loop.

TRPO never builds the Fisher matrix F; it can only ask for products
F·v. Conjugate gradient solves F x = g with nothing else. `xp` is
numpy in the checks (jax.numpy in the jax check).

    tutor lab check cg        tutor lab hint cg
"""


def conjugate_gradient(xp, fvp, g, iters):
    """Solve F x = g for a symmetric positive-definite F known only by
    its products with vectors (chapter 3, "Sound in theory, heavy in
    practice").

    fvp    a function: fvp(v) returns F·v (shaped like v)
    g      the right-hand side, the policy gradient (n numbers)
    iters  how many iterations to run, all of them (an int); n of them
           solve an n×n system exactly, up to rounding

    Returns x, shaped like g, starting the iterations from x = 0. With
    g = 0 (or a residual that has reached 0) it must not divide 0 by 0.
    """
    raise NotImplementedError("write conjugate_gradient")
