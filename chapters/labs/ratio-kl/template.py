"""Code lab `ratio-kl` (chapter 3): the importance ratio and the KL of
two categorical policies, from log-probabilities (as a policy network
gives them).

`xp` is numpy in the checks (jax.numpy in the jax check).

    tutor lab check ratio-kl        tutor lab hint ratio-kl
"""


def ratio(xp, logp_new, logp_old):
    """The importance ratio of each sample: how many times more likely
    the new policy makes the action than the policy that collected it
    (chapter 3, "Borrow the old policy's states").

    logp_new, logp_old  log πnew(a|s) and log πold(a|s), one per sample

    Returns an array shaped like logp_new. Probabilities such as e^−800
    are 0 as floats: keep to the logs as long as you can.
    """
    raise NotImplementedError("write ratio")


def categorical_kl(xp, logp, logq):
    """The KL divergence KL(p‖q) of two categorical policies, in nats,
    one per state (chapter 2, "Measure the distance between
    policies").

    logp, logq  log-probabilities of the actions, shape [n] or
                [batch, n]; an entry may be −∞ (an action never taken)

    Returns one KL per row: shape [] or [batch]. An action p never takes
    adds nothing.
    """
    raise NotImplementedError("write categorical_kl")
