"""The mobile manipulator's controllers as one run-loop controller.

Each tick the base tracker gets the measured base pose and the plan's reference, the
arm IK the measured base pose, twist and object pose, and the gripper the arm's achieved
tau. The run lasts the plan plus a settle time (the held object must stay held, the base
must stay at the goal).
"""

from __future__ import annotations

import math

import mujoco

from controllers.arm_ik import ArmCommand, ArmIKController
from controllers.gripper import Gripper
from controllers.unicycle_tracking import TrackingCommand, UnicycleTracker
from models.mobile_manipulator import WHEEL_ACTUATORS, WHEEL_JOINTS, BaseReader, stow_qpos
from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from planner.plan import Plan

CONTROL_RATE = 100.0   # Hz
SETTLE_TIME = 2.0      # s after the plan ends
_ARM_JOINTS = ("yaw", "shoulder", "elbow", "wrist")


class MobileManipulatorController:
    """Base tracking, arm IK and gripper on one measured state; see the module docstring.

    Construction puts the arm in its stowed pose in `data` (the run's initial state).
    """

    added_sim_time = 0.0  # s added to the run's time limit (sim/run_loop.Controller): none

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, plan: Plan,
                 params: MobileManipulatorParams = MOBILE_MANIPULATOR, *,
                 control_rate: float = CONTROL_RATE, settle_time: float = SETTLE_TIME):
        stow_qpos(model, data, params)
        mujoco.mj_forward(model, data)
        dt = model.opt.timestep
        self.control_dt = max(1, round(1.0 / (control_rate * dt))) * dt
        self.data, self.plan = data, plan
        self.tracker = UnicycleTracker(plan, params.base)
        self.arm = ArmIKController(model, self.control_dt, params)
        self.arm.reset(data)
        self.gripper = Gripper(model, params)
        self.base = BaseReader(model)
        self._wheel_act = [model.actuator(a).id for a in WHEEL_ACTUATORS]
        self._wheel_dof = [model.joint(j).dofadr[0] for j in WHEEL_JOINTS]
        self._settle = settle_time
        self._t0_plan = float(plan.t[0])
        self._end_time = plan.duration + settle_time
        self._ref = plan.at(self._t0_plan)
        self._base_cmd: TrackingCommand | None = None
        self._arm_cmd: ArmCommand | None = None
        self._finger_target = 0.0

    def tick(self, t: float) -> None:
        data = self.data
        ref = self._ref = self.plan.at(self._t0_plan + t)
        base_cmd = self._base_cmd = self.tracker.command(self._t0_plan + t,
                                                         self.base.pose(data), ref)
        data.ctrl[self._wheel_act[0]] = base_cmd.wheel_left
        data.ctrl[self._wheel_act[1]] = base_cmd.wheel_right
        self._arm_cmd = self.arm.command(t, ref.tau, data)
        self._finger_target = self.gripper.apply(data, self._arm_cmd.tau)

    def switch_plan(self, plan: Plan, t_start: float) -> None:
        """Track `plan` from sim time `t_start` on (its first waypoint is held before then);
        the run ends its settle time after the new plan does. A replan's plan starts at the
        measured state, so the references do not jump."""
        self.plan = self.tracker.plan = plan
        self._t0_plan = float(plan.t[0]) - t_start
        self._end_time = t_start + plan.duration + self._settle

    def after_physics(self) -> None:
        pass

    def finished(self, t: float) -> bool:
        return not t < self._end_time - 1e-9

    def failure(self) -> str | None:
        return None  # a tipped base is judged from the final state

    def signals(self, t: float) -> dict[str, float]:
        data, ref, base_cmd, arm_cmd = self.data, self._ref, self._base_cmd, self._arm_cmd
        q_meas = self.arm.measured_q(data)
        scalars = {
            "base/along_error": base_cmd.along, "base/cross_error": base_cmd.cross,
            "base/heading_error": base_cmd.heading, "base/v_cmd": base_cmd.v,
            "base/omega_cmd": base_cmd.omega, "base/v_ref": ref.v,
            "wheel/left_cmd": base_cmd.wheel_left, "wheel/right_cmd": base_cmd.wheel_right,
            "wheel/left_meas": float(data.qvel[self._wheel_dof[0]]),
            "wheel/right_meas": float(data.qvel[self._wheel_dof[1]]),
            "tau/planned": ref.tau, "tau/achieved": arm_cmd.tau,
            "arm/grip_error": arm_cmd.grip_error,
            # hand to object (MuJoCo's velocities), and its value when the fingers closed
            "arm/hand_object_speed": arm_cmd.rel_speed,
            "arm/closing_speed": (math.nan if self.arm.grasp_rel_speed is None
                                  else self.arm.grasp_rel_speed),
            "gripper/opening": self.gripper.opening(data),
            "gripper/target": self._finger_target,
        }
        for i, name in enumerate(_ARM_JOINTS):
            scalars[f"arm/{name}_target"] = float(arm_cmd.q_target[i])
            scalars[f"arm/{name}_measured"] = float(q_meas[i])
        return scalars
