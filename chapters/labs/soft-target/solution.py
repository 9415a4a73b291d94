"""Code lab `soft-target`: the reference solution."""


def entropy(xp, p):
    """H = −Σᵢ pᵢ ln pᵢ over the last axis."""
    # ln 1 = 0 stands in where p = 0, so 0·ln 0 counts as 0
    safe = xp.where(p > 0, p, 1.0)
    return -xp.sum(p * xp.log(safe), axis=-1)


def soft_target(xp, r, gamma, done, q1, q2, alpha, logp_next):
    """y = r + γ(1 − d)·(min(Q1′, Q2′) − α log π(a′|s′))."""
    soft_value = xp.minimum(q1, q2) - alpha * logp_next
    return r + gamma * (1.0 - done) * soft_value
