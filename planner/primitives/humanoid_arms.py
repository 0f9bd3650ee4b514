"""Both 7-DoF arms of a humanoid as one reach model for the manipulation primitive:
the arm on the object's side reaches, looked up on grids solved once at the height its
grip point must reach (the redundancy is used by the IK's posture task).

That height is the object's (`height`, what the manipulation asks about) unless a hand
that takes the object from above gives its own `grip_height`: its grip point stops at
the object's top plus the hand's depth, well above the object's centre, and a shoulder
above the object reaches farther out at that height."""

from __future__ import annotations

import copy

import numpy as np

from planner.primitives.serial_arm import ReachGrid, SerialArm, sided_reachable


class HumanoidArms:
    def __init__(self, left: SerialArm, right: SerialArm, height: float,
                 stow: tuple[np.ndarray, np.ndarray], step: float = 0.02,
                 grip_height: float | None = None):
        self.arms = {"left": left, "right": right}
        self.height = height
        self.grip_height = height if grip_height is None else grip_height
        self.stow = {"left": np.asarray(stow[0], float), "right": np.asarray(stow[1], float)}
        z = self.grip_height
        self.grids = {"left": ReachGrid(left, z, (-0.3, 0.7), (-0.3, 0.9), step),
                      "right": ReachGrid(right, z, (-0.3, 0.7), (-0.9, 0.3), step)}
        reach = 0.0
        for grid in self.grids.values():
            gx, gy = np.meshgrid(grid.xs, grid.ys, indexing="ij")
            if grid.ok.any():
                reach = max(reach, float(np.hypot(gx, gy)[grid.ok].max()))
        self._reach = reach
        self.mount_xy = (0.0, 0.0)  # distances are measured from the pelvis axis

    def for_object_at(self, height: float) -> HumanoidArms:
        """These arms and their grids for an object at `height` (a measured object a
        fraction of a millimetre off the one the grids were solved for: solving them
        again would cost a replan seconds)."""
        other = copy.copy(self)
        other.height = height
        return other

    def horizontal_reach(self, height: float, pitch: float = 0.0) -> float:
        if abs(height - self.height) > 1e-9:
            raise ValueError(f"reach grids were solved at {self.height} m, not {height} m")
        return self._reach

    def reachable(self, targets: np.ndarray, pitch: float = 0.0) -> np.ndarray:
        """Per target (N, 3) in the base frame: the arm on its side reaches it."""
        return sided_reachable(np.atleast_2d(np.asarray(targets, dtype=float)),
                               *self.grids["left"].cells, *self.grids["right"].cells)

    @staticmethod
    def side(target: np.ndarray) -> str:
        return "left" if target[1] >= 0 else "right"
