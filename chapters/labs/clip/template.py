"""Code lab `clip` (chapter 5): PPO's clipped surrogate for a batch.

`xp` is the array namespace to compute with: numpy in the checks,
jax.numpy when PPO trains the cart-pole with your code. So compute with
xp's functions, and never a Python `if`, `and` or `min` on an array:
write conditions as boolean arrays, combined with & and |.

    tutor lab check clip        tutor lab hint clip
"""


def clipped_surrogate(xp, r, A, eps):
    """PPO's per-sample objective: the number its loss averages (and
    negates) on every minibatch. Chapter 4, "The clipped objective",
    derives it; chapter 5 works it by hand.

    r    the probability ratios πθ′(a|s) / πθ(a|s), one per sample
    A    the advantages Â, one per sample (shaped like r)
    eps  ε, the half-width of the band around 1 the ratio may move in
         before PPO stops rewarding the move (a float)

    Returns an array shaped like r: one objective value per sample, to
    be maximised.
    """
    raise NotImplementedError("write clipped_surrogate")


def zero_gradient(xp, r, A, eps):
    """Which samples the objective above no longer pushes: a boolean
    array shaped like r, True where its derivative in r is 0.

    Chapter 4, "Which side goes flat", says where; chapter 5's tables
    mark those rows "no — flat". A ratio exactly on the band's edge is
    not flat: the slope from inside the band counts there.
    """
    raise NotImplementedError("write zero_gradient")
