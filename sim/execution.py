"""A plan executed on its scenario's robot: world, controller, the one run loop, judge.

Every robot goes through `simulate`; what differs between robots comes from its
registration (sim/robot.py).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from models.scene import Scenario
from models.world import OBJECT_BODY
from planner.plan import Plan
from sim.disturbances import scenario_disturbances
from sim.event_recording import record_event
from sim.metrics import RunMonitor, robot_geom_mask
from sim.replanning import PlanFunction
from sim.result import ExecutionResult
from sim.robot import Robot, get_robot
from sim.run_loop import Controller, Event, HeldForce, LoopLimits, LoopOutcome, Recorder, run_loop


@dataclass
class Simulation:
    """One executed run: the verdict and what tests and benchmarks look into."""

    result: ExecutionResult
    model: mujoco.MjModel
    data: mujoco.MjData
    controller: Controller
    monitor: RunMonitor
    outcome: LoopOutcome
    initial_qpos: np.ndarray


def execute_plan(scenario: Scenario, plan: Plan, recorder: Recorder | None = None, *,
                 events: Sequence[Event] = (), replan: PlanFunction | None = None
                 ) -> ExecutionResult:
    """Run a plan on the scenario's robot in MuJoCo and judge it from the physics; raises
    PlanRefused before simulating a plan the robot's controller cannot follow. With
    `replan`, a robot that has a replanner replans online (sim/replanning.py)."""
    robot = get_robot(scenario.robot)
    robot.check_plan(plan)
    return simulate(robot, scenario, plan, recorder, events=events, replan=replan).result


def simulate(robot: Robot, scenario: Scenario, plan: Plan, recorder: Recorder | None = None,
             *, model: mujoco.MjModel | None = None, events: Sequence[Event] = (),
             forces: Sequence[HeldForce] = (),
             on_control: Callable[[mujoco.MjData], None] | None = None,
             wall_timeout: float | None = None, replan: PlanFunction | None = None,
             **controller_options) -> Simulation:
    """Build the world (unless a compiled `model` is given), start the robot's controller
    with `controller_options`, run the loop and judge.

    The scenario's declared `[[events]]` are applied with `events` (sim/disturbances.py);
    each applied one goes into the result and the recording. With `replan` (and a robot
    that has a replanner) the controller is wrapped by it; each replan goes into the
    result's `replans`, and a failed one fails the run with `replan_failed`."""
    if not len(plan):
        raise ValueError("cannot execute an empty plan")
    if model is None:
        model = robot.build_world(scenario).compile()
    data = mujoco.MjData(model)
    controller = robot.controller(model, data, scenario, plan, **controller_options)
    initial_qpos = data.qpos.copy()  # as the controller set it up
    judge = robot.judge(scenario, model, data, controller)
    monitor = RunMonitor(model, root=robot.root_body)
    entities = (robot.recorded_bodies or subtree_bodies(robot.root_body))(model)
    events = [*events, *scenario_disturbances(scenario.events, model, robot.root_body,
                                              robot.hands)]
    inner = controller
    if replan is not None and robot.replanner is not None:
        controller = robot.replanner(model, data, scenario, plan, inner, replan, recorder)
    listener = getattr(controller, "on_event", None)

    def on_event(record: dict) -> None:
        if recorder is not None:
            record_event(recorder, record)
        if listener is not None:
            listener(record)

    limits = LoopLimits(sim_time=plan.duration + robot.sim_margin,
                        wall_time=robot.wall_timeout if wall_timeout is None else wall_timeout)
    overlay, after_frame = _drawing(robot, recorder, model, data, inner)
    outcome = run_loop(model, data, controller, monitor, holds=judge.holds, limits=limits,
                       recorder=recorder, poses=lambda: read_poses(data, entities),
                       events=events, forces=forces, on_control=on_control,
                       on_event=on_event, after_frame=after_frame)
    if overlay is not None:
        overlay.finish()
    result = judge.verdict(monitor, outcome)
    result.completion_time_s = outcome.completion_time_s if result.success else None
    result.events = list(outcome.events)
    result.replans = list(getattr(controller, "replans", []))
    if outcome.failure == "replan_failed" and result.failure in (None, "object_dropped",
                                                                  "goal_missed"):
        result = dataclasses.replace(result, success=False, failure="replan_failed",
                                     completion_time_s=None)
    return Simulation(result, model, data, inner, monitor, outcome, initial_qpos)


def _drawing(robot: Robot, recorder: Recorder | None, model: mujoco.MjModel,
             data: mujoco.MjData, controller: Controller):
    """A RunRecorder draws the robot's bodies (and the robot's overlay) on every frame; a
    recorder of frames only (a test's probe) draws nothing. -> (overlay, after_frame)."""
    if recorder is None:
        return None, None
    from sim.recorder import RunRecorder

    if not isinstance(recorder, RunRecorder):
        return None, None
    overlay = (robot.recording_overlay(recorder, controller)
               if robot.recording_overlay is not None else None)
    recorder.model(model, robot.root_body)

    def after_frame() -> None:
        recorder.bodies(data)
        if overlay is not None:
            overlay.frame(data)

    return overlay, after_frame


def subtree_bodies(root: str) -> Callable[[mujoco.MjModel], list[tuple[str, str, int]]]:
    """Every body of the robot below `root` (with geoms, or rigidly in its tree), and the
    object: the default bodies a recording shows."""

    def bodies(model: mujoco.MjModel) -> list[tuple[str, str, int]]:
        robot = set(model.geom_bodyid[robot_geom_mask(model, root)].tolist())
        root_id = model.body(root).id
        ids = sorted(robot | {b for b in range(model.nbody) if model.body_rootid[b] == root_id})
        out = [(f"robot/{model.body(b).name}", "body", b) for b in ids]
        obj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        if obj >= 0:
            out.append((OBJECT_BODY, "body", obj))
        return out

    return bodies


def read_poses(data: mujoco.MjData, entities: list[tuple[str, str, int]]
               ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World position and quaternion of each (entity, "body" or "site", id)."""
    poses = {}
    quat = np.zeros(4)
    for name, kind, i in entities:
        if kind == "body":
            poses[name] = (data.xpos[i].copy(), data.xquat[i].copy())
        else:
            mujoco.mju_mat2Quat(quat, data.site_xmat[i])
            poses[name] = (data.site_xpos[i].copy(), quat.copy())
    return poses
