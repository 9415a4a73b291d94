"""Code lab `ppo-loss`: the reference solution."""


def ppo_loss(xp, logp_new, logp_old, advantages, values, returns, entropy,
             eps, vf_coef, ent_coef):
    """L = −L_CLIP + c_v·½(V − R̂)² − c_H·H, each term averaged."""
    # in the order of algorithms/ppo.py's ppo_loss, so the trained curve matches the library's
    # bit for bit (under jax.jit another order may round differently)
    ratio = xp.exp(logp_new - logp_old)  # r = πθ′(a|s) / πθ(a|s)
    adv = (advantages - xp.mean(advantages)) / (xp.std(advantages) + 1e-8)
    clipped = xp.clip(ratio, 1.0 - eps, 1.0 + eps)
    policy_loss = -xp.mean(xp.minimum(ratio * adv, clipped * adv))
    value_loss = 0.5 * xp.mean((values - returns) ** 2)
    return policy_loss + vf_coef * value_loss - ent_coef * xp.mean(entropy)
