"""Code lab `clip`: the reference solution."""


def clipped_surrogate(xp, r, A, eps):
    """L = min(r·A, clip(r, 1 − ε, 1 + ε)·A) for every sample."""
    clipped = xp.clip(r, 1.0 - eps, 1.0 + eps)
    return xp.minimum(r * A, clipped * A)


def zero_gradient(xp, r, A, eps):
    """Which samples have ∂L/∂r = 0."""
    # past the band on the side A wants, the min keeps the clipped
    # term, which does not change with r
    pushed_up = (A > 0) & (r > 1.0 + eps)
    pushed_down = (A < 0) & (r < 1.0 - eps)
    return pushed_up | pushed_down | (A == 0)
