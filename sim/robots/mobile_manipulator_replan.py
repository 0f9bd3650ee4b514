"""The mobile manipulator's side of online replanning (sim/replanning.py): its measured
state, the object held or not, a grasp started over, and a plan switch."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from controllers.mobile_manipulator import MobileManipulatorController
from models.mobile_manipulator import BASE_BODY
from models.mobile_manipulator_params import MOBILE_MANIPULATOR
from models.scene import Scenario
from models.world import OBJECT_BODY
from planner.plan import Plan
from sim.contacts import contacts_between
from sim.metrics import object_held
from sim.replanning import PlanFunction, Replanner, ReplanSettings

CLEARANCE = 0.03  # m around the footprint when checking the rest of a plan (the planner's)
STOP_SPEED = 0.02  # m/s of the base: braked enough to plan


class MobileManipulatorReplanTarget:
    """sim/replanning.ReplanTarget for MobileManipulatorController."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData,
                 controller: MobileManipulatorController, stop_speed: float = STOP_SPEED):
        self.model, self.data, self.controller = model, data, controller
        self.stop_speed = stop_speed
        self.footprint_radius = MOBILE_MANIPULATOR.base.radius + CLEARANCE
        obj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        self._obj = obj if obj >= 0 else None
        self._engage_tau = MOBILE_MANIPULATOR.manipulation.engage_tau
        base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, BASE_BODY)
        robot_bodies = np.flatnonzero(model.body_rootid == model.body_rootid[base])
        self._robot_geoms = set(np.flatnonzero(np.isin(model.geom_bodyid, robot_bodies)).tolist())
        self._object_geoms = set() if self._obj is None else set(
            np.flatnonzero(model.geom_bodyid == self._obj).tolist())
        self._touched = False  # the robot has touched the object since the grasp began

    def base_state(self) -> tuple[float, float, float, float]:
        c = self.controller
        x, y, theta = c.base.pose(self.data)
        vx, vy, _ = c.base.twist(self.data)
        return x, y, theta, vx * math.cos(theta) + vy * math.sin(theta)

    def plan_time(self, t: float) -> float:
        return self.controller._t0_plan + t

    def reference_xy(self, t: float) -> tuple[float, float]:
        ref = self.controller.plan.at(self.plan_time(t))
        return ref.x, ref.y

    def planned_tau(self, t: float) -> float:
        return self.controller.plan.at(self.plan_time(t)).tau

    def achieved_tau(self) -> float:
        return float(self.controller.arm.tau)

    def reaching(self) -> bool:
        """Engaged, or the robot has touched the object already (a hand reaching in at
        speed may nudge it before engaging: its own doing, not a stale perception)."""
        if not self._touched and self._obj is not None:
            self._touched = self._touching_object()
        return self._touched or self.controller.arm.tau >= self._engage_tau

    def _touching_object(self) -> bool:
        return bool(contacts_between(self.data, self._object_geoms, self._robot_geoms))

    def object_position(self) -> np.ndarray | None:
        return None if self._obj is None else self.data.xpos[self._obj].copy()

    def holding(self) -> bool:
        return self._obj is not None and object_held(self.model, self.data)

    def restart_grasp(self) -> None:
        self._touched = False
        self.controller.arm.reset(self.data)
        self.controller.arm.tau = 0.0

    def switch_plan(self, plan: Plan, t_start: float) -> None:
        self.controller.switch_plan(plan, t_start)

    def stopped(self, t: float) -> bool:
        """The base drives slower than stop_speed (a wheeled base stops anywhere)."""
        return abs(self.base_state()[3]) <= self.stop_speed

    def plan_reaches(self, obj: np.ndarray, t: float) -> bool:
        """Never: the arm's grasp is planned for the object where it was, so any move
        past the replanner's threshold is planned for again."""
        return False

    def hold(self, t: float) -> None:
        x, y, theta, _ = self.base_state()
        tau = np.array([self.controller.plan.at(self.plan_time(t)).tau])
        one = np.array([0.0])
        self.controller.switch_plan(Plan(t=one, x=one + x, y=one + y, theta=one + theta,
                                         v=one.copy(), tau=tau, primitive=["hold"]), t)


def mobile_manipulator_replanner(model: mujoco.MjModel, data: mujoco.MjData,
                                 scenario: Scenario, plan: Plan,
                                 controller: MobileManipulatorController,
                                 plan_function: PlanFunction, recorder: object | None = None,
                                 settings: ReplanSettings | None = None) -> Replanner:
    target = MobileManipulatorReplanTarget(model, data, controller)
    return Replanner(controller, target, scenario, plan, plan_function,
                     settings or ReplanSettings(), recorder)
