"""Code lab `twin-critic` (chapter 6): the critics' side of TD3 and SAC.

`xp` is numpy in the checks (jax.numpy in the jax check): use xp's
functions, and `done` as a number, never in an `if`.

    tutor lab check twin-critic        tutor lab hint twin-critic
"""


def critic_loss(xp, q1, q2, r, gamma, done, q1_next, q2_next,
                q1_next_target, q2_next_target):
    """The loss the twin critics' step descends on a minibatch (chapter
    6, "Keep every transition" for target networks, "TD3: three patches"
    for the pair of critics).

    q1, q2                          the two online critics at (s, a): the
                                    values being trained
    r                               rewards
    done                            1.0 where s′ is terminal (a time-limit
                                    cut keeps 0.0)
    gamma                           the discount γ (a float)
    q1_next, q2_next                the two online critics at (s′, a′)
    q1_next_target, q2_next_target  the two target critics at (s′, a′)

    The arrays hold one value per sample. Both critics regress on one
    shared target built from the networks that trail the online ones.
    Returns one number: the two critics' mean squared errors, added.
    """
    raise NotImplementedError("write critic_loss")


def polyak_update(xp, target, online, tau):
    """The target network's move after an update: it trails the online
    network, going only part of the way toward it, τ saying how large a
    part (chapter 6, "Keep every transition").

    target  the target network's weights (an array)
    online  the online network's weights (shaped like target)
    tau     τ in [0, 1] (a float)

    Returns the target's new weights, shaped like target.
    """
    raise NotImplementedError("write polyak_update")
