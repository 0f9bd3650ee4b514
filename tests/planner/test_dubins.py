"""Dubins curves: every returned path lands on the goal pose and is the shortest word."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.primitives.dubins import all_paths, shortest_path

coord = st.floats(-3, 3)
angle = st.floats(-np.pi, np.pi)


@settings(max_examples=200, deadline=None)
@given(coord, coord, angle, coord, coord, angle, st.floats(0.05, 1.0))
def test_paths_end_on_the_goal_pose(x0, y0, t0, x1, y1, t1, radius):
    start, goal = np.array([x0, y0, t0]), np.array([x1, y1, t1])
    paths = all_paths(start, goal, radius)
    assert paths, "LSL and RSR always exist"
    for path in paths:
        end = path.pose_at(np.array([path.length]))[0]
        assert np.hypot(*(end[:2] - goal[:2])) < 1e-6
        assert abs((end[2] - t1 + np.pi) % (2 * np.pi) - np.pi) < 1e-6
        assert path.length >= np.hypot(x1 - x0, y1 - y0) - 1e-9
    best = shortest_path(start, goal, radius)
    assert best.length == min(p.length for p in paths)


def test_straight_ahead_is_a_straight_line():
    path = shortest_path(np.array([0.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0]), 0.3)
    assert abs(path.length - 2.0) < 1e-9


def test_polyline_sagitta_bounds_the_arc():
    path = shortest_path(np.array([0.0, 0.0, 0.0]), np.array([0.0, 1.0, np.pi]), 0.5)
    points, sagitta = path.polyline(0.003)
    assert sagitta <= 0.003 + 1e-12
    dense = path.pose_at(np.linspace(0, path.length, 2000))[:, :2]
    # every point of the true path lies within the sagitta of the chord polyline
    a, b = points[:-1], points[1:]
    d = b - a
    u = np.clip(((dense[:, None] - a) * d).sum(-1) / (d * d).sum(-1), 0, 1)
    dist = np.linalg.norm(a + u[..., None] * d - dense[:, None], axis=-1).min(axis=1)
    assert dist.max() <= sagitta + 1e-9


def _reference_vertices(start, word, radius, lengths, step):
    """The chord vertices the slow way: each one integrated from the start afresh."""
    from planner.primitives.dubins import _CURVATURE_SIGN
    curv = [_CURVATURE_SIGN[c] / radius for c in word]

    def step_pose(x, y, th, k, ds):
        if k == 0.0:
            return x + ds * math.cos(th), y + ds * math.sin(th), th
        th1 = th + k * ds
        return (x + (math.sin(th1) - math.sin(th)) / k, y - (math.cos(th1) - math.cos(th)) / k,
                th1)

    marks, s0 = [0.0], 0.0
    for k in range(3):
        pieces = 0 if not lengths[k] > 0 else \
            int(math.ceil(lengths[k] / step)) if curv[k] != 0.0 else 1
        marks += [s0 + lengths[k] * j / pieces for j in range(1, pieces + 1)]
        s0 += lengths[k]
    out = []
    for s in marks:
        x, y, th = start
        left = s
        for k in range(3):
            if left < lengths[k] or k == 2:
                x, y, th = step_pose(x, y, th, curv[k], min(left, lengths[k]) if k < 2 else left)
                break
            x, y, th = step_pose(x, y, th, curv[k], lengths[k])
            left -= lengths[k]
        out.append((x, y))
    return np.array(out)


@settings(max_examples=150, deadline=None)
@given(coord, coord, angle, coord, coord, angle, st.floats(0.1, 0.8))
def test_polyline_vertices_are_the_poses_integrated_from_the_start(x0, y0, t0, x1, y1, t1,
                                                                   radius):
    """Vertices computed from each segment's start pose are bit for bit the ones
    integrated from the path's start through every segment before them."""
    for path in all_paths(np.array([x0, y0, t0]), np.array([x1, y1, t1]), radius):
        points, _ = path.polyline(0.003)
        step = 2.0 * radius * math.acos(max(1.0 - 0.003 / radius, -1.0))
        np.testing.assert_array_equal(points, _reference_vertices(path.start, path.word, radius,
                                                                  path.lengths, step))


def test_mod2pi_is_the_floor_modulo():
    from planner.primitives.dubins import TWO_PI, mod2pi
    rng = np.random.default_rng(0)
    for a in [*rng.uniform(-20, 20, 3000), 0.0, -0.0, TWO_PI, -TWO_PI, -1e-300, 1e-300,
              np.nextafter(TWO_PI, 0), np.nextafter(-TWO_PI, 0)]:
        got, want = mod2pi(float(a)), float(a) % TWO_PI
        assert got == want and math.copysign(1, got) == math.copysign(1, want)
