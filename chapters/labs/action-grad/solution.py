"""Code lab `action-grad`: the reference solution."""


def action_gradient(xp, q, a, h):
    """∂Q/∂aᵢ ≈ (Q(a + h·eᵢ) − Q(a − h·eᵢ)) / 2h, coordinate by coordinate."""
    slopes = []
    for e in xp.eye(a.shape[0]):  # the unit vectors e₁ … eₙ
        slopes.append((q(a + h * e) - q(a - h * e)) / (2 * h))
    return xp.stack(slopes)
