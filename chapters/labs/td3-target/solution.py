"""Code lab `td3-target`: the reference solution."""


def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):
    """ã = clip(μ′(s′) + clip(σ·z, −c, c), low, high)."""
    noise = xp.clip(sigma * z, -c, c)
    return xp.clip(mu_next + noise, low, high)


def td3_target(xp, r, gamma, done, q1, q2):
    """y = r + γ(1 − d)·min(Q1′, Q2′)."""
    return r + gamma * (1.0 - done) * xp.minimum(q1, q2)
