"""Code lab `clip` (chapter 5): PPO's clipped surrogate, for a batch of samples.

Write the two functions below. `xp` is the array namespace to compute with: numpy in the checks,
jax.numpy when the cart-pole trains with your code. So use xp.minimum, xp.clip, xp.where and
friends, and never a Python `if` on an array (write conditions as boolean arrays).

    tutor lab check clip     runs the checks        tutor lab hint clip    the next hint
"""


def clipped_surrogate(xp, r, A, eps):
    """L = min(r·A, clip(r, 1 − ε, 1 + ε)·A) for every sample (PPO maximises its mean).

    r    the probability ratios πθ′(a|s) / πθ(a|s), one per sample (an array)
    A    the advantages Â, one per sample (an array shaped like r)
    eps  ε, the half-width of the band [1 − ε, 1 + ε] (a float)

    Returns an array shaped like r.
    """
    raise NotImplementedError("write clipped_surrogate")


def zero_gradient(xp, r, A, eps):
    """Which samples have ∂L/∂r = 0: a boolean array shaped like r.

    Those are the samples where the min keeps the clipped term and that term does not depend on r.
    Chapter 5's table says where: look at the rows marked "no — flat".
    """
    raise NotImplementedError("write zero_gradient")
