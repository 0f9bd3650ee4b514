"""Closed-loop execution of a Plan on the G1 humanoid in MuJoCo.

The ZMP walker (controllers/zmp_walker.py) runs at 100 Hz over 2 ms physics steps and
sees only the Plan and the measured MuJoCo state. In a scenario with an [object] and
goal.tau > 0 the reaching arm (controllers/humanoid_arm.py) rides in the walker's QP as a
task hook, re-targets the measured object every tick and switches on the contact-gated
grasp weld (controllers/humanoid_grasp.py). The run lasts until the walk's last footstep
has settled (or the robot falls); success is judged from the physics alone
(sim/humanoid_metrics.py): the object held off its table, the pelvis within the goal
tolerance of (goal.x, goal.y), never fallen (pelvis height, trunk tilt), no robot-obstacle
contact on any physics step, no divergence.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import mujoco
import numpy as np

from controllers.humanoid_arm import ARM_SETTINGS, PHASES, HumanoidArm, HumanoidArmSettings
from controllers.humanoid_grasp import WeldGrasp
from controllers.zmp_walker import ZmpWalker, check_walkable
from models.g1 import FEET, HAND_SITES, PELVIS, TORSO, placo_robot
from models.g1_params import G1_WALK, G1WalkParams
from models.g1_world import build_humanoid_world
from models.world import OBJECT_BODY
from planner.plan import Plan
from sim.humanoid_metrics import judge_humanoid, pelvis_pose
from sim.metrics import RunMonitor
from sim.recorder import RunRecorder
from sim.result import ExecutionResult
from sim.walk_recording import WalkRecording

if TYPE_CHECKING:  # scenarios depend on sim, not the other way
    from scenarios.schema import Scenario

RECORD_RATE = 50.0     # Hz
SETTLE_TIME = 1.0      # s of standing after the last footstep
SIM_MARGIN = 20.0      # s of simulated time beyond the walk before "timeout"
WALL_TIMEOUT = 600.0   # s of wall clock before the run is abandoned as "timeout"


class Recorder(Protocol):
    def frame(self, t: float, poses: dict[str, tuple[np.ndarray, np.ndarray]],
              scalars: dict[str, float]) -> None: ...


@dataclass(frozen=True)
class Push:
    """An external force on a body during [t, t + duration): a disturbance for tests."""

    t: float
    force: tuple[float, float, float]
    duration: float = 0.1
    body: str = PELVIS

    @property
    def impulse(self) -> float:
        return float(np.linalg.norm(self.force)) * self.duration


@dataclass
class HumanoidRun:
    """What a run leaves besides the result: for tests and benchmarks."""

    result: ExecutionResult
    walker: ZmpWalker
    max_tilt: float
    min_pelvis_height: float
    steps: int
    model: mujoco.MjModel
    initial_qpos: np.ndarray
    arm: HumanoidArm | None = None
    grasp: WeldGrasp | None = None
    max_hand_error: float = 0.0      # m, while descending onto the object
    monitor: RunMonitor | None = None


def run_humanoid(scenario: Scenario, plan: Plan, recorder: Recorder | None = None,
                 params: G1WalkParams = G1_WALK, *, closed_loop: bool = True,
                 pushes: tuple[Push, ...] = ()) -> ExecutionResult:
    """Walk `plan` in `scenario`'s world and judge the outcome from the physics."""
    return simulate_humanoid(scenario, plan, recorder, params, closed_loop=closed_loop,
                             pushes=pushes).result


def simulate_humanoid(scenario: Scenario, plan: Plan, recorder: Recorder | None = None,
                      params: G1WalkParams = G1_WALK, *, closed_loop: bool = True,
                      feedback: tuple[str, ...] | None = None,
                      pushes: tuple[Push, ...] = (), settle_time: float = SETTLE_TIME,
                      wall_timeout: float = WALL_TIMEOUT,
                      on_control: Callable[[mujoco.MjData], None] | None = None,
                      arm_settings: HumanoidArmSettings = ARM_SETTINGS,
                      object_shift: tuple[float, float, float] = (0.0, 0.0, 0.0)
                      ) -> HumanoidRun:
    """The loop itself; raises PlanNotWalkable before simulating a plan it cannot follow.

    `on_control(data)` is called after every control tick, before the physics steps (the
    speed benchmark logs ctrl and qfrc_applied there to replay them on bare physics).
    `object_shift` moves the object after planning (a disturbance for tests: the plan
    was made for the scenario's position, the physics has it elsewhere).
    """
    check_walkable(plan, params)
    model = build_humanoid_world(scenario).compile()
    data = mujoco.MjData(model)
    walker = ZmpWalker(model, data, placo_robot(), params, closed_loop=closed_loop,
                       feedback=feedback)
    data.qpos[:] = walker.initial_qpos(float(plan.x[0]), float(plan.y[0]), float(plan.theta[0]))
    data.qvel[:] = 0.0
    manipulate = scenario.object is not None and scenario.goal.tau > 0.0
    obj = model.body(OBJECT_BODY).id if scenario.object is not None else -1
    if obj >= 0:
        adr = model.jnt_qposadr[model.body_jntadr[obj]]
        data.qpos[adr:adr + 3] += np.asarray(object_shift, float)
    mujoco.mj_forward(model, data)
    initial_qpos = data.qpos.copy()
    object_initial = data.xpos[obj].copy() if obj >= 0 else None
    grasp = arm = None
    if manipulate:
        grasp = WeldGrasp(model)
        arm = HumanoidArm(model, data, plan, grasp, settings=arm_settings,
                          t0_plan=float(plan.t[0]))
        walker.task_hooks.append(arm)
    walker.start(plan, t_start=0.0)
    draws = isinstance(recorder, RunRecorder)  # a recorder of frames only draws no robot
    walk_rec = WalkRecording(recorder, walker, params) if draws else None
    if draws:
        recorder.model(model, PELVIS)

    dt = model.opt.timestep
    substeps = max(1, round(params.control_dt / dt))
    record_every = max(1, round(1.0 / (RECORD_RATE * substeps * dt)))
    monitor = RunMonitor(model, root=PELVIS)
    entities = _entities(model)
    push_bodies = [model.body(p.body).id for p in pushes]
    pelvis = model.body(PELVIS).id
    sim_limit = plan.duration + SIM_MARGIN

    step, after_step = mujoco.mj_step, monitor.after_step  # looked up once: 5 calls a tick
    start = time.perf_counter()
    timed_out = fell = False
    max_tilt, min_z = 0.0, math.inf
    max_hand_error = 0.0
    tick = 0
    while True:
        t = float(data.time)
        if walker.finished(t - settle_time):
            break
        if t > sim_limit or time.perf_counter() - start > wall_timeout:
            timed_out = True
            break
        walker.control(t)
        if on_control is not None:
            on_control(data)
        for _ in range(substeps):
            if pushes:
                data.xfrc_applied[:] = 0.0
                for push, body in zip(pushes, push_bodies, strict=True):
                    if push.t <= data.time < push.t + push.duration:
                        data.xfrc_applied[body, :3] += push.force
            step(model, data)
            after_step(data)
        if grasp is not None:
            grasp.update(data)
            if arm.phase == "descend":
                max_hand_error = max(max_hand_error, arm.telemetry.hand_error)
        if monitor.check_divergence(data):
            break
        tilt = walker.tilt()
        max_tilt = max(max_tilt, tilt)
        min_z = min(min_z, float(data.xpos[pelvis][2]))
        if recorder is not None and tick % record_every == 0:
            scalars = _scalars(walker, plan, data, monitor)
            if arm is not None:
                scalars.update(_arm_scalars(arm, grasp, data))
            recorder.frame(float(data.time), _poses(data, entities), scalars)
            if draws:
                recorder.bodies(data)
                walk_rec.frame(data)
        tick += 1
        if walker.fallen(tilt):
            fell = True
            break
    wall = time.perf_counter() - start
    if walk_rec is not None:
        walk_rec.finish()
    result = judge_humanoid(scenario, model, data, monitor, fell, timed_out, wall,
                            object_initial=object_initial, grasp=grasp)
    return HumanoidRun(result=result, walker=walker, max_tilt=max_tilt,
                       min_pelvis_height=min_z, steps=tick * substeps, model=model,
                       initial_qpos=initial_qpos, arm=arm, grasp=grasp,
                       max_hand_error=max_hand_error, monitor=monitor)


def _entities(model: mujoco.MjModel) -> list[tuple[str, str, int]]:
    """(entity name, 'body' or 'site', id) for the bodies a recording shows."""
    out = [("robot/pelvis", "body", model.body(PELVIS).id),
           ("robot/torso", "body", model.body(TORSO).id)]
    for side, link in FEET.items():
        out.append((f"robot/{side}_foot", "body", model.body(link).id))
    for side, site in HAND_SITES.items():
        out.append((f"robot/{side}_hand", "site", model.site(site).id))
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY) >= 0:
        out.append((OBJECT_BODY, "body", model.body(OBJECT_BODY).id))
    return out


def _poses(data: mujoco.MjData, entities: list[tuple[str, str, int]]
           ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    poses = {}
    quat = np.zeros(4)
    for name, kind, i in entities:
        if kind == "body":
            poses[name] = (data.xpos[i].copy(), data.xquat[i].copy())
        else:
            mujoco.mju_mat2Quat(quat, data.site_xmat[i])
            poses[name] = (data.site_xpos[i].copy(), quat.copy())
    return poses


def _scalars(walker: ZmpWalker, plan: Plan, data: mujoco.MjData,
             monitor: RunMonitor) -> dict[str, float]:
    ref = plan.at(float(plan.t[0]) + float(data.time))
    pose = pelvis_pose(walker.model, data)
    out = {f"walk/{k}": v for k, v in walker.telemetry.items()}
    out.update({
        "walk/plan_x": ref.x, "walk/plan_y": ref.y, "walk/plan_theta": ref.theta,
        "walk/plan_v": ref.v,
        "walk/base_x": float(pose[0]), "walk/base_y": float(pose[1]),
        "walk/base_theta": float(pose[2]),
        "walk/plan_tracking_error": float(np.hypot(pose[0] - ref.x, pose[1] - ref.y)),
        "walk/trunk_tilt": walker.tilt(),
        "walk/pelvis_height": float(data.xpos[walker.model.body(PELVIS).id][2]),
        "collisions": float(monitor.collisions),
    })
    return out


def _arm_scalars(arm: HumanoidArm, grasp: WeldGrasp, data: mujoco.MjData) -> dict[str, float]:
    """Planned against achieved tau, the hand's tracking error and the weld's state."""
    tel = arm.telemetry
    return {
        "tau/planned": tel.tau_planned, "tau/achieved": tel.tau,
        "arm/hand_error": tel.hand_error,
        "arm/hand_object_distance": tel.hand_object_distance,
        "arm/phase": float(PHASES.index(tel.phase)),
        "grasp/welded": float(grasp.weld_active_in_physics(data)),
        "grasp/stretch": grasp.stretch(data),
    }
