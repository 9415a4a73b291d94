"""Cases of the `action-grad` lab: chapter 6's critic, the fill-in lab's h = 0.1, the README's
critic, a 3-D action, random critics. The critic is quadratic, Q(a) = c − ½Σkᵢ(aᵢ − a*ᵢ)², so
central differences are exact up to rounding; the expected values are ``calculators.action_grad``'s
analytic gradient k ⊙ (a* − a).
"""

from __future__ import annotations

import calculators as calc
from calculators.critic import quadratic_q
from tutor.labs.checks import RANDOM_CASES, make, rng


def _expected(a):
    q = a["q"]["critic"]
    return list(calc.action_grad(a["a"], q["target"], q["curvature"], c=q["c"]).value("analytic"))


def _q(a, point):
    q = a["q"]["critic"]
    return quadratic_q(point, q["target"], q["curvature"], q["c"])


def _nudged(a, i, step):
    return [x + (step if j == i or i is None else 0.0) for j, x in enumerate(a["a"])]


def _slopes(f):
    return lambda a: [f(a, i, a["h"]) for i in range(len(a["a"]))]


MISTAKES = {
    "forward_difference": _slopes(lambda a, i, h: (_q(a, _nudged(a, i, h)) - _q(a, a["a"])) / h),
    "divided_by_h": _slopes(lambda a, i, h: (_q(a, _nudged(a, i, h))
                                             - _q(a, _nudged(a, i, -h))) / h),
    "sign_flipped": _slopes(lambda a, i, h: (_q(a, _nudged(a, i, -h))
                                             - _q(a, _nudged(a, i, h))) / (2 * h)),
    "nudged_all": _slopes(lambda a, i, h: (_q(a, _nudged(a, None, h))
                                           - _q(a, _nudged(a, None, -h))) / (2 * h)),
}


def _critic(target, curvature, c=0.0):
    return {"critic": {"target": target, "curvature": curvature, "c": c}}


def _inputs():
    out = [
        ("chapter 6: a* = (0.5, 0.3), k = (2, 1), a = (0.2, −0.1)",
         {"q": _critic([0.5, 0.3], [2.0, 1.0]), "a": [0.2, -0.1], "h": 1e-4}, False),
        ("the fill-in lab's h = 0.1 at a = (0.9, 0.6)",
         {"q": _critic([0.5, 0.3], [2.0, 1.0]), "a": [0.9, 0.6], "h": 0.1}, False),
        ("the README's critic, k = (1, 2)", {"q": _critic([0.5, 0.3], [1.0, 2.0]),
                                              "a": [0.2, -0.1], "h": 1e-3}, False),
        ("a 3-D action with a peak value c = 4", {"q": _critic([0.1, -0.4, 0.8], [3.0, 0.5, 1.5],
                                                               4.0),
                                                  "a": [-0.2, 0.3, 0.1], "h": 1e-3}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("action-grad", i)
        n = 3
        out.append((f"random {i + 1}", {
            "q": _critic([g.uniform(-1, 1) for _ in range(n)],
                         [round(g.uniform(0.5, 3), 2) for _ in range(n)], round(g.gauss(0, 2), 2)),
            "a": [g.uniform(-1, 1) for _ in range(n)], "h": 0.01}, i == 0))
    return out


def cases():
    return [make("action_gradient", label, args, _expected, MISTAKES, jax)
            for label, args, jax in _inputs()]
