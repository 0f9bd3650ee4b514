"""Hand-built mobile-manipulator cases: a table beside a straight path, and a timed plan.

Tests and the speed benchmark need a grasp-while-driving episode whose geometry is known
without running the planner: the base drives along y = path_y at constant speed, the
object stands on a table beside the path, and tau ramps 0 -> 1 at the full rate
(1 / ManipulationParams.duration) timed so that [engage_tau, 1] is centred on the object.
"""

from __future__ import annotations

import numpy as np

from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from models.scene import Box, Goal, ObjectSpec, Scenario, Start, Workspace
from planner.plan import Plan

TABLE = Box((1.1, 0.30), (1.3, 0.50), 0.30)
OBJECT_SIZE = (0.04, 0.04, 0.06)


def table_scenario(object_xy: tuple[float, float] = (1.2, 0.38), path_y: float = 0.08,
                   goal_x: float = 2.0, extra_obstacles: tuple[Box, ...] = (),
                   manipulate: bool = True,
                   object_size: tuple[float, float, float] = OBJECT_SIZE,
                   object_mass: float = 0.05) -> Scenario:
    """Start at (0, path_y) facing +x, goal (goal_x, path_y); the object on TABLE."""
    obj = ObjectSpec((object_xy[0], object_xy[1], TABLE.height + object_size[2] / 2),
                     object_size, object_mass)
    return Scenario(
        name="mm_hand_table", robot="mobile_manipulator",
        workspace=Workspace((-0.5, 3.0), (-1.0, 1.5)), start=Start(0.0, path_y, 0.0),
        goal=Goal(goal_x, path_y, tau=1.0 if manipulate else 0.0, tolerance=0.10),
        object=obj if manipulate else None, obstacles=(TABLE, *extra_obstacles))


def straight_grasp_plan(object_x: float = 1.2, path_y: float = 0.08, goal_x: float = 2.0,
                        speed: float = 0.08, manipulate: bool = True, dt: float = 0.02,
                        params: MobileManipulatorParams = MOBILE_MANIPULATOR) -> Plan:
    """Drive from (0, path_y) to (goal_x, path_y) on a trapezoid; grasp while passing."""
    accel = params.base.max_accel
    t_acc = speed / accel
    total = 2 * t_acc + (goal_x - speed * t_acc) / speed
    t = np.arange(0.0, total + dt / 2, dt)
    v = np.clip(np.minimum.reduce([accel * t, np.full_like(t, speed), accel * (total - t)]),
                0.0, None)
    x = np.concatenate([[0.0], np.cumsum((v[1:] + v[:-1]) / 2 * dt)])
    x *= goal_x / x[-1]
    tau = np.zeros_like(t)
    if manipulate:
        m = params.manipulation
        # the middle of [engage_tau, 1] passes the object (the arm's yaw axis is mount_xy ahead)
        mid = (m.engage_tau + 1.0) / 2 * m.duration
        t_mid = float(np.interp(object_x - params.arm.mount_xy[0], x, t))
        tau = np.clip((t - (t_mid - mid)) / m.duration, 0.0, 1.0)
    primitive = ["manipulation" if 0.0 < s < 1.0 else "locomotion" for s in tau]
    return Plan(t=t, x=x, y=np.full_like(t, path_y), theta=np.zeros_like(t), v=v, tau=tau,
                primitive=primitive)
