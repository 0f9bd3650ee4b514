"""Both 7-DoF arms of a humanoid as one reach model for the manipulation primitive:
the arm on the object's side reaches, looked up on grids solved once at the object's
height (the redundancy is used by the IK's posture task)."""

from __future__ import annotations

import numpy as np

from planner.primitives.serial_arm import ReachGrid, SerialArm


class HumanoidArms:
    def __init__(self, left: SerialArm, right: SerialArm, height: float,
                 stow: tuple[np.ndarray, np.ndarray], step: float = 0.02):
        self.arms = {"left": left, "right": right}
        self.height = height
        self.stow = {"left": np.asarray(stow[0], float), "right": np.asarray(stow[1], float)}
        self.grids = {"left": ReachGrid(left, height, (-0.3, 0.7), (-0.3, 0.9), step),
                      "right": ReachGrid(right, height, (-0.3, 0.7), (-0.9, 0.3), step)}
        reach = 0.0
        for grid in self.grids.values():
            gx, gy = np.meshgrid(grid.xs, grid.ys, indexing="ij")
            if grid.ok.any():
                reach = max(reach, float(np.hypot(gx, gy)[grid.ok].max()))
        self._reach = reach
        self.mount_xy = (0.0, 0.0)  # distances are measured from the pelvis axis

    def horizontal_reach(self, height: float, pitch: float = 0.0) -> float:
        if abs(height - self.height) > 1e-9:
            raise ValueError(f"reach grids were solved at {self.height} m, not {height} m")
        return self._reach

    def reachable(self, targets: np.ndarray, pitch: float = 0.0) -> np.ndarray:
        """Per target (N, 3) in the base frame: the arm on its side reaches it."""
        t = np.atleast_2d(np.asarray(targets, dtype=float))
        left = t[:, 1] >= 0
        if left.all():
            return self.grids["left"].reachable(t)
        if not left.any():
            return self.grids["right"].reachable(t)
        return np.where(left, self.grids["left"].reachable(t), self.grids["right"].reachable(t))

    @staticmethod
    def side(target: np.ndarray) -> str:
        return "left" if target[1] >= 0 else "right"
