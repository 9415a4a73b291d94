"""Code lab `clip` (chapter 5): PPO's clipped surrogate for a batch.

`xp` is the array namespace to compute with: numpy in the checks,
jax.numpy when the cart-pole trains with your code. So use xp.minimum,
xp.clip, xp.where, and never a Python `if` on an array: write
conditions as boolean arrays, combined with & and |.

    tutor lab check clip        tutor lab hint clip
"""


def clipped_surrogate(xp, r, A, eps):
    """L = min(r·A, clip(r, 1 − ε, 1 + ε)·A) for every sample.

    r    the ratios πθ′(a|s) / πθ(a|s), one per sample (an array)
    A    the advantages Â, one per sample (shaped like r)
    eps  ε, the half-width of the band [1 − ε, 1 + ε] (a float)

    Returns an array shaped like r (PPO maximises its mean).
    """
    raise NotImplementedError("write clipped_surrogate")


def zero_gradient(xp, r, A, eps):
    """Which samples have ∂L/∂r = 0: a boolean array shaped like r.

    Where the min keeps the clipped term and that term does not
    depend on r. Chapter 5's tables mark those rows "no — flat".
    """
    raise NotImplementedError("write zero_gradient")
