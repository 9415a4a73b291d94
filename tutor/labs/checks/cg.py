"""Cases of the `cg` lab: chapter 2's Fisher, a 3×3 system, TRPO's ten iterations on it, g = 0, an
ill-conditioned F, random systems. Expected values are ``calculators.solve_spd`` (exact, in
fractions, for these sizes): after n iterations CG must agree with the exact solution.
"""

from __future__ import annotations

import calculators as calc
from tutor.labs.checks import RANDOM_CASES, dot, make, matvec, rng
from tutor.labs.checks.npg_step import _spd


def _expected(a):
    return calc.solve_spd(a["fvp"]["matrix"], a["g"])


def _cg(direction: str = "conjugate", residual: float = -1.0, beta_inverted: bool = False,
        iterations=None):
    """Conjugate gradient in plain Python with one of the lab's mistakes built in."""
    def model(a):
        f, g = a["fvp"]["matrix"], a["g"]
        x, r, p = [0.0] * len(g), list(g), list(g)
        rr = dot(r, r)
        for _ in range(a["iters"] if iterations is None else iterations):
            fp = matvec(f, p)
            alpha = rr / (dot(p, fp) + 1e-20)
            x = [xi + alpha * pi for xi, pi in zip(x, p, strict=True)]
            r = [ri + residual * alpha * fi for ri, fi in zip(r, fp, strict=True)]
            new = dot(r, r)
            beta = (rr / (new + 1e-20)) if beta_inverted else new / (rr + 1e-20)
            p = list(r) if direction == "steepest" else [
                ri + beta * pi for ri, pi in zip(r, p, strict=True)]
            rr = new
        return x
    return model


MISTAKES = {
    "steepest_descent": _cg(direction="steepest"),
    "residual_sign": _cg(residual=1.0),
    "beta_inverted": _cg(beta_inverted=True),
    "one_iteration": _cg(iterations=1),
}

_F3 = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]]


def _inputs():
    out = [
        ("chapter 2's Fisher, 2 iterations", {"fvp": {"matrix": [[4.0, 0.0], [0.0, 0.5]]},
                                              "g": [1.0, 1.0], "iters": 2}, False),
        ("a 3×3 system, 3 iterations", {"fvp": {"matrix": _F3}, "g": [1.0, -2.0, 0.5],
                                        "iters": 3}, False),
        ("TRPO's 10 iterations on a 3×3 system", {"fvp": {"matrix": _F3}, "g": [1.0, -2.0, 0.5],
                                                  "iters": 10}, False),
        ("g = 0: nothing to solve", {"fvp": {"matrix": _F3}, "g": [0.0, 0.0, 0.0], "iters": 3},
         False),
        ("an ill-conditioned F (condition number 1e4)", {"fvp": {"matrix": [[1e4, 0.0],
                                                                            [0.0, 1.0]]},
                                                         "g": [1.0, 1.0], "iters": 2}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("cg", i)
        n = 4
        out.append((f"random {i + 1}", {"fvp": {"matrix": _spd(g, n)},
                                        "g": [g.gauss(0, 1) for _ in range(n)], "iters": n},
                    i == 0))
    return out


def cases():
    return [make("conjugate_gradient", label, args, _expected, MISTAKES, jax)
            for label, args, jax in _inputs()]
