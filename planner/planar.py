"""Planar geometry every layer shares: angle wrapping, yaw from rotations, 2-D frames.

Pure numpy and math (the planner's layer), so the planner, the controllers, the models
and the run loop all use the same definitions.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_angle(angle: float) -> float:
    """`angle` wrapped to [-pi, pi)."""
    return (angle + math.pi) % TWO_PI - math.pi


def wrap_angles(angles: np.ndarray) -> np.ndarray:
    """Element-wise `wrap_angle` of an array."""
    return (angles + np.pi) % (2 * np.pi) - np.pi


def yaw_of_matrix(rotation: np.ndarray) -> float:
    """Heading of a rotation matrix (3x3, or flat row-major as MuJoCo's xmat): the angle
    of its x axis projected on the floor."""
    r = np.asarray(rotation).reshape(-1)
    return math.atan2(r[3], r[0])


def yaw_of_quat(quat: np.ndarray) -> float:
    """Heading of a unit quaternion (w, x, y, z), as `yaw_of_matrix` of its rotation."""
    w, x, y, z = (float(q) for q in quat)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def to_local(pose: tuple[float, float, float], x: float, y: float) -> tuple[float, float]:
    """The world point (x, y) in the frame of the planar `pose` (x, y, theta): ahead, left."""
    px, py, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    dx, dy = x - px, y - py
    return c * dx + s * dy, -s * dx + c * dy


def to_world(pose: tuple[float, float, float], ahead: float, left: float
             ) -> tuple[float, float]:
    """The point `ahead`, `left` of the planar `pose` (x, y, theta), in the world frame."""
    px, py, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    return px + c * ahead - s * left, py + s * ahead + c * left
