"""placo's G1 brought to its initial walking pose, with the solver that will walk it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import placo

from controllers.walking.planar import flat, frame
from controllers.walking.upper_body import UpperBody
from models.g1_params import G1WalkParams

SIDES = ("left", "right")


@dataclass
class Standing:
    """The kinematics solver, its walk tasks and upper-body tasks, and where the soles
    sit under the pelvis (`body_to_foot[side]`: sole centre in the pelvis' floor frame)."""

    solver: placo.KinematicsSolver
    tasks: placo.WalkTasks
    upper_body: UpperBody
    body_to_foot: dict[str, np.ndarray]


def stand(robot: placo.HumanoidRobot, params: G1WalkParams, joint_names: list[str],
          x: float, y: float, theta: float) -> Standing:
    """Solve placo's robot into its walking pose with the pelvis at (x, y, theta).

    The pose is solved twice: once to learn where the pelvis sits over the feet, once
    with the feet moved so that the pelvis lands exactly on the requested pose. The
    knees are bent first, or they lock at their limit. The upper body is then held
    rigidly for walking.
    """
    p = params
    hip, knee, ankle = p.crouch
    offset = np.zeros(2)
    for _ in range(2):
        robot.reset()
        for side in SIDES:
            robot.set_joint(f"{side}_hip_pitch_joint", hip)
            robot.set_joint(f"{side}_knee_joint", knee)
            robot.set_joint(f"{side}_ankle_pitch_joint", ankle)
        robot.update_kinematics()
        solver = placo.KinematicsSolver(robot)
        solver.enable_velocity_limits(True)
        solver.dt = p.control_dt
        tasks = placo.WalkTasks()
        tasks.initialize_tasks(solver, robot)
        upper_body = UpperBody(solver, robot, joint_names)
        T_body = frame(x, y, theta) @ frame(-offset[0], -offset[1], 0.0)
        T_left = T_body @ frame(0.0, p.feet_spacing / 2, 0.0)
        tasks.reach_initial_pose(T_left, p.feet_spacing, p.com_height, p.trunk_pitch)
        robot.update_kinematics()
        T_pelvis = robot.get_T_world_frame("trunk")
        rel = np.linalg.inv(T_body) @ T_pelvis
        offset = offset + rel[:2, 3]
    upper_body.hold()
    T_pf = flat(robot.get_T_world_frame("trunk"))
    body_to_foot = {
        s: (np.linalg.inv(T_pf) @ flat(robot.get_T_world_frame(f"{s}_foot")))[:3, 3]
        for s in SIDES}
    return Standing(solver, tasks, upper_body, body_to_foot)
