"""The Unitree G1 humanoid registered as a robot: a ZMP walker with a reaching arm.

Parameters and the MuJoCo model are in models/g1*.py, the controllers in controllers/
(wired together in controllers/humanoid.py), the judge in sim/humanoid_metrics.py; this
module hands them to the stack. placo and the URDF load only when a run needs them.
"""

from __future__ import annotations

from functools import lru_cache

import mujoco
import numpy as np

from models.g1 import FEET, HAND_SITES, HANDS, PELVIS, TORSO
from models.g1_params import G1_WALK
from models.g1_world import build_humanoid_world
from models.scene import Scenario, UnsupportedScene
from models.world import OBJECT_BODY
from planner.plan import Plan
from planner.primitives.humanoid_arms import HumanoidArms
from planner.primitives.serial_arm import SerialArm
from planner.primitives.unicycle import UnicycleLimits
from planner.zmp import BalanceCheck, SupportPolygon
from sim.humanoid_metrics import judge_humanoid, object_held, object_off_start, pelvis_pose
from sim.metrics import RunMonitor
from sim.result import ExecutionResult
from sim.robot import Locomotion, ManipulationRecipe, PlanRefused, Robot
from sim.run_loop import LoopOutcome

PLANNING_RADIUS = 0.2     # m: the walker turns on the spot, Dubins arcs need R > 0
MANIPULATION_SHARE = 0.6  # the reach window of a walker is narrow: more rounds to the arm
ENTRY_STOP_SHARE = 0.5    # ... and its entry samples stand still more often
OBJECT_BIAS = 0.3         # (a walker's reach band beside a table is narrower)
SIM_MARGIN = 20.0         # s of simulated time beyond the walk before "timeout"
WALL_TIMEOUT = 600.0      # s of wall clock before the run is abandoned as "timeout"
GRID_QUANTUM = 0.005      # m of grip height between the arms' reach grids (each takes
#                           seconds to solve; the grids' cells are 2 cm wide)


def locomotion() -> Locomotion:
    radius = max(G1_WALK.min_turn_radius, PLANNING_RADIUS)
    return Locomotion("walking", G1_WALK.footprint_radius,
                      UnicycleLimits(G1_WALK.max_speed, G1_WALK.max_accel, G1_WALK.max_turn_rate,
                                     radius), turn_in_place=G1_WALK.min_turn_radius == 0.0)


@lru_cache(maxsize=4)
def humanoid_arms(height: float, grip_height: float | None = None) -> HumanoidArms:
    """Both G1 arms from the URDF for an object at `height`, with reach grids solved at
    `grip_height` (default: `height`), where the hand's grip point stops on it."""
    from models.g1_arm import ARM_POSTURE, PELVIS_HEIGHT, arm_data, transform

    def serial(side: str) -> tuple[SerialArm, np.ndarray]:
        a = arm_data(side)
        base = np.eye(4)
        base[2, 3] = PELVIS_HEIGHT
        rest = np.array([ARM_POSTURE[j.name] for j in a.joints])
        arm = SerialArm(
            mount=base @ a.mount, origins=np.array([transform(j.xyz, j.rpy) for j in a.joints]),
            axes=np.array([j.axis for j in a.joints], dtype=float),
            limits=np.array([j.limits for j in a.joints]),
            masses=np.array([j.link_mass for j in a.joints]),
            coms=np.array([j.link_com for j in a.joints]), hand=np.array(a.hand_offset),
            hand_mass=a.hand_mass, hand_com=np.array(a.hand_com), rest=rest)
        return arm, rest

    (left, stow_l), (right, stow_r) = serial("left"), serial("right")
    return HumanoidArms(left, right, height, (stow_l, stow_r), grip_height=grip_height)


def _quantized(height: float) -> float:
    return round(round(height / GRID_QUANTUM) * GRID_QUANTUM, 6)


def manipulation(scenario: Scenario) -> ManipulationRecipe:
    from models.g1_arm import G1_MANIPULATION as m
    from models.g1_arm import arm_data

    obj = scenario.object
    support = scenario.support
    surface = support.height if support is not None else 0.0
    if not m.min_surface <= surface <= m.max_surface:
        raise UnsupportedScene("object.position", "unsupported object for the humanoid: "
                               f"it stands on a surface {surface:.2f} m high, outside "
                               f"{m.min_surface}-{m.max_surface} m")
    if obj.mass > m.max_object_mass:
        raise UnsupportedScene("object.mass", f"unsupported object: heavier than "
                               f"{m.max_object_mass} kg")
    # the hand comes down onto the object's top: its grip point stops hand_depth above
    # it, which is where the arm must reach (the hand controller's own reach check).
    # Grids are solved once per GRID_QUANTUM of that height: a replan's measured box
    # stands a fraction of a millimetre off the planned one
    z = float(obj.position[2])
    grip_height = z + obj.size[2] / 2 + m.hand_depth
    arms = humanoid_arms(_quantized(grip_height)).for_object_at(z)
    walk = G1_WALK
    balance = BalanceCheck(
        arms, arm_data("left").robot_mass, walk.com_height, obj.mass, np.array(obj.position),
        SupportPolygon(walk.foot_length, walk.foot_width, walk.feet_spacing, m.zmp_margin),
        m.engage_tau, m.close_tau, m.lift_height)
    return ManipulationRecipe(arms, m, balance=balance, sampling_share=MANIPULATION_SHARE,
                              entry_stop_share=ENTRY_STOP_SHARE, object_bias=OBJECT_BIAS)


class HumanoidJudge:
    """Pelvis at the goal and the object held off its start (sim/humanoid_metrics.py)."""

    def __init__(self, scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData,
                 controller):
        self.scenario, self.model, self.data, self.controller = scenario, model, data, controller
        self._obj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        self._table = scenario.support

    def holds(self) -> bool:
        s, data = self.scenario, self.data
        pose = pelvis_pose(self.model, data)
        if not np.hypot(pose[0] - s.goal.x, pose[1] - s.goal.y) <= s.goal.tolerance:
            return False
        if not s.manipulates:
            return True
        initial = self.controller.object_initial
        return (object_held(data, self.controller.grasp)
                and object_off_start(self._table, initial, data.xpos[self._obj]))

    def verdict(self, monitor: RunMonitor, outcome: LoopOutcome) -> ExecutionResult:
        c = self.controller
        return judge_humanoid(self.scenario, self.model, self.data, monitor,
                              outcome.failure == "fell", outcome.timed_out,
                              outcome.wall_time_s, object_initial=c.object_initial,
                              grasp=c.grasp)


def controller(model: mujoco.MjModel, data: mujoco.MjData, scenario: Scenario, plan: Plan,
               **options):
    from controllers.humanoid import HumanoidController

    return HumanoidController(model, data, plan, manipulate=scenario.manipulates, **options)


def check_plan(plan: Plan, params=G1_WALK) -> None:
    from controllers.zmp_walker import PlanNotWalkable, check_walkable

    try:
        check_walkable(plan, params)
    except PlanNotWalkable as err:
        raise PlanRefused(str(err)) from None


def replanner(model: mujoco.MjModel, data: mujoco.MjData, scenario: Scenario, plan: Plan,
              controller, plan_function, recorder=None):
    """Online replanning for the G1 (sim/robots/humanoid_replan.py)."""
    from sim.robots.humanoid_replan import humanoid_replanner

    return humanoid_replanner(model, data, scenario, plan, controller, plan_function, recorder)


def walk_overlay(recorder, controller):
    """The walk drawn into a recording: footsteps, CoM, ZMP, DCM, support polygon."""
    from sim.walk_recording import WalkRecording

    return WalkRecording(recorder, controller.walker, controller.params)


def recorded_bodies(model: mujoco.MjModel) -> list[tuple[str, str, int]]:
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


ROBOT = Robot(
    name="humanoid", root_body=PELVIS, locomotion=locomotion,
    build_world=build_humanoid_world, controller=controller, judge=HumanoidJudge,
    manipulation=manipulation, check_plan=check_plan, recorded_bodies=recorded_bodies,
    recording_overlay=walk_overlay,
    wall_timeout=WALL_TIMEOUT, sim_margin=SIM_MARGIN, hands=tuple(HANDS.values()),
    replanner=replanner)
