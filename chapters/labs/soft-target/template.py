"""Code lab `soft-target` (chapter 7): a categorical policy's entropy
and SAC's soft target.

`xp` is numpy in the checks (jax.numpy in the jax check).

    tutor lab check soft-target        tutor lab hint soft-target
"""


def entropy(xp, p):
    """The entropy of a categorical policy in nats, over the last axis
    (chapter 7, "Entropy: how spread out a policy is").

    p  probabilities, shape [n] or [batch, n]; some may be exactly 0
       (such an action adds nothing)

    Returns one entropy per row: shape [] or [batch].
    """
    raise NotImplementedError("write entropy")


def soft_target(xp, r, gamma, done, q1, q2, alpha, logp_next):
    """SAC's target for both critics: TD3's cautious target with the
    entropy bonus of the next step (chapter 7, "Soft actor-critic").

    r          rewards
    done       1.0 where s′ is terminal, else 0.0 (a time-limit cut
               keeps 0.0: s′ still had a future)
    q1, q2     the two target critics at (s′, a′), a′ freshly drawn from
               the policy at s′
    logp_next  log π(a′|s′) of that draw
    gamma      the discount γ (a float)
    alpha      the temperature α (a float)

    The arrays hold one value per sample; returns one target per sample.
    """
    raise NotImplementedError("write soft_target")
