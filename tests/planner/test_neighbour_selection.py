"""The selection of a query's neighbours among the members its ball found."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.neighbour_selection import sort_positions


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
