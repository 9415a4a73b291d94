"""Cases of the `ratio-kl` lab: chapter 3's ratios and KL, equal policies, tiny probabilities, an
action one policy never takes, a batch of states, random policies. Expected values are
``calculators.ratio`` (from log-probabilities) and ``calculators.categorical_kl_logp``.
"""

from __future__ import annotations

import math

import calculators as calc
from calculators.information import log_softmax
from tutor.labs.checks import RANDOM_CASES, each, make, rng, rows


def _ratio(a):
    return each(lambda new, old: calc.ratio(logp_new=new, logp_old=old).value("ratio"),
                a["logp_new"], a["logp_old"])


def _kl(a):
    return rows(calc.categorical_kl_logp, a["logp"], a["logq"])


def _r(f):
    return lambda a: each(f, a["logp_new"], a["logp_old"])


def _k(f):
    return lambda a: rows(lambda lp, lq: math.fsum(f(x, y) for x, y in zip(lp, lq, strict=True)),
                          a["logp"], a["logq"])


RATIO_MISTAKES = {
    "inverted": _r(lambda new, old: math.exp(old - new)),
    "log_ratio_only": _r(lambda new, old: new - old),
    "divided_logs": _r(lambda new, old: new / old),
}
KL_MISTAKES = {
    "wrong_direction": lambda a: rows(lambda lp, lq: calc.categorical_kl_logp(lq, lp),
                                      a["logp"], a["logq"]),
    "bits": lambda a: each(lambda k: k / math.log(2), _kl(a)),
    "unweighted": _k(lambda x, y: x - y),
    "sign": _k(lambda x, y: math.exp(x) * (y - x)),
    "forgot_exp": _k(lambda x, y: x * (x - y)),
}


def _ratio_inputs():
    ln = math.log
    out = [
        ("chapter 3: 0.9 over 0.5, and 0.99 over 0.05",
         {"logp_new": [ln(0.9), ln(0.99)], "logp_old": [ln(0.5), ln(0.05)]}, False),
        ("equal policies: r = 1", {"logp_new": [ln(0.3), -2.0], "logp_old": [ln(0.3), -2.0]}, False),
        ("tiny probabilities, e^−800 over e^−801", {"logp_new": [-800.0, -700.5],
                                                    "logp_old": [-801.0, -700.0]}, False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("ratio", i)
        old = [math.log(g.uniform(0.05, 1.0)) for _ in range(6)]
        out.append((f"random {i + 1}", {"logp_new": [x + g.gauss(0, 0.3) for x in old],
                                        "logp_old": old}, i == 0))
    return out


def _logs(*ps):
    return [math.log(p) if p > 0 else -math.inf for p in ps]


def _kl_inputs():
    out = [
        ("chapter 3: p = (0.5, 0.5), q = (0.9, 0.1)", {"logp": _logs(0.5, 0.5),
                                                       "logq": _logs(0.9, 0.1)}, False),
        ("the same policy twice: KL = 0", {"logp": _logs(0.2, 0.3, 0.5),
                                           "logq": _logs(0.2, 0.3, 0.5)}, False),
        ("a tiny probability, p2 = e^−800", {"logp": [0.0, -800.0], "logq": _logs(0.5, 0.5)}, False),
        ("p never takes action 2 (ln p2 = −∞)", {"logp": _logs(1.0, 0.0, 0.0),
                                                 "logq": _logs(0.5, 0.25, 0.25)}, False),
        ("a batch of three states", {"logp": [_logs(0.5, 0.5), _logs(0.9, 0.1), _logs(0.3, 0.7)],
                                     "logq": [_logs(0.9, 0.1), _logs(0.5, 0.5), _logs(0.3, 0.7)]},
         False),
    ]
    for i in range(RANDOM_CASES):
        g = rng("kl", i)
        out.append((f"random {i + 1}", {
            "logp": [log_softmax([g.gauss(0, 1.5) for _ in range(4)]) for _ in range(3)],
            "logq": [log_softmax([g.gauss(0, 1.5) for _ in range(4)]) for _ in range(3)]}, i == 0))
    return out


def cases():
    return ([make("ratio", label, args, _ratio, RATIO_MISTAKES, jax)
             for label, args, jax in _ratio_inputs()]
            + [make("categorical_kl", label, args, _kl, KL_MISTAKES, jax)
               for label, args, jax in _kl_inputs()])
