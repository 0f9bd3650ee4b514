"""Poses on the floor: x, y and yaw, as 4x4 homogeneous matrices or as float triples.

The walker keeps placo's and MuJoCo's poses as 4x4 matrices where it composes frames, and
as (x, y, yaw) triples inside a control tick, where only planar quantities are needed.
"""

from __future__ import annotations

import math

import numpy as np

from planner.planar import wrap_angle as wrap  # the house's one definition

__all__ = ["Planar", "flat", "frame", "mean_planar", "planar", "to_local", "wrap", "yaw_of"]

Planar = tuple[float, float, float]


def frame(x: float, y: float, yaw: float) -> np.ndarray:
    """The 4x4 pose at (x, y) on the floor, turned by yaw about z."""
    T = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = x, y
    return T


def yaw_of(T: np.ndarray) -> float:
    """The heading of a 4x4 pose: the angle of its x axis in the floor plane."""
    return math.atan2(T[1, 0], T[0, 0])


def flat(T: np.ndarray) -> np.ndarray:
    """A 4x4 pose brought down to the floor: its xy and yaw, no height, roll or pitch."""
    return frame(T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0]))


def planar(T: np.ndarray) -> Planar:
    """(x, y, yaw) of a 4x4 pose on the floor."""
    return float(T[0, 3]), float(T[1, 3]), math.atan2(T[1, 0], T[0, 0])


def mean_planar(a: Planar, b: Planar) -> Planar:
    """The pose halfway between a and b (yaw along the shorter way round)."""
    return (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), a[2] + 0.5 * wrap(b[2] - a[2]))


def to_local(pose: Planar, dx: float, dy: float) -> tuple[float, float]:
    """A world-frame vector (dx, dy) in the axes of planar `pose`."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return c * dx + s * dy, -s * dx + c * dy
