"""The training charts' series handling (tutor/render/charts.py)."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from tutor.render.charts import downsample


def test_episodes_that_end_on_one_step_are_one_point_at_their_mean():
    # a batched reacher rollout: its 64 episodes all end on the rollout's last step
    xs = [x for x in (3200, 6400, 9600) for _ in range(64)]
    ys = [-(x / 3200) - (i % 4) for x in (3200, 6400, 9600) for i in range(64)]
    assert downsample(xs, ys, 128) == ([3200, 6400, 9600], [-2.5, -3.5, -4.5])


@settings(max_examples=100, deadline=None)
@given(steps=st.lists(st.integers(0, 50), min_size=1, max_size=120),
       ys=st.lists(st.floats(-1e6, 1e6), min_size=120, max_size=120),
       buckets=st.integers(1, 130))
def test_fuzz_downsample_keeps_x_order_and_the_range_of_the_means(steps, ys, buckets):
    xs = sorted(steps)
    ys = ys[:len(xs)]
    out_x, out_y = downsample(xs, ys, buckets)
    assert len(out_x) == len(out_y) <= buckets
    assert out_x == sorted(out_x) and len(set(out_x)) == len(out_x)  # one point per x, in order
    assert all(min(ys) - 1e-6 <= y <= max(ys) + 1e-6 for y in out_y)
    assert all(math.isfinite(y) for y in out_y)
