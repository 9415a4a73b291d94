"""Code lab `line-search`: the reference solution."""


def line_search(xp, surrogate, kl, theta, step, delta, shrink,
                max_backtracks):
    """θ′ = θ + cʲΔ for the first j with KL̄(θ, θ′) ≤ δ and L(θ′) > L(θ)."""
    base = surrogate(theta)
    # walk from the shortest candidate to the full step: each one that passes replaces what
    # is kept, so the first (longest) passing one is what remains (no `break` under jax.jit)
    theta_new, backtracks, accepted = theta, max_backtracks, False
    for j in reversed(range(max_backtracks)):
        candidate = theta + shrink ** j * step
        passes = (kl(candidate) <= delta) & (surrogate(candidate) > base)
        theta_new = xp.where(passes, candidate, theta_new)
        backtracks = xp.where(passes, j, backtracks)
        accepted = passes | accepted
    return theta_new, backtracks, accepted
