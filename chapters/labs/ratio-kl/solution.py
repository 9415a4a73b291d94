"""Code lab `ratio-kl`: the reference solution."""


def ratio(xp, logp_new, logp_old):
    """r = πnew/πold, divided in log space."""
    return xp.exp(logp_new - logp_old)


def categorical_kl(xp, logp, logq):
    """KL(p‖q) = Σᵢ pᵢ (ln pᵢ − ln qᵢ) over the last axis."""
    p = xp.exp(logp)
    # 0·ln 0 = 0: an action p never takes adds nothing (computed,
    # it would be 0·(−∞) = nan)
    terms = xp.where(p > 0, p * (logp - logq), 0.0)
    return xp.sum(terms, axis=-1)
