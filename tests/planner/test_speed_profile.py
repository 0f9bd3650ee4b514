"""Time-optimal speed profiles: limits hold, boundary speeds hold, time is exact."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.primitives.speed_profile import time_optimal

lengths = st.lists(st.floats(0.0, 1.5), min_size=1, max_size=3)


@settings(max_examples=200, deadline=None)
@given(lengths, st.floats(0.05, 0.5), st.floats(0.0, 1.0), st.floats(0.0, 1.0),
       st.floats(0.1, 1.0))
def test_profile_respects_limits_and_integrates_to_its_length(segs, vmax, f0, f1, accel):
    limits = [vmax * (0.4 + 0.6 * (i % 2)) for i in range(len(segs))]
    v0, v1 = f0 * limits[0], f1 * limits[-1]
    prof = time_optimal(segs, limits, v0, v1, accel)
    if prof is None:
        return
    t = np.linspace(0, prof.duration, 4001)
    s, v = prof.at_time(t)
    assert abs(s[-1] - sum(segs)) < 1e-6
    assert abs(v[0] - v0) < 1e-9 and abs(prof.end_speed - v1) < 1e-6
    bounds = np.cumsum(segs)
    seg = np.minimum(np.searchsorted(bounds, s, side="right"), len(segs) - 1)
    assert np.all(v <= np.array(limits)[seg] + 1e-6)
    dt = t[1] - t[0]
    assert np.all(np.abs(np.diff(v)) <= accel * dt * (1 + 1e-4) + 1e-9)
    # the distance is the integral of the speed
    assert abs(np.trapezoid(v, t) - sum(segs)) < 1e-3 * max(1.0, sum(segs))


def test_cannot_brake_in_time():
    assert time_optimal([0.05], [0.3], 0.3, 0.0, 0.4) is None


def test_cannot_accelerate_in_time():
    assert time_optimal([0.05], [0.3], 0.0, 0.3, 0.4) is None


def test_too_fast_for_the_first_segment():
    assert time_optimal([1.0, 1.0], [0.1, 0.3], 0.2, 0.0, 0.4) is None


def test_trapezoid_duration():
    prof = time_optimal([2.0], [0.5], 0.0, 0.0, 0.5)
    # 1 s up over 0.25 m, 1.5 m cruise at 0.5 m/s (3 s), 1 s down over 0.25 m
    assert abs(prof.duration - (1.0 + 3.0 + 1.0)) < 1e-9


def test_rest_to_rest_duration_is_exact_even_when_the_length_is_off_by_an_ulp():
    """A stop ends at the known speed 0, not at sqrt(v^2 - 2 a ds) of a rounded length
    (1e-17 under that root used to shorten the braking phase by 7 ns)."""
    for length in (0.125, 0.12500000000000003, 0.7):
        prof = time_optimal([0.0, length, 0.0], [0.12, 0.3, 0.12], 0.0, 0.0, 0.4)
        peak = min(np.sqrt(0.4 * length), 0.3)
        exact = 2 * peak / 0.4 + max(length - peak**2 / 0.4, 0.0) / peak
        assert abs(prof.duration - exact) < 1e-12


def test_least_run_time_is_the_closed_form_bit_for_bit():
    """The compiled bound (informed search's and the locomotion choice's) against the
    closed form in numpy: accelerate, cruise, brake, over no less than the speed change
    needs."""
    from planner.primitives.speed_profile import least_run_time

    rng = np.random.default_rng(0)
    length = np.r_[rng.uniform(0, 3, 5000), np.zeros(50)]
    v0 = np.r_[rng.uniform(0, 0.4, 5000), np.full(50, 0.3)]
    v1 = np.r_[rng.uniform(0, 0.4, 5000), np.zeros(50)]
    for top, accel in ((0.3, 0.4), (0.7, 0.5)):
        floor = np.maximum(length, np.abs(v1 * v1 - v0 * v0) / (2 * accel))
        peak = np.sqrt((v0 * v0 + v1 * v1) / 2 + accel * floor)
        want = np.where(peak <= top, (2 * peak - v0 - v1) / accel,
                        floor / top + ((top - v0) ** 2 + (top - v1) ** 2) / (2 * accel * top))
        got = [least_run_time(*row, top, accel) for row in zip(length, v0, v1, strict=True)]
        np.testing.assert_array_equal(got, want)
        assert np.any(peak <= top) and np.any(peak > top)
