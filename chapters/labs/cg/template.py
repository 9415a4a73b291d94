"""Code lab `cg` (chapter 3): conjugate gradient, TRPO's inner loop.

TRPO never builds the Fisher matrix F; it can only ask for products
F·v. Conjugate gradient solves F x = g with nothing else. `xp` is
numpy in the checks (jax.numpy in the jax check).

    tutor lab check cg        tutor lab hint cg
"""


def conjugate_gradient(xp, fvp, g, iters):
    """Approximately solve F x = g for symmetric positive-definite F.

    fvp    a function: fvp(v) returns F·v (shaped like v)
    g      the right-hand side, the policy gradient (n numbers)
    iters  how many iterations (an int); n of them solve an n×n
           system exactly, up to rounding

    Returns x, shaped like g.
    """
    raise NotImplementedError("write conjugate_gradient")
