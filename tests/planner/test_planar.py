"""The shared planar geometry: wrapping, yaw of rotations, 2-D frames."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.planar import to_local, to_world, wrap_angle, wrap_angles, yaw_of_matrix, yaw_of_quat

angles = st.floats(-50.0, 50.0, allow_nan=False)


@given(angles)
@settings(max_examples=200, deadline=None)
def test_wrap_lands_in_range_and_keeps_the_direction(a: float) -> None:
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)
    assert wrap_angles(np.array([a]))[0] == w


@given(angles, st.floats(-1.0, 1.0))
@settings(max_examples=100, deadline=None)
def test_yaw_is_the_heading_of_the_x_axis_even_when_rolled(yaw: float, roll: float) -> None:
    c, s = math.cos(yaw), math.sin(yaw)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    cr, sr = math.cos(roll), math.sin(roll)
    rx = np.array([[1.0, 0, 0], [0, cr, -sr], [0, sr, cr]])
    assert math.isclose(math.cos(yaw_of_matrix(rz @ rx) - yaw), 1.0, abs_tol=1e-9)
    assert math.isclose(math.cos(yaw_of_matrix((rz @ rx).reshape(-1)) - yaw), 1.0, abs_tol=1e-9)
    quat = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    assert math.isclose(math.cos(yaw_of_quat(quat) - yaw), 1.0, abs_tol=1e-9)


@given(angles, st.floats(-5, 5), st.floats(-5, 5), st.floats(-5, 5), st.floats(-5, 5))
@settings(max_examples=100, deadline=None)
def test_to_local_and_to_world_are_inverse(theta, px, py, x, y) -> None:
    pose = (px, py, theta)
    ahead, left = to_local(pose, x, y)
    assert np.allclose(to_world(pose, ahead, left), (x, y), atol=1e-9)
    assert math.isclose(math.hypot(ahead, left), math.hypot(x - px, y - py), abs_tol=1e-9)


def test_a_point_straight_ahead_is_ahead() -> None:
    assert np.allclose(to_local((1.0, 1.0, math.pi / 2), 1.0, 3.0), (2.0, 0.0))
