"""The G1's controllers as one run-loop controller: the ZMP walker, and the reaching arm
with its contact-gated grasp weld when the scene asks for the object.

The walker (controllers/zmp_walker.py) runs at its control rate and sees only the Plan
and the measured MuJoCo state. With an object to take, the reaching arm
(controllers/humanoid_arm.py) rides in the walker's QP as a task hook, re-targets the
measured object every tick and switches on the grasp weld (controllers/humanoid_grasp.py).
The run lasts until the walk's last footstep has settled, or the robot falls.

Online replanning (sim/robots/humanoid_replan.py) drives it through `hold` (the walk
comes to a balanced stop, the arm freezes where it is), `restart_grasp` (an empty hand
goes back to its posture) and `switch_plan` (the walker starts the new plan from where
the feet stand once it stands; a fresh arm takes over for a grasp still to make, the
holding arm keeps the object).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from controllers.humanoid_arm import ARM_SETTINGS, PHASES, HumanoidArm, HumanoidArmSettings
from controllers.humanoid_grasp import WeldGrasp
from controllers.zmp_walker import ZmpWalker
from models.g1 import PELVIS, placo_robot
from models.g1_params import G1_WALK, G1WalkParams
from models.world import OBJECT_BODY
from planner.plan import Plan
from planner.planar import yaw_of_matrix

SETTLE_TIME = 1.0      # s of standing after the last footstep


class HumanoidController:
    """Walker, arm and grasp on one measured state; see the module docstring.

    Construction puts the G1 at the plan's first pose in `data` (and the object shifted
    by `object_shift`: a disturbance for tests, the plan was made for the scene's
    position); `manipulate` adds the arm and the grasp.
    """

    added_sim_time = 0.0  # s added to the run's time limit (sim/run_loop.Controller): none

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, plan: Plan, *,
                 manipulate: bool, params: G1WalkParams = G1_WALK, closed_loop: bool = True,
                 feedback: tuple[str, ...] | None = None, settle_time: float = SETTLE_TIME,
                 arm_settings: HumanoidArmSettings = ARM_SETTINGS,
                 object_shift: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        self.model, self.data, self.plan = model, data, plan
        self.params = params
        self.control_dt = params.control_dt
        self.walker = ZmpWalker(model, data, placo_robot(), params, closed_loop=closed_loop,
                                feedback=feedback)
        data.qpos[:] = self.walker.initial_qpos(float(plan.x[0]), float(plan.y[0]),
                                                float(plan.theta[0]))
        data.qvel[:] = 0.0
        obj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        if obj >= 0:
            adr = model.jnt_qposadr[model.body_jntadr[obj]]
            data.qpos[adr:adr + 3] += np.asarray(object_shift, float)
        mujoco.mj_forward(model, data)
        self.object_initial = data.xpos[obj].copy() if obj >= 0 else None
        self.grasp: WeldGrasp | None = None
        self.arm: HumanoidArm | None = None
        if manipulate:
            self.grasp = WeldGrasp(model)
            self.arm = HumanoidArm(model, data, plan, self.grasp, settings=arm_settings,
                                   t0_plan=float(plan.t[0]))
            self.walker.task_hooks.append(self._arm_tick)
        self._arm_settings = arm_settings
        self._next_arm: HumanoidArm | None = None   # takes over once the arm is idle
        self._pending: tuple[Plan, float] | None = None   # a switch waiting for a stand
        self._t_start = 0.0                          # sim time at which `plan` starts
        self.walker.start(plan, t_start=0.0)
        self._settle_time = settle_time
        self._pelvis = model.body(PELVIS).id
        self._tilt = 0.0
        self.max_tilt = 0.0
        self.min_pelvis_height = math.inf
        self.max_hand_error = 0.0      # m, while descending onto the object

    def tick(self, t: float) -> None:
        if self._pending is not None and self.walker.standing(t):
            plan, t_start = self._pending
            self._pending = None
            self._start(plan, t, t_start)
        self.walker.control(t)

    def _arm_tick(self, walker: ZmpWalker, t: float) -> None:
        """The arm's task hook; a fresh arm takes over from an idle one."""
        if self._next_arm is not None and self.arm.idle:
            self.arm, self._next_arm = self._next_arm, None
        self.arm(walker, t)

    # ------------------------------------------------------------------ replanning
    def plan_time(self, t: float) -> float:
        """The current plan's own clock at sim time t."""
        return float(self.plan.t[0]) + t - self._t_start

    def hold(self, t: float) -> None:
        """Stop at sim time t: the walk ends balanced on both feet at its next double
        support (walker.stop), the arm's tau freezes where it is, and the reference is
        the pose the robot stands at now."""
        self.walker.stop(t)
        x, y, theta = self._pelvis_pose()
        tau = self.arm.tau if self.arm is not None else float(self.plan.at(
            self.plan_time(t)).tau)
        self.plan, self._t_start = _hold_plan(x, y, theta, tau), t
        if self.arm is not None:
            self.arm.plan, self.arm.t0 = self.plan, -t

    def restart_grasp(self, t: float) -> None:
        """The grasp starts over with the next plan: an empty hand reaching out goes back
        the way it came; the next plan's arm takes over once it is back."""
        if self.arm is not None and not self.grasp.active:
            self.arm.retract(t)

    def switch_plan(self, plan: Plan, t_start: float) -> None:
        """Walk `plan` from sim time t_start (or from when the robot stands, if later)."""
        self._pending = (plan, t_start)
        self.plan, self._t_start = plan, t_start

    def _start(self, plan: Plan, t: float, t_start: float) -> None:
        t_start = max(t, t_start)
        self.walker.switch_plan(plan, t, t_start)
        self.plan, self._t_start = plan, t_start
        if self.arm is None:
            return
        t0 = float(plan.t[0]) - t_start
        if self.grasp.active:  # the holding arm carries on with the new plan
            self.arm.plan, self.arm.t0 = plan, t0
        else:
            self._next_arm = HumanoidArm(self.model, self.data, plan, self.grasp,
                                         settings=self._arm_settings, t0_plan=t0)

    def _pelvis_pose(self) -> tuple[float, float, float]:
        b = self._pelvis
        return (float(self.data.xpos[b][0]), float(self.data.xpos[b][1]),
                yaw_of_matrix(self.data.xmat[b]))

    def after_physics(self) -> None:
        if self.grasp is not None:
            self.grasp.update(self.data)
            if self.arm.phase == "descend":
                self.max_hand_error = max(self.max_hand_error, self.arm.telemetry.hand_error)
        self._tilt = self.walker.tilt()
        self.max_tilt = max(self.max_tilt, self._tilt)
        self.min_pelvis_height = min(self.min_pelvis_height,
                                     float(self.data.xpos[self._pelvis][2]))

    def finished(self, t: float) -> bool:
        return self._pending is None and self.walker.finished(t - self._settle_time)

    def failure(self) -> str | None:
        return "fell" if self.walker.fallen(self._tilt) else None

    def signals(self, t: float) -> dict[str, float]:
        data, walker, plan = self.data, self.walker, self.plan
        ref = plan.at(self.plan_time(float(data.time)))
        b = self._pelvis
        x, y = float(data.xpos[b][0]), float(data.xpos[b][1])
        out = {f"walk/{k}": v for k, v in walker.telemetry.items()}
        out.update({
            "walk/plan_x": ref.x, "walk/plan_y": ref.y, "walk/plan_theta": ref.theta,
            "walk/plan_v": ref.v,
            "walk/base_x": x, "walk/base_y": y,
            "walk/base_theta": yaw_of_matrix(data.xmat[b]),
            "walk/plan_tracking_error": float(np.hypot(x - ref.x, y - ref.y)),
            "walk/trunk_tilt": walker.tilt(),
            "walk/pelvis_height": float(data.xpos[b][2]),
        })
        if self.arm is not None:
            tel, grasp = self.arm.telemetry, self.grasp
            out.update({
                "tau/planned": tel.tau_planned, "tau/achieved": tel.tau,
                "arm/hand_error": tel.hand_error,
                "arm/hand_object_distance": tel.hand_object_distance,
                "arm/phase": float(PHASES.index(tel.phase)),
                "grasp/welded": float(grasp.weld_active_in_physics(data)),
                "grasp/stretch": grasp.stretch(data),
            })
        return out


def _hold_plan(x: float, y: float, theta: float, tau: float) -> Plan:
    """A plan of one pose: stand at (x, y, theta) with the task at tau."""
    one = np.array([0.0])
    return Plan(t=one, x=one + x, y=one + y, theta=one + theta, v=one.copy(),
                tau=one + tau, primitive=["hold"])
