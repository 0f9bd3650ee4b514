"""Wilson intervals: the textbook values, inside [0, 1], never a point at 0 or n."""

import pytest

from scenarios.stats import wilson_interval


@pytest.mark.parametrize(("k", "n", "lo", "hi"), [
    (5, 10, 0.2366, 0.7634),
    (0, 10, 0.0, 0.2775),
    (20, 20, 0.8389, 1.0),
    (19, 20, 0.7639, 0.9911),
])
def test_known_values(k, n, lo, hi):
    assert wilson_interval(k, n) == pytest.approx((lo, hi), abs=1e-4)


def test_interval_holds_the_rate_and_narrows_with_runs():
    widths = []
    for n in (5, 20, 80, 320):
        lo, hi = wilson_interval(n // 5, n)
        assert 0.0 <= lo < 0.2 < hi <= 1.0
        widths.append(hi - lo)
    assert widths == sorted(widths, reverse=True)


def test_mirror_symmetry():
    lo, hi = wilson_interval(3, 17)
    assert wilson_interval(14, 17) == pytest.approx((1 - hi, 1 - lo))


@pytest.mark.parametrize(("k", "n"), [(1, 0), (-1, 5), (6, 5)])
def test_bad_counts_are_refused(k, n):
    with pytest.raises(ValueError):
        wilson_interval(k, n)
