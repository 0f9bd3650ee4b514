"""Kinematics of a yaw + three-pitch arm (OWI-535-like) in numpy, for reach checks.

The convention is the one stated in models/mobile_manipulator_params.py; the planner
receives the numbers as an ArmModel so it never imports the robot models.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from planner.planar import wrap_angles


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
        t = np.atleast_2d(targets)
        dx, dy = t[:, 0] - self.mount_xy[0], t[:, 1] - self.mount_xy[1]
        yaw = np.arctan2(dy, dx)
        r = np.hypot(dx, dy) - self.hand * np.cos(pitch)
        z = t[:, 2] - self.shoulder_height - self.hand * np.sin(pitch)
        l1, l2 = self.upper_arm, self.forearm
        c2 = (r * r + z * z - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        ok = np.abs(c2) <= 1.0
        q2 = -np.arccos(np.clip(c2, -1.0, 1.0))  # elbow up: the forearm folds down
        q1 = np.arctan2(z, r) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
        q3 = pitch - q1 - q2
        q = np.stack([yaw, q1, q2, wrap_angles(q3)], axis=1)
        lo, hi = self._limits
        ok &= np.all((q >= lo) & (q <= hi), axis=1)
        q[~ok] = np.nan
        return q

    @functools.cached_property
    def _limits(self) -> tuple[np.ndarray, np.ndarray]:
        """The joint limits as arrays: lower (4,), upper (4,)."""
        return (np.array([lim[0] for lim in self.joint_limits]),
                np.array([lim[1] for lim in self.joint_limits]))

    def reachable(self, targets: np.ndarray, pitch: float = 0.0) -> np.ndarray:
        return ~np.isnan(self.inverse_many(targets, pitch)).any(axis=1)

    @functools.lru_cache(maxsize=64)  # noqa: B019 (few, immutable models; asked per check)
    def horizontal_reach(self, height: float, pitch: float = 0.0) -> float:
        """Largest distance from the yaw axis at which a point at `height` is reachable."""
        z = height - self.shoulder_height - self.hand * np.sin(pitch)
        span = self.upper_arm + self.forearm
        if abs(z) >= span:
            return 0.0
        return float(np.sqrt(span * span - z * z) + self.hand * np.cos(pitch))
