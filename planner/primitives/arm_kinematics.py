"""Kinematics of a yaw + three-pitch arm (OWI-535-like), for reach checks.

The convention is the one stated in models/mobile_manipulator_params.py; the planner
receives the numbers as an ArmModel so it never imports the robot models. The inverse is
compiled (numba, cached on disk): every manipulation edge checked and every entry placed
asks whether the arm reaches the object.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class ArmModel:
    mount_xy: tuple[float, float]
    shoulder_height: float
    upper_arm: float
    forearm: float
    hand: float
    joint_limits: tuple[tuple[float, float], ...]

    def forward(self, q: np.ndarray) -> np.ndarray:
        """Grip point in the base frame (x forward, y left, z up from the floor)."""
        yaw, q1, q2, q3 = np.asarray(q, dtype=float)
        a1, a2, a3 = q1, q1 + q2, q1 + q2 + q3
        r = self.upper_arm * np.cos(a1) + self.forearm * np.cos(a2) + self.hand * np.cos(a3)
        z = self.upper_arm * np.sin(a1) + self.forearm * np.sin(a2) + self.hand * np.sin(a3)
        return np.array([self.mount_xy[0] + r * np.cos(yaw), self.mount_xy[1] + r * np.sin(yaw),
                         self.shoulder_height + z])

    def inverse(self, target: np.ndarray, pitch: float = 0.0) -> np.ndarray | None:
        """Joint angles that put the grip point at `target` (base frame) with the given
        gripper pitch, elbow up; None when out of reach or outside the joint limits."""
        q = self.inverse_many(np.asarray(target, dtype=float)[None, :], pitch)[0]
        return None if np.isnan(q).any() else q

    def inverse_many(self, targets: np.ndarray, pitch: float = 0.0) -> np.ndarray:
        """Vectorised inverse: (N, 3) targets -> (N, 4) joints, NaN rows where unreachable."""
        return arm_inverse(_targets(targets), pitch, *self.compiled)

    def reachable(self, targets: np.ndarray, pitch: float = 0.0) -> np.ndarray:
        """Whether `inverse` finds joints for each of the (N, 3) targets."""
        return arm_reachable(_targets(targets), pitch, *self.compiled)

    @functools.cached_property
    def compiled(self) -> tuple[np.ndarray, np.ndarray]:
        """The model as the compiled kinematics take it: the lengths (mount x, mount y,
        shoulder height, upper arm, forearm, hand) and the joint limits (4, 2)."""
        lengths = (*self.mount_xy, self.shoulder_height, self.upper_arm, self.forearm,
                   self.hand)
        return (np.array(lengths, dtype=float),
                np.ascontiguousarray(self.joint_limits, dtype=float))

    @functools.lru_cache(maxsize=64)  # noqa: B019 (few, immutable models; asked per check)
    def horizontal_reach(self, height: float, pitch: float = 0.0) -> float:
        """Largest distance from the yaw axis at which a point at `height` is reachable."""
        z = height - self.shoulder_height - self.hand * np.sin(pitch)
        span = self.upper_arm + self.forearm
        if abs(z) >= span:
            return 0.0
        return float(np.sqrt(span * span - z * z) + self.hand * np.cos(pitch))


def _targets(targets: np.ndarray) -> np.ndarray:
    """Targets (N, 3) as the compiled kinematics take them, from (3,) or (N, 3)."""
    return np.ascontiguousarray(np.atleast_2d(targets), dtype=float)


@njit(cache=True)
def _solve(x: float, y: float, z: float, pitch: float, lengths: np.ndarray,
           limits: np.ndarray) -> tuple[tuple[float, float, float, float], bool]:
    """Joints (yaw, q1, q2, q3) putting the grip point at (x, y, z) in the base frame
    with gripper pitch `pitch`, elbow up, and whether they exist within the limits: the
    yaw points the arm's plane at the target, then a two-link solution for the wrist
    (the grip point pulled back along the hand) and the hand pitch gives q3."""
    mount_x, mount_y, shoulder, l1, l2, hand = (lengths[0], lengths[1], lengths[2],
                                                lengths[3], lengths[4], lengths[5])
    dx, dy = x - mount_x, y - mount_y
    yaw = math.atan2(dy, dx)
    r = math.hypot(dx, dy) - hand * math.cos(pitch)
    h = z - shoulder - hand * math.sin(pitch)
    c2 = (r * r + h * h - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    ok = abs(c2) <= 1.0  # False for NaN
    q2 = -math.acos(min(max(c2, -1.0), 1.0))  # elbow up: the forearm folds down
    q1 = math.atan2(h, r) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    q3 = (pitch - q1 - q2 + math.pi) % (2 * math.pi) - math.pi
    q = (yaw, q1, q2, q3)
    for j in range(4):
        ok = ok and limits[j, 0] <= q[j] <= limits[j, 1]
    return q, ok


@njit("float64[:, ::1](float64[:, ::1], float64, float64[::1], float64[:, ::1])", cache=True)
def arm_inverse(targets: np.ndarray, pitch: float, lengths: np.ndarray,
                limits: np.ndarray) -> np.ndarray:
    """`_solve` for targets (N, 3): joints (N, 4), NaN rows where there are none."""
    out = np.empty((targets.shape[0], 4))
    for k in range(targets.shape[0]):
        q, ok = _solve(targets[k, 0], targets[k, 1], targets[k, 2], pitch, lengths, limits)
        for j in range(4):
            out[k, j] = q[j] if ok else np.nan
    return out


@njit("boolean[::1](float64[:, ::1], float64, float64[::1], float64[:, ::1])", cache=True)
def arm_reachable(targets: np.ndarray, pitch: float, lengths: np.ndarray,
                  limits: np.ndarray) -> np.ndarray:
    """`_solve` for targets (N, 3): whether each has joints."""
    out = np.empty(targets.shape[0], dtype=np.bool_)
    for k in range(targets.shape[0]):
        out[k] = _solve(targets[k, 0], targets[k, 1], targets[k, 2], pitch, lengths,
                        limits)[1]
    return out
