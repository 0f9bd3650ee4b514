"""Swept-disc checks are exact: they agree with dense sampling and never cut a corner."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.collision import DiscWorld

BOXES = np.array([(1.5, 0.0, 2.0, 3.5), (3.0, 1.5, 3.5, 5.0), (3.9, 2.8, 4.3, 3.2)])
WORLD = DiscWorld((0.17, 4.83, 0.17, 4.83), BOXES, 0.17)
point = st.tuples(st.floats(0, 5), st.floats(0, 5))


def dense_free(p0, p1, n=4001):
    s = np.linspace(0, 1, n)[:, None]
    return bool(WORLD.points_free(p0 + s * (p1 - p0), margin=-1e-9).all())  # round-off


@settings(max_examples=500, deadline=None)
@given(point, point)
def test_segment_check_matches_dense_sampling(a, b):
    p0, p1 = np.array(a), np.array(b)
    exact = WORLD.polyline_free(np.stack([p0, p1]))
    assert exact == bool(WORLD.segments_free(p0[None], p1[None])[0])
    if exact:
        assert dense_free(p0, p1)  # exact free => every point is free
    elif WORLD.points_free(np.stack([p0, p1])).all():
        # blocked in between: a fine enough sampling must find the contact (tangent
        # grazes excepted, hence the tiny extra margin)
        s = np.linspace(0, 1, 20001)[:, None]
        pts = p0 + s * (p1 - p0)
        assert not WORLD.points_free(pts, margin=1e-6).all()


def test_corner_cut_is_caught_where_endpoints_are_free():
    # both ends are clear of the box (1.5..2.0, 0..3.5) inflated by 0.17, but the segment
    # passes 0.1 m from its corner (2.0, 3.5)
    p0, p1 = np.array([2.3, 3.4]), np.array([1.9, 3.8])
    assert WORLD.points_free(np.stack([p0, p1])).all()
    assert not WORLD.polyline_free(np.stack([p0, p1]))


def test_bounds_keep_the_disc_inside_the_room():
    assert not WORLD.polyline_free(np.array([[0.5, 0.5], [0.1, 0.5]]))
    assert WORLD.polyline_free(np.array([[0.5, 0.5], [0.5, 1.0]]))


def test_margin_inflates_the_disc():
    p = np.array([[1.5 - 0.17 - 0.01, 1.0]])
    assert WORLD.points_free(p)[0]
    assert not WORLD.points_free(p, margin=0.02)[0]


def test_batched_sweep_matches_the_scalar_check():
    rng = np.random.default_rng(4)
    p0, p1 = rng.uniform(0, 5, (600, 2)), rng.uniform(0, 5, (600, 2))
    batched = WORLD.segments_free(p0, p1)  # many pairs: the vectorised path
    scalar = [WORLD.polyline_free(np.stack([a, b])) for a, b in zip(p0, p1, strict=True)]
    assert batched.tolist() == scalar
    assert 0 < batched.sum() < len(batched)


def test_polyline_check_is_every_segment_checked_alone():
    """The whole-polyline sweep (one bounding-box test per box first) against checking
    each of its segments on its own."""
    rng = np.random.default_rng(8)
    verdicts = []
    for _ in range(400):
        start = rng.uniform(0.5, 4.5, 2)
        points = start + np.cumsum(rng.normal(0, 0.15, (rng.integers(2, 30), 2)), axis=0)
        alone = all(WORLD.polyline_free(points[i:i + 2]) for i in range(len(points) - 1))
        assert WORLD.polyline_free(points) == alone
        verdicts.append(alone)
    assert 0 < sum(verdicts) < len(verdicts)
