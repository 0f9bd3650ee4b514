"""The mobile manipulator registered as a robot: a differential-drive base with an arm.

Parameters and the MuJoCo model are in models/mobile_manipulator*.py, the controllers in
controllers/ (wired together in controllers/mobile_manipulator.py), the judge in
sim/metrics.py; this module only hands them to the stack.
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers.mobile_manipulator import MobileManipulatorController
from models.mobile_manipulator import BASE_BODY, BaseReader
from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from models.scene import Scenario, UnsupportedScene
from models.world import OBJECT_BODY, build_world
from planner.plan import Plan
from planner.primitives.arm_kinematics import ArmModel
from planner.primitives.unicycle import UnicycleLimits
from sim.metrics import LIFT_THRESHOLD, RunMonitor, judge, object_held
from sim.result import ExecutionResult
from sim.robot import Locomotion, ManipulationRecipe, Robot
from sim.robots.mobile_manipulator_replan import mobile_manipulator_replanner
from sim.run_loop import LoopOutcome

MAX_OBJECT_MASS = 0.5  # kg the arm lifts


def locomotion(params: MobileManipulatorParams = MOBILE_MANIPULATOR) -> Locomotion:
    b = params.base
    return Locomotion("locomotion", b.radius,
                      UnicycleLimits(b.max_speed, b.max_accel, b.max_turn_rate, b.min_turn_radius))


def arm_model(params: MobileManipulatorParams = MOBILE_MANIPULATOR) -> ArmModel:
    """The arm's planar-reach model for the planner."""
    a = params.arm
    return ArmModel(a.mount_xy, a.shoulder_height, a.upper_arm, a.forearm, a.hand,
                    a.joint_limits)


def manipulation(scenario: Scenario, params: MobileManipulatorParams = MOBILE_MANIPULATOR
                 ) -> ManipulationRecipe:
    obj = scenario.object
    if max(obj.size[0], obj.size[1]) > 2 * params.arm.finger_opening:
        raise UnsupportedScene("object.size", "unsupported object: wider than the gripper "
                               f"opens ({2 * params.arm.finger_opening:.3f} m)")
    if obj.mass > MAX_OBJECT_MASS:
        raise UnsupportedScene("object.mass", "unsupported object: heavier than the arm "
                               f"lifts ({MAX_OBJECT_MASS} kg)")
    return ManipulationRecipe(arm_model(params), params.manipulation,
                              min_reach=params.base.radius)


class MobileManipulatorJudge:
    """Goal reached and object lifted and held by both pads (sim/metrics.py)."""

    def __init__(self, scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData,
                 controller: MobileManipulatorController):
        self.scenario, self.model, self.data = scenario, model, data
        obj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        self._obj = obj
        self.object_initial = data.xpos[obj].copy() if obj >= 0 else None
        self._base = BaseReader(model)

    def holds(self) -> bool:
        data, goal = self.data, self.scenario.goal
        x, y, _ = self._base.pose(data)
        if not np.hypot(x - goal.x, y - goal.y) <= goal.tolerance:
            return False
        if not self.scenario.manipulates:
            return True
        return bool(data.xpos[self._obj][2] >= self.object_initial[2] + LIFT_THRESHOLD
                    and object_held(self.model, data))

    def verdict(self, monitor: RunMonitor, outcome: LoopOutcome) -> ExecutionResult:
        return judge(self.scenario, self.model, self.data, monitor, self.object_initial,
                     outcome.timed_out, outcome.wall_time_s)


def _controller(model: mujoco.MjModel, data: mujoco.MjData, scenario: Scenario, plan: Plan,
                **options) -> MobileManipulatorController:
    return MobileManipulatorController(model, data, plan, **options)


ROBOT = Robot(
    name="mobile_manipulator", root_body=BASE_BODY, locomotion=locomotion,
    build_world=build_world, controller=_controller, judge=MobileManipulatorJudge,
    manipulation=manipulation, hands=("hand",), replanner=mobile_manipulator_replanner)
