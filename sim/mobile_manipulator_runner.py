"""Closed-loop execution of a Plan on the mobile manipulator in MuJoCo.

Controllers run at a fixed rate over 2 ms physics steps and see only the Plan and the
measured MuJoCo state: the base tracker gets the measured base pose, the arm IK the
measured base pose, twist and object pose. The run lasts the plan plus a settle time (the
held object must stay held, the base must stay at the goal); a wall-clock timeout guards
against a run that stalls. Success is judged by sim/metrics.py from the final state and
the contacts seen on every physics step.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import mujoco
import numpy as np

from controllers.arm_ik import ArmIKController
from controllers.gripper import Gripper
from controllers.unicycle_tracking import UnicycleTracker
from models.mobile_manipulator import (
    BASE_BODY,
    WHEEL_ACTUATORS,
    WHEEL_JOINTS,
    BaseReader,
    stow_qpos,
)
from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from models.world import OBJECT_BODY, build_world
from planner.plan import Plan
from sim.metrics import RunMonitor, judge, robot_geom_mask
from sim.recorder import RunRecorder
from sim.result import ExecutionResult

if TYPE_CHECKING:  # scenarios depend on sim and models, not the other way
    from scenarios.schema import Scenario

CONTROL_RATE = 100.0   # Hz
RECORD_RATE = 50.0     # Hz
SETTLE_TIME = 2.0      # s after the plan ends
WALL_TIMEOUT = 300.0   # s of wall clock before the run is abandoned as "timeout"


class Recorder(Protocol):
    def frame(self, t: float, poses: dict[str, tuple[np.ndarray, np.ndarray]],
              scalars: dict[str, float]) -> None: ...


def run_mobile_manipulator(scenario: Scenario, plan: Plan, recorder: Recorder | None = None,
                           params: MobileManipulatorParams = MOBILE_MANIPULATOR, *,
                           control_rate: float = CONTROL_RATE, settle_time: float = SETTLE_TIME,
                           wall_timeout: float = WALL_TIMEOUT) -> ExecutionResult:
    """Execute `plan` in `scenario`'s world and judge the outcome from the physics."""
    model = build_world(scenario, params).compile()
    return execute(model, scenario, plan, recorder, params, control_rate=control_rate,
                   settle_time=settle_time, wall_timeout=wall_timeout)


def execute(model: mujoco.MjModel, scenario: Scenario, plan: Plan,
            recorder: Recorder | None = None,
            params: MobileManipulatorParams = MOBILE_MANIPULATOR, *,
            control_rate: float = CONTROL_RATE, settle_time: float = SETTLE_TIME,
            wall_timeout: float = WALL_TIMEOUT,
            on_control: Callable[[mujoco.MjData], None] | None = None) -> ExecutionResult:
    """The loop on a compiled world model; `on_control` sees data once the controls of a tick
    are set (the speed benchmark logs them to replay the physics alone)."""
    if not len(plan):
        raise ValueError("cannot execute an empty plan")
    data = mujoco.MjData(model)
    stow_qpos(model, data, params)
    mujoco.mj_forward(model, data)
    obj_body = _body_id(model, OBJECT_BODY)
    object_initial = data.xpos[obj_body].copy() if obj_body >= 0 else None

    dt = model.opt.timestep
    substeps = max(1, round(1.0 / (control_rate * dt)))
    control_dt = substeps * dt
    record_every = max(1, round(control_rate / RECORD_RATE))
    tracker = UnicycleTracker(plan, params.base)
    arm = ArmIKController(model, control_dt, params)
    arm.reset(data)
    gripper = Gripper(model, params)
    monitor = RunMonitor(model)
    base = BaseReader(model)
    wheel_act = [model.actuator(a).id for a in WHEEL_ACTUATORS]
    wheel_dof = [model.joint(j).dofadr[0] for j in WHEEL_JOINTS]
    entities = _entity_bodies(model)
    draws = isinstance(recorder, RunRecorder)  # a recorder of frames only draws no robot
    if draws:
        recorder.model(model, BASE_BODY)

    t0_plan = float(plan.t[0])
    end_time = plan.duration + settle_time
    ctrl, left, right = data.ctrl, wheel_act[0], wheel_act[1]
    step, after_step = mujoco.mj_step, monitor.after_step  # looked up once: 5 calls a tick
    start = time.perf_counter()
    timed_out = False
    tick = 0
    while data.time < end_time - 1e-9:
        if time.perf_counter() - start > wall_timeout:
            timed_out = True
            break
        t = float(data.time)
        ref = plan.at(t0_plan + t)
        base_cmd = tracker.command(t0_plan + t, base.pose(data), ref)
        ctrl[left], ctrl[right] = base_cmd.wheel_left, base_cmd.wheel_right
        arm_cmd = arm.command(t, ref.tau, data)
        finger_target = gripper.apply(data, arm_cmd.tau)
        if on_control is not None:
            on_control(data)
        for _ in range(substeps):
            step(model, data)
            after_step(data)
        if monitor.check_divergence(data):
            break
        if recorder is not None and tick % record_every == 0:
            q_meas = arm.measured_q(data)
            scalars = {
                "base/along_error": base_cmd.along, "base/cross_error": base_cmd.cross,
                "base/heading_error": base_cmd.heading, "base/v_cmd": base_cmd.v,
                "base/omega_cmd": base_cmd.omega, "base/v_ref": ref.v,
                "wheel/left_cmd": base_cmd.wheel_left, "wheel/right_cmd": base_cmd.wheel_right,
                "wheel/left_meas": float(data.qvel[wheel_dof[0]]),
                "wheel/right_meas": float(data.qvel[wheel_dof[1]]),
                "tau/planned": ref.tau, "tau/achieved": arm_cmd.tau,
                "arm/grip_error": arm_cmd.grip_error,
                "gripper/opening": gripper.opening(data), "gripper/target": finger_target,
                "collisions": float(monitor.collisions),
            }
            for i, name in enumerate(("yaw", "shoulder", "elbow", "wrist")):
                scalars[f"arm/{name}_target"] = float(arm_cmd.q_target[i])
                scalars[f"arm/{name}_measured"] = float(q_meas[i])
            recorder.frame(float(data.time), _poses(data, entities), scalars)
            if draws:
                recorder.bodies(data)
        tick += 1
    wall = time.perf_counter() - start
    return judge(scenario, model, data, monitor, object_initial, timed_out, wall)


def _body_id(model: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)


def _entity_bodies(model: mujoco.MjModel) -> list[tuple[str, int]]:
    """Every robot body and the object, as (entity name, body id)."""
    robot = set(model.geom_bodyid[robot_geom_mask(model)].tolist())
    root = model.body(BASE_BODY).id
    ids = sorted(robot | {b for b in range(model.nbody) if model.body_rootid[b] == root})
    out = [(f"robot/{model.body(b).name}", b) for b in ids]
    obj = _body_id(model, OBJECT_BODY)
    if obj >= 0:
        out.append((OBJECT_BODY, obj))
    return out


def _poses(data: mujoco.MjData, entities: list[tuple[str, int]]
           ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {name: (data.xpos[b].copy(), data.xquat[b].copy()) for name, b in entities}
