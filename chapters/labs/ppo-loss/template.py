"""Code lab `ppo-loss` (chapter 4): the loss PPO's SGD descends.

`xp` is numpy in the checks and jax.numpy when PPO trains the
cart-pole with your loss (then the gradient flows through logp_new,
values and entropy): compute with xp, and no Python `if` on arrays.

    tutor lab check ppo-loss        tutor lab hint ppo-loss
"""


def ppo_loss(xp, logp_new, logp_old, advantages, values, returns, entropy,
             eps, vf_coef, ent_coef):
    """PPO's whole loss on one minibatch (chapter 4, "The whole loss and
    its knobs"; its policy part is chapter 5's clipped objective).

    logp_new    log πθ′(a|s) of each sample under the policy being fitted
    logp_old    log πθ(a|s) under the policy that collected the rollout
    advantages  the advantages Â as GAE gave them; the loss uses them
                normalised over this minibatch to mean 0 and spread 1
                (the spread is the standard deviation, plus 1e−8)
    values      the critic's V(s) of each sample
    returns     the critic's targets R̂
    entropy     the policy's entropy H(π(·|s)) at each sample's state
    eps         the clip's ε (a float)
    vf_coef     the value loss's weight c_v (a float)
    ent_coef    the entropy bonus's weight c_H (a float)

    The arrays hold one value per sample. Returns one number, to be
    minimised: lowering it must raise the clipped objective, shrink the
    critic's error (with the ½ the chapter writes) and raise the entropy.
    """
    raise NotImplementedError("write ppo_loss")
