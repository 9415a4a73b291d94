"""Code lab `sac-alpha` (chapter 7): how SAC learns its temperature.

`xp` is numpy in the checks and jax.numpy when SAC trains the
continuous cart-pole with your functions (then the gradient of your
loss in log_alpha is what moves α).

    tutor lab check sac-alpha        tutor lab hint sac-alpha
"""


def target_entropy(xp, action_dim):
    """The entropy SAC steers its policy toward when it learns α, by the
    usual rule (chapter 7, "How α learns: a target entropy").

    action_dim  how many numbers one action has (an int)

    Returns one number, in nats.
    """
    raise NotImplementedError("write target_entropy")


def alpha_loss(xp, log_alpha, logp, target_entropy):
    """The loss SAC descends in log α on a batch of freshly sampled
    actions (chapter 7, "How α learns: a target entropy").

    log_alpha       log α, the number being learned (a float)
    logp            log π(a|s) of an action sampled at each of the batch's
                    states (an array)
    target_entropy  the target entropy (a float)

    Returns one number. Descending it must raise α when the batch's
    policy is less random than the target and lower α when it is more
    random.
    """
    raise NotImplementedError("write alpha_loss")
