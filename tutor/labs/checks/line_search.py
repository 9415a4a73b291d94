"""Cases of the `line-search` lab: a full step that passes; one whose measured KL breaks δ (the
quadratic model sized it to δ, the true KL grows faster); one that stays inside δ but lowers the
surrogate; a surrogate that is not 0 at θ; a candidate whose KL is exactly δ; none passing;
random problems.

The surrogate is L(θ′) = c + gᵀd − ½dᵀHd and the KL is q·(1 + k·√(2q)) with q = ½dᵀFd,
d = θ′ − θ (the sandbox builds both as functions; ``show`` prints them). Each candidate's KL
and gain are worked here in plain Python and the verdict is ``calculators.iterative``'s: the
first candidate with KL ≤ δ and a positive gain.
"""

from __future__ import annotations

import math

from calculators.iterative import first_acceptable
from tutor.labs.checks import RANDOM_CASES, dot, make, matvec, rng
from tutor.labs.checks.npg_step import _spd


def _surrogate(spec: dict, theta: list[float]) -> float:
    d = [a - b for a, b in zip(theta, spec["theta0"], strict=True)]
    return spec.get("c", 0.0) + dot(spec["g"], d) - 0.5 * dot(d, matvec(spec["H"], d))


def _kl(spec: dict, theta: list[float]) -> float:
    d = [a - b for a, b in zip(theta, spec["theta0"], strict=True)]
    q = 0.5 * dot(d, matvec(spec["F"], d))
    return q * (1.0 + spec.get("cubic", 0.0) * math.sqrt(2.0 * q))


def _candidates(a, first: int = 0):
    theta, step = a["theta"], a["step"]
    out = []
    for j in range(first, first + a["max_backtracks"]):
        f = a["shrink"] ** j
        out.append([t + f * s for t, s in zip(theta, step, strict=True)])
    return out


def _search(a, kl_ok=None, gain_ok=None, pick=min, first: int = 0, stay: bool = True):
    """The search with its tests and its choice replaceable: the verdict's model."""
    surrogate, kl = a["surrogate"]["surrogate"], a["kl"]["kl"]
    base = _surrogate(surrogate, a["theta"])
    kl_ok = kl_ok or (lambda value: value <= a["delta"])
    gain_ok = gain_ok or (lambda value: value > base)
    candidates = _candidates(a, first)
    passing = [j for j, c in enumerate(candidates)
               if kl_ok(_kl(kl, c)) and gain_ok(_surrogate(surrogate, c))]
    if not passing:
        return (list(a["theta"]) if stay else candidates[-1]), float(a["max_backtracks"]), False
    j = pick(passing)
    return candidates[j], float(j), True


def _expected(a):
    surrogate, kl = a["surrogate"]["surrogate"], a["kl"]["kl"]
    base = _surrogate(surrogate, a["theta"])
    candidates = _candidates(a)
    j = first_acceptable([_kl(kl, c) for c in candidates],
                         [_surrogate(surrogate, c) - base for c in candidates], a["delta"])
    if j is None:
        return list(a["theta"]), float(a["max_backtracks"]), False
    return candidates[j], float(j), True


MISTAKES = {
    "no_kl_test": lambda a: _search(a, kl_ok=lambda value: True),
    "no_gain_test": lambda a: _search(a, gain_ok=lambda value: True),
    "gain_vs_zero": lambda a: _search(a, gain_ok=lambda value: value > 0),
    "kl_strict": lambda a: _search(a, kl_ok=lambda value: value < a["delta"]),
    "last_acceptable": lambda a: _search(a, pick=max),
    "shrink_first": lambda a: _search(a, first=1),
    "moves_when_rejected": lambda a: _search(a, stay=False),
}


def _problem(theta0, g, h, f, cubic=0.0, c=0.0):
    return ({"surrogate": {"g": g, "H": h, "theta0": theta0, "c": c}},
            {"kl": {"F": f, "theta0": theta0, "cubic": cubic}})


def _inputs():
    eye = [[1.0, 0.0], [0.0, 1.0]]
    f2 = [[4.0, 0.0], [0.0, 0.5]]
    out = []

    def add(label, theta, step, surrogate, kl, delta=0.02, shrink=0.5, backtracks=10, jax=False):
        out.append((label, {"surrogate": surrogate, "kl": kl, "theta": theta, "step": step,
                            "delta": delta, "shrink": shrink, "max_backtracks": backtracks}, jax))

    # F = diag(4, 0.5) and g = (1, 1): the natural step sized to a quadratic KL of 0.9²·δ,
    # 0.9·√(2δ/gᵀF⁻¹g)·F⁻¹g = 0.9 × 0.1333 × (0.25, 2)
    natural = [0.03, 0.24]
    add("the full step passes both tests", [0.0, 0.0], natural,
        *_problem([0.0, 0.0], [1.0, 1.0], [[0.1, 0.0], [0.0, 0.1]], f2))
    add("the measured KL breaks δ: rejected on KL, then half the step", [0.3, -0.2], natural,
        *_problem([0.3, -0.2], [1.0, 1.0], [[0.1, 0.0], [0.0, 0.1]], f2, cubic=3.0))
    add("inside δ but the surrogate falls: rejected on the gain", [1.0, 1.0], [0.4, 0.4],
        *_problem([1.0, 1.0], [0.5, 0.5], [[6.0, 0.0], [0.0, 6.0]], eye), delta=0.5)
    add("the surrogate is 2.5 at θ: the full step lowers it to 2.45", [0.0, 0.0], [0.3, 0.1],
        *_problem([0.0, 0.0], [1.0, -0.5], [[6.0, 0.0], [0.0, 6.0]], eye, c=2.5), delta=0.1)
    add("the surrogate is −3 at θ and rises along the step", [0.0, 0.0], [0.2, 0.1],
        *_problem([0.0, 0.0], [1.0, 0.5], [[1.0, 0.0], [0.0, 1.0]], eye, c=-3.0), delta=0.1)
    add("a candidate's KL is exactly δ = 0.125 (allowed)", [0.0, 0.0], [1.0, 0.0],
        *_problem([0.0, 0.0], [1.0, 0.0], [[0.0, 0.0], [0.0, 0.0]], eye), delta=0.125)
    add("no candidate passes: θ stays", [0.5, 0.5], [1.0, -1.0],
        *_problem([0.5, 0.5], [-1.0, 1.0], [[0.1, 0.0], [0.0, 0.1]], eye), backtracks=4)
    add("c = 0.8, three coordinates", [0.1, 0.2, -0.3], [0.6, -0.4, 0.5],
        *_problem([0.1, 0.2, -0.3], [1.0, -0.5, 0.8], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
                                                        [0.0, 0.0, 1.0]],
                  [[2.0, 0.3, 0.0], [0.3, 1.0, 0.1], [0.0, 0.1, 1.5]], cubic=0.8),
        delta=0.05, shrink=0.8, backtracks=12)
    for i in range(RANDOM_CASES):
        g = rng("line-search", i)
        n = 3
        theta = [round(g.gauss(0, 1), 3) for _ in range(n)]
        f = _spd(g, n)
        grad = [g.gauss(0, 1) for _ in range(n)]
        scale = g.uniform(0.5, 3.0)
        add(f"random {i + 1}", theta, [scale * x for x in grad],
            *_problem(theta, grad, _spd(g, n), f, cubic=round(g.uniform(0, 2), 2),
                      c=round(g.gauss(0, 1), 2)),
            delta=round(g.uniform(0.01, 0.2), 3), shrink=0.5, backtracks=10, jax=i == 0)
    return out


def cases():
    return [make("line_search", label, args, _expected, MISTAKES, jax)
            for label, args, jax in _inputs()]
