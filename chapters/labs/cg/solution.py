"""Code lab `cg`: the reference solution."""


def conjugate_gradient(xp, fvp, g, iters):
    """Solve F x = g with only products F·v."""
    x = xp.zeros_like(g)
    r = g  # the residual g − F·x, with x = 0
    p = g  # the first search direction
    rr = xp.sum(r * r)
    for _ in range(iters):
        Fp = fvp(p)
        # α = rᵀr / pᵀFp; the 1e-20 keeps a zero residual off 0/0
        alpha = rr / (xp.sum(p * Fp) + 1e-20)
        x = x + alpha * p
        r = r - alpha * Fp
        rr_new = xp.sum(r * r)
        # p ← r + (r_newᵀr_new / rᵀr)·p keeps the directions conjugate
        p = r + (rr_new / (rr + 1e-20)) * p
        rr = rr_new
    return x
