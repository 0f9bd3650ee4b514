"""The waist and arms while the legs walk: held rigidly, or freed for a hand task.

Walking, the waist and both arms are masked at their posture: masked DoFs leave the
kinematics QP, so the walk's tasks solve on the legs alone. An arm a hand target
addresses is unmasked and driven by a soft position task on its hand frame, with a weak
posture task that only resolves the 7-DoF arm's redundancy (elbow down, wrist straight).
"""

from __future__ import annotations

import numpy as np
import placo

from models.g1_arm import ARM_POSTURE

GROUPS = ("waist", "left", "right")
REACH_POSTURE_WEIGHT = 1e-3   # a reaching arm's posture task, against 1.0 for its hand task


class UpperBody:
    """Posture and hand tasks of one kinematics solver, per group (waist, left, right arm).

    Built with the solver, the groups start in the QP under soft posture tasks (the
    initial pose is reached with them); `hold` then masks them for walking.
    """

    def __init__(self, solver: placo.KinematicsSolver, robot: placo.HumanoidRobot,
                 joint_names: list[str]):
        self.solver, self.robot = solver, robot
        posture = {n: robot.get_joint(n) for n in joint_names
                   if "hip" not in n and "knee" not in n and "ankle" not in n}
        # arms hanging slightly forward and out, clear of the hips while walking: the
        # posture defined once in models/g1_arm.py, which the planner's arm model stows to
        posture.update(ARM_POSTURE)
        self.posture_targets: dict[str, dict[str, float]] = {
            group: {n: q for n, q in posture.items() if n.startswith(group)}
            for group in GROUPS}
        self.posture_tasks = {g: self._add_posture(g) for g in self.posture_targets}
        self.hand_tasks: dict[str, placo.PositionTask] = {}
        self._hand_weights: dict[str, float] = {}
        self._masked: set[str] = set()

    def hold(self) -> None:
        """Walking mode: every group held rigidly at its posture, out of the QP.

        Only after placo's reach_initial_pose, which moves masked joints in placo 0.10.
        """
        for group in list(self.posture_tasks):
            self.solver.remove_task(self.posture_tasks.pop(group))
        for group, targets in self.posture_targets.items():
            for name, q in targets.items():
                self.robot.set_joint(name, q)
                self.solver.mask_dof(name)
            self._masked.add(group)
        self.robot.update_kinematics()

    def set_hand_target(self, side: str, target: np.ndarray, weight: float = 1.0) -> None:
        """Bring `side`'s hand to `target` (placo's world), freeing that arm if held."""
        task = self.hand_tasks.get(side)
        if task is None:
            if side in self._masked:
                for name in self.posture_targets[side]:
                    self.solver.unmask_dof(name)
                self._masked.discard(side)
            posture = self.posture_tasks.pop(side, None)
            if posture is not None:
                self.solver.remove_task(posture)
            self.posture_tasks[side] = self._add_posture(side, REACH_POSTURE_WEIGHT)
            task = self.solver.add_position_task(f"{side}_hand", target)
            task.configure(f"{side}_hand", "soft", weight)
            self.hand_tasks[side] = task
            self._hand_weights[side] = weight
        elif self._hand_weights.get(side) != weight:
            task.configure(f"{side}_hand", "soft", weight)
            self._hand_weights[side] = weight
        task.target_world = target

    def clear_hand_target(self, side: str) -> None:
        """Drop the hand task and give the arm back to its posture (a soft task: the arm
        stays in the QP, it has to travel back)."""
        task = self.hand_tasks.pop(side, None)
        if task is not None:
            self.solver.remove_task(task)
            self.solver.remove_task(self.posture_tasks.pop(side))
            self.posture_tasks[side] = self._add_posture(side)

    def _add_posture(self, group: str, weight: float = 1.0) -> placo.JointsTask:
        """A soft joint task holding one group at its posture."""
        task = self.solver.add_joints_task()
        task.set_joints(self.posture_targets[group])
        task.configure(f"posture_{group}", "soft", weight)
        return task
