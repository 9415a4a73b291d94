"""Code lab `sac-alpha`: the reference solution."""


def target_entropy(xp, action_dim):
    """H̄ = −dim(A)."""
    return -float(action_dim)


def alpha_loss(xp, log_alpha, logp, target_entropy):
    """L(α) = mean(−log α · (log π(a|s) + H̄)); ∂L/∂log α = H − H̄."""
    # in the order of algorithms/sac.py's alpha_loss, so the trained curve matches the library's
    return xp.mean(-log_alpha * (logp + target_entropy))
