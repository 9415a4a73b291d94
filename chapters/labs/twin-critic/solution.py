"""Code lab `twin-critic`: the reference solution."""


def critic_loss(xp, q1, q2, r, gamma, done, q1_next, q2_next,
                q1_next_target, q2_next_target):
    """Σⱼ mean (Qⱼ(s, a) − y)², y = r + γ(1 − done)·min(Q′1, Q′2)(s′, a′)."""
    # the target networks give the target; the online q1_next, q2_next are not used
    y = r + gamma * (1.0 - done) * xp.minimum(q1_next_target, q2_next_target)
    return xp.mean((q1 - y) ** 2) + xp.mean((q2 - y) ** 2)


def polyak_update(xp, target, online, tau):
    """φ′ ← τφ + (1 − τ)φ′."""
    return tau * online + (1.0 - tau) * target
