"""Property tests: the inequalities the chapters state hold for every input."""

import math

from hypothesis import assume, given
from hypothesis import strategies as st

import calculators as calc

ratios = st.floats(0.01, 10.0)
advantages = st.floats(-10.0, 10.0)
epsilons = st.floats(0.01, 0.99)


@given(ratios, advantages, epsilons)
def test_clip_is_a_pessimistic_lower_bound(r, adv, eps):
    assert calc.clip(r, adv, eps).value() <= r * adv + 1e-12


@given(ratios, advantages, epsilons)
def test_clip_flat_exactly_where_the_lecture_says(r, adv, eps):
    assume(adv != 0 and abs(r - (1 + eps)) > 1e-9 and abs(r - (1 - eps)) > 1e-9)
    flat = calc.clip(r, adv, eps).value("flat")
    # A > 0: flat once r passes 1+ε; A < 0: flat once r drops below 1−ε; nowhere else.
    expected = (adv > 0 and r > 1 + eps) or (adv < 0 and r < 1 - eps)
    assert flat is expected


@st.composite
def distributions(draw, n=None):
    n = n or draw(st.integers(2, 6))
    weights = draw(st.lists(st.floats(0.01, 1.0), min_size=n, max_size=n))
    total = math.fsum(weights)
    return [w / total for w in weights]


@given(st.integers(2, 6).flatmap(lambda n: st.tuples(distributions(n), distributions(n))))
def test_kl_non_negative(pq):
    p, q = pq
    d = calc.kl(p, q, normalize=True)
    assert d.value() >= 0 and d.value("kl_qp") >= 0


@given(distributions())
def test_kl_of_a_distribution_with_itself_is_zero(p):
    assert calc.kl(p, p, normalize=True).value() == 0


@given(distributions())
def test_entropy_between_zero_and_log_n(p):
    d = calc.entropy(p, normalize=True)
    assert -1e-12 <= d.value() <= math.log(len(p)) + 1e-12
    assert 0 <= d.value("normalised") <= 1 + 1e-12


@given(st.lists(st.floats(-5, 5), min_size=3, max_size=3), st.floats(0.2, 5.0), st.floats(0.2, 5.0))
def test_hotter_softmax_never_has_lower_entropy(logits, t1, t2):
    lo, hi = sorted((t1, t2))
    cold = calc.entropy(logits=logits, temperature=lo).value()
    hot = calc.entropy(logits=logits, temperature=hi).value()
    assert hot >= cold - 1e-9
