"""Code lab `soft-target` (chapter 7): a categorical policy's entropy
and SAC's soft target.

`xp` is numpy in the checks (jax.numpy in the jax check): use xp.log,
xp.sum, xp.where and xp.minimum.

    tutor lab check soft-target        tutor lab hint soft-target
"""


def entropy(xp, p):
    """H = −Σᵢ pᵢ ln pᵢ in nats, over the last axis.

    p  probabilities, shape [n] or [batch, n]; some may be exactly 0
       (0·ln 0 counts as 0)

    Returns one entropy per row: shape [] or [batch].
    """
    raise NotImplementedError("write entropy")


def soft_target(xp, r, gamma, done, q1, q2, alpha, logp_next):
    """For every sample, with a′ drawn from π(·|s′):

        y = r + γ(1 − d)·(min(Q1′, Q2′)(s′, a′) − α log π(a′|s′))

    r, done, q1, q2, logp_next  arrays, one value per sample
                                (done is 1.0 where s′ ended it)
    gamma, alpha                γ and the temperature α (floats)
    """
    raise NotImplementedError("write soft_target")
