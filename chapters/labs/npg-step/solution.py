"""Code lab `npg-step`: the reference solution."""


def natural_step(xp, F, g, delta):
    """x = F⁻¹g, α = √(2δ / gᵀF⁻¹g), step = α·x."""
    x = xp.linalg.solve(F, g)  # F⁻¹g without forming F⁻¹
    alpha = xp.sqrt(2.0 * delta / xp.sum(g * x))
    return x, alpha, alpha * x
