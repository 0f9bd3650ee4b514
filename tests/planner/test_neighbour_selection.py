"""The selection of a query's neighbours among the members its ball found."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.neighbour_selection import kth_smallest, sort_positions


@given(st.integers(0, 2**32 - 1), st.integers(1, 3000), st.sampled_from([2, 10**3, 10**5, 10**7]))
@settings(max_examples=60, deadline=None)
def test_positions_are_sorted_as_by_a_sort(seed, found, top):
    """A Near set's positions (distinct), few or many, dense or sparse among the
    members: by marks or by a radix sort of one or more passes, as np.sort orders them."""
    rng = np.random.default_rng(seed)
    pos = rng.choice(max(top, found), found, replace=False).astype(np.int64)
    want = np.sort(pos)
    beyond = rng.integers(0, 9, 5)
    buffer = np.r_[pos, beyond]  # (beyond `found`: untouched)
    sort_positions(buffer, found)
    np.testing.assert_array_equal(buffer[:found], want)
    np.testing.assert_array_equal(buffer[found:], beyond)


@given(st.integers(0, 2**32 - 1), st.integers(1, 3000),
       st.sampled_from(["spread", "ties", "zeros", "tiny"]))
@settings(max_examples=80, deadline=None)
def test_kth_smallest_is_a_sorts_kth(seed, found, kind):
    """Distances spread, heavily tied, all zero or far below 1: the k-th smallest is
    the sorted values' k-th, for any k, with the counts of those less and equal; the
    values are left as they were."""
    rng = np.random.default_rng(seed)
    values = {"spread": rng.random(found) * 3.0, "ties": rng.integers(0, 6, found) * 0.5,
              "zeros": np.zeros(found), "tiny": rng.random(found) * 1e-310}[kind]
    buffer = np.r_[values, rng.random(3) + 9.0]  # (beyond `found`: ignored)
    k = int(rng.integers(0, found))
    kth = np.sort(values)[k]
    assert kth_smallest(buffer, found, k) == (kth, (values < kth).sum(), (values == kth).sum())
    np.testing.assert_array_equal(buffer[:found], values)
