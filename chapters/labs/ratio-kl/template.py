"""Code lab `ratio-kl` (chapter 3): the importance ratio and the KL of
two categorical policies, from log-probabilities (as a policy network
gives them).

`xp` is numpy in the checks (jax.numpy in the jax check): use xp.exp,
xp.sum and xp.where.

    tutor lab check ratio-kl        tutor lab hint ratio-kl
"""


def ratio(xp, logp_new, logp_old):
    """r = πnew(a|s) / πold(a|s) for every sample, from the logs
    log πnew(a|s) and log πold(a|s). Shaped like logp_new.
    """
    raise NotImplementedError("write ratio")


def categorical_kl(xp, logp, logq):
    """KL(p‖q) = Σᵢ pᵢ (ln pᵢ − ln qᵢ) in nats, over the last axis.

    logp, logq  log-probabilities of the actions, shape [n] or
                [batch, n]; an entry may be −∞ (never taken)

    Returns one KL per row: shape [] or [batch].
    """
    raise NotImplementedError("write categorical_kl")
