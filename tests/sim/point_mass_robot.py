"""A third robot, registered the way any robot is: a point-mass puck on the floor.

It proves the plug-in seam (sim/robot.py): its world, controller and judge are defined
here, in tests/, and nothing in the stack knows its name. The puck slides in x and y and
turns about z (three joints, no friction: it hovers a centimetre above the floor), driven
by three force actuators; its controller is a PD on the plan's reference pose and speed.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from models.mobile_manipulator import ROBOT_BIT, WORLD_BIT
from models.scene import Scenario
from models.world import add_contact_sensors, add_floor, add_obstacles, new_world_spec
from planner.plan import Plan
from planner.planar import wrap_angle
from planner.primitives.unicycle import UnicycleLimits
from sim.metrics import RunMonitor, verdict
from sim.result import ExecutionResult
from sim.robot import Locomotion, Robot
from sim.run_loop import LoopOutcome

NAME = "point_mass"
ROOT = "puck"
MASS = 2.0          # kg
RADIUS = 0.15       # m
KP, KD = 40.0, 12.0  # per kg: N/m and N s/m
SETTLE = 1.0        # s after the plan


def build_world(scenario: Scenario) -> mujoco.MjSpec:
    spec = new_world_spec(scenario.name)
    add_floor(spec)
    add_contact_sensors(spec, ROOT, add_obstacles(spec, scenario.obstacles))
    s = scenario.start
    body = spec.worldbody.add_body(name=ROOT, pos=[s.x, s.y, 0.1])
    for name, kind, axis in (("px", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]),
                             ("py", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0]),
                             ("yaw", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1])):
        body.add_joint(name=name, type=kind, axis=axis)
        spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gear=[1, 0, 0, 0, 0, 0])
    body.add_geom(name="puck_geom", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[RADIUS, 0.09, 0],
                  mass=MASS, contype=ROBOT_BIT, conaffinity=WORLD_BIT)
    return spec


class PuckController:
    control_dt = 0.01
    added_sim_time = 0.0

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, plan: Plan):
        self.model, self.data, self.plan = model, data, plan
        data.qpos[2] = plan.theta[0]
        mujoco.mj_forward(model, data)
        self._origin = np.array([model.body(ROOT).pos[0], model.body(ROOT).pos[1]])
        self._end = plan.duration + SETTLE
        self._error = 0.0

    def tick(self, t: float) -> None:
        ref = self.plan.at(float(self.plan.t[0]) + t)
        q, v = self.data.qpos, self.data.qvel
        x, y = self._origin + q[:2]
        vx, vy = ref.v * math.cos(ref.theta), ref.v * math.sin(ref.theta)
        self.data.ctrl[0] = MASS * (KP * (ref.x - x) + KD * (vx - v[0]))
        self.data.ctrl[1] = MASS * (KP * (ref.y - y) + KD * (vy - v[1]))
        self.data.ctrl[2] = 0.05 * (KP * wrap_angle(ref.theta - q[2]) - KD * v[2])
        self._error = math.hypot(ref.x - x, ref.y - y)

    def after_physics(self) -> None:
        pass

    def finished(self, t: float) -> bool:
        return t >= self._end - 1e-9

    def failure(self) -> str | None:
        return None

    def signals(self, t: float) -> dict[str, float]:
        return {"puck/tracking_error": self._error,
                "puck/speed": float(np.hypot(*self.data.qvel[:2])),
                "puck/vy": float(self.data.qvel[1])}


class PuckJudge:
    def __init__(self, scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData,
                 controller: PuckController):
        self.scenario, self.data = scenario, data
        self._body = model.body(ROOT).id

    def pose(self) -> np.ndarray:
        x, y = self.data.xpos[self._body][:2]
        return np.array([x, y, float(self.data.qpos[2])])

    def _error(self) -> float:
        p, g = self.pose(), self.scenario.goal
        return float(np.hypot(p[0] - g.x, p[1] - g.y))

    def holds(self) -> bool:
        return self._error() <= self.scenario.goal.tolerance

    def verdict(self, monitor: RunMonitor, outcome: LoopOutcome) -> ExecutionResult:
        return verdict(self.scenario.goal.tolerance, self.data, monitor, self.pose(),
                       self._error(), outcome.wall_time_s, timed_out=outcome.timed_out,
                       fell=False, object_missed=False, held=False, object_initial=None,
                       object_final=None)


POINT_MASS = Robot(
    name=NAME, root_body=ROOT,
    locomotion=lambda: Locomotion("gliding", RADIUS, UnicycleLimits(0.4, 0.5, 1.5, 0.3)),
    build_world=build_world,
    controller=lambda model, data, scenario, plan: PuckController(model, data, plan),
    judge=PuckJudge)
