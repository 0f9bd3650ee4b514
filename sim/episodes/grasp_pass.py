"""One grasp-while-driving pass, measured: the capability table's episode.

The base drives a straight line past an object on a table (sim/episodes/mm_hand_cases.py) at a given
cruise speed, grasping as it passes. The plan is timed for the object's nominal position;
the object actually stands up to `jitter` metres off it (what perception or the plan's map
gets wrong), the path's lateral distance to the object varies per episode, and so do the
box's width (3-6 cm, what the gripper is specified for) and where along the pass the
grasp happens: the window tau >= engage_tau shifted anywhere the planner's reach check
(ManipulationTask.reach: reach_margin of the arm's reach) would still accept it. The outcome
is judged by sim/metrics.py from MuJoCo state (object held by both pads and lifted, no
collision, goal reached); on top of it the pass measures the grasp time, from the start of
the reach (the plan's tau leaving 0) to a secure hold (both pads on the object and the
object lifted by LIFT_THRESHOLD, from then on to the end of the run), and the hand-object
relative speed when the fingers started closing, measured from MuJoCo's velocities.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from models.mobile_manipulator import FINGER_ACTUATORS, FINGER_PADS, GRIP_SITE
from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from models.world import OBJECT_BODY, OBJECT_GEOM, build_world
from planner.primitives.arm_kinematics import ArmModel
from sim.episodes.mm_hand_cases import TABLE, straight_grasp_plan, table_scenario
from sim.metrics import LIFT_THRESHOLD
from sim.mobile_manipulator_runner import execute

if TYPE_CHECKING:
    from models.scene import Scenario
    from planner.plan import Plan

NOMINAL_OBJECT = (1.2, 0.37)      # on the table of mm_hand_cases (edge at y = 0.30)
LATERAL_RANGE = (0.25, 0.30)      # m from the path to the nominal object
JITTER = 0.02                     # m, object off its nominal position in x and y
WIDTH_RANGE = (0.03, 0.06)        # m, the box's square footprint, 0.06 m tall
HEIGHT = 0.06
MASS = 0.05                       # kg, as in the bundled scenarios


@dataclass(frozen=True)
class PassCase:
    speed: float
    lateral: float                # m, path to nominal object
    offset: tuple[float, float]   # m, object's actual position minus nominal
    width: float = 0.04           # m, box side across the fingers
    timing: float = 0.0           # -1..1: grasp window from earliest to latest the planner allows
    mass: float = MASS            # kg

    @staticmethod
    def draw(speed: float, seed: int, jitter: float = JITTER, mass: float = MASS) -> PassCase:
        """The seed alone fixes the geometry, so every speed sees the same episodes."""
        rng = np.random.default_rng(seed)
        lateral = float(rng.uniform(*LATERAL_RANGE))
        dx, dy = (float(v) for v in rng.uniform(-jitter, jitter, size=2))
        width, timing = float(rng.uniform(*WIDTH_RANGE)), float(rng.uniform(-1.0, 1.0))
        return PassCase(speed, lateral, (dx, dy), width, timing, mass)

    def window_shift(self, params: MobileManipulatorParams = MOBILE_MANIPULATOR) -> float:
        """m along the path the grasp window is timed off the centred one: at most as far as
        keeps every state with tau >= engage_tau within the planner's reach disc."""
        m, a = params.manipulation, params.arm
        arm = ArmModel(a.mount_xy, a.shoulder_height, a.upper_arm, a.forearm, a.hand,
                       a.joint_limits)
        reach = m.reach_margin * arm.horizontal_reach(TABLE.height + HEIGHT / 2)
        chord_half = math.sqrt(max(reach * reach - self.lateral * self.lateral, 0.0))
        window_half = (1.0 - m.engage_tau) * m.duration * self.speed / 2
        return self.timing * max(0.0, chord_half - window_half)


@dataclass(frozen=True)
class PassOutcome:
    case: PassCase
    success: bool
    failure: str | None
    grasp_time_s: float | None    # start of reach to secure hold; None if never held
    grasp_rel_speed: float | None  # m/s, hand relative to object when closing started


class _HoldWatch:
    """Per tick (controls set, before the physics steps): are both pads on the object and
    the object lifted? Keeps the start of the last unbroken stretch of yes. On the first
    tick the fingers are commanded to close it measures the grip point's speed relative to
    the object, from MuJoCo's velocities (independent of what the controller believes)."""

    def __init__(self, model: mujoco.MjModel, z0: float, open_target: float):
        self.model = model
        self._pads = np.array(sorted(model.geom(p).id for p in FINGER_PADS))
        self._obj_geom = model.geom(OBJECT_GEOM).id
        self._obj = model.body(OBJECT_BODY).id
        self._grip = model.site(GRIP_SITE).id
        self._fingers = [model.actuator(a).id for a in FINGER_ACTUATORS]
        self._open = open_target
        self._lift_z = z0 + LIFT_THRESHOLD
        self._vel = np.zeros(6)
        self.since: float | None = None
        self.rel_speed: float | None = None

    def __call__(self, data: mujoco.MjData) -> None:
        if self.rel_speed is None and data.ctrl[self._fingers[0]] < self._open - 1e-9:
            self.rel_speed = self._relative_speed(data)
        held = False
        if data.ncon and data.xpos[self._obj][2] >= self._lift_z:
            geom = data.contact.geom
            on_obj = (geom == self._obj_geom).any(axis=1)
            held = bool(np.isin(self._pads, geom[on_obj]).all())
        if not held:
            self.since = None
        elif self.since is None:
            self.since = float(data.time)

    def _relative_speed(self, data: mujoco.MjData) -> float:
        m, v = self.model, self._vel
        mujoco.mj_objectVelocity(m, data, mujoco.mjtObj.mjOBJ_SITE, self._grip, v, 0)
        grip = v[3:].copy()
        mujoco.mj_objectVelocity(m, data, mujoco.mjtObj.mjOBJ_BODY, self._obj, v, 0)
        return float(np.linalg.norm(grip - v[3:]))


def pass_episode(case: PassCase, params: MobileManipulatorParams = MOBILE_MANIPULATOR
                 ) -> tuple[Scenario, Plan]:
    """The world with the object where it really is, and the plan timed for the nominal."""
    ox, oy = NOMINAL_OBJECT
    path_y = oy - case.lateral
    plan = straight_grasp_plan(object_x=ox + case.window_shift(params), path_y=path_y,
                               speed=case.speed, params=params)
    actual = (ox + case.offset[0], oy + case.offset[1])
    scenario = table_scenario(actual, path_y=path_y,
                              object_size=(case.width, case.width, HEIGHT), object_mass=case.mass)
    return scenario, plan


def run_pass(case: PassCase, params: MobileManipulatorParams = MOBILE_MANIPULATOR
             ) -> PassOutcome:
    scenario, plan = pass_episode(case, params)
    model = build_world(scenario, params).compile()
    scratch = mujoco.MjData(model)
    mujoco.mj_forward(model, scratch)
    watch = _HoldWatch(model, float(scratch.xpos[model.body(OBJECT_BODY).id][2]),
                       params.arm.finger_opening)
    result = execute(model, scenario, plan, params=params, on_control=watch)
    t_reach = float(plan.t[np.argmax(plan.tau > 0.0)]) - float(plan.t[0])
    grasp_time = None if watch.since is None else watch.since - t_reach
    return PassOutcome(case, result.success, result.failure, grasp_time, watch.rel_speed)
