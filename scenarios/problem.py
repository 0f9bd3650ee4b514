"""From a scenario and the robot's data in models/ to a P-Search* problem, and a plan.

This is the one place where robot parameters meet the planner, which never imports
models/ itself: the footprint, the base limits and the arm's kinematics are handed to
the primitives here.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from planner.collision import DiscWorld
from planner.goal import PoseGoal
from planner.image_space import ImageSpace
from planner.plan import Plan
from planner.primitive import Primitive
from planner.primitives.arm_kinematics import ArmModel
from planner.primitives.humanoid_arms import HumanoidArms
from planner.primitives.manipulation import Manipulation, ManipulationTask
from planner.primitives.serial_arm import SerialArm
from planner.primitives.unicycle import UnicycleLimits, UnicycleLocomotion
from planner.psearch import BiasSampler, Problem, PSearch, SearchResult, SearchSettings
from planner.zmp import BalanceCheck, SupportPolygon
from scenarios.schema import Scenario, ScenarioError

CLEARANCE = 0.03          # the clearance delta added to the footprint, metres
THETA_WEIGHT = 0.6        # metres per radian in the locomotion metric
SPEED_WEIGHT = 1.0        # metres per m/s
TAU_WEIGHT = 0.3          # metres per unit of task completion
PLAN_DT = 0.05            # seconds between the plan's waypoints
GOAL_SHARE = 0.5          # plans end within this share of the judged goal tolerance,
#                           leaving the rest to the controllers' tracking error
OBJECT_BIAS = 0.15        # share of locomotion samples drawn where manipulation may start
HUMANOID_OBJECT_BIAS = 0.3  # (a walker's reach band beside a table is narrower)


@dataclass(frozen=True)
class RobotModel:
    """What the planner needs to know about a robot."""

    locomotion_name: str
    footprint_radius: float
    limits: UnicycleLimits
    turn_in_place: bool = False


def mobile_manipulator_model(params: MobileManipulatorParams = MOBILE_MANIPULATOR) -> RobotModel:
    b = params.base
    return RobotModel("locomotion", b.radius,
                      UnicycleLimits(b.max_speed, b.max_accel, b.max_turn_rate, b.min_turn_radius))


HUMANOID_MANIPULATION_SHARE = 0.6
HUMANOID_PLANNING_RADIUS = 0.2  # m: the walker turns on the spot, Dubins arcs need R > 0


def humanoid_model() -> RobotModel:
    from models.g1_params import G1_WALK

    radius = max(G1_WALK.min_turn_radius, HUMANOID_PLANNING_RADIUS)
    return RobotModel("walking", G1_WALK.footprint_radius,
                      UnicycleLimits(G1_WALK.max_speed, G1_WALK.max_accel, G1_WALK.max_turn_rate,
                                     radius), turn_in_place=G1_WALK.min_turn_radius == 0.0)


def arm_model(params: MobileManipulatorParams = MOBILE_MANIPULATOR) -> ArmModel:
    a = params.arm
    return ArmModel(a.mount_xy, a.shoulder_height, a.upper_arm, a.forearm, a.hand,
                    a.joint_limits)


def robot_model(scenario: Scenario) -> RobotModel:
    return mobile_manipulator_model() if scenario.robot == "mobile_manipulator" \
        else humanoid_model()


def obstacle_boxes(scenario: Scenario) -> np.ndarray:
    """Planar boxes (xmin, ymin, xmax, ymax): the obstacles, tables included, and an
    object standing on the floor (the robot must not drive over it)."""
    rows = [(*b.min, *b.max) for b in scenario.obstacles]
    obj = scenario.object
    if obj is not None and scenario.support is None:
        (x, y, _), (sx, sy, _) = obj.position, obj.size
        rows.append((x - sx / 2, y - sy / 2, x + sx / 2, y + sy / 2))
    return np.array(rows, dtype=float).reshape(-1, 4)


def build_problem(scenario: Scenario, seed: int | None = None, mode: str | None = None,
                  time_limit: float | None = None, max_iterations: int | None = None,
                  ) -> tuple[Problem, SearchSettings]:
    """The P-Search* problem of a scenario; bad geometry raises ScenarioError."""
    file = scenario.path or scenario.name
    mode = mode or scenario.planner.mode
    robot = robot_model(scenario)
    ws = scenario.workspace
    world = DiscWorld((ws.x[0], ws.x[1], ws.y[0], ws.y[1]), obstacle_boxes(scenario),
                      robot.footprint_radius + CLEARANCE)
    for key, point in (("start", scenario.start), ("goal", scenario.goal)):
        if not world.points_free(np.array([[point.x, point.y]]))[0]:
            raise ScenarioError(file, key, f"({point.x}, {point.y}) lies inside an obstacle "
                                f"inflated by the robot's footprint {robot.footprint_radius} m "
                                f"plus the clearance {CLEARANCE} m")
    manipulating = scenario.goal.tau == 1.0
    sheets = (0.0, 1.0) if manipulating else (0.0,)
    lim = robot.limits
    loco_space = ImageSpace(
        "locomotion [x y theta v]", (0, 1, 2, 3),
        np.array([ws.x, ws.y, (-np.pi, np.pi), (0.0, lim.max_speed)]), world,
        weights=np.array([1.0, 1.0, THETA_WEIGHT, SPEED_WEIGHT]))
    primitives: list[Primitive] = [UnicycleLocomotion(loco_space, lim, name=robot.locomotion_name,
                                                      sheets=sheets,
                                                      turn_in_place=robot.turn_in_place)]
    bias = []
    if manipulating:
        manipulation = _manipulation_primitive(scenario, world, mode, lim, file)
        manipulation.toward = (scenario.goal.x, scenario.goal.y)
        primitives.append(manipulation)
        share = HUMANOID_OBJECT_BIAS if scenario.robot == "humanoid" else OBJECT_BIAS
        bias.append(BiasSampler(0, share, manipulation.entry_sample))
    start = np.array([scenario.start.x, scenario.start.y, scenario.start.theta,
                      scenario.start.v, 0.0])
    if start[3] > lim.max_speed:
        raise ScenarioError(file, "start.v", f"exceeds the robot's top speed {lim.max_speed} m/s")
    g = scenario.goal
    goal = PoseGoal(g.x, g.y, g.tau, GOAL_SHARE * g.tolerance, theta=g.theta, primitive=0)
    settings = SearchSettings(
        seed=scenario.planner.seed if seed is None else seed,
        time_limit=scenario.planner.time_limit if time_limit is None else time_limit,
        max_iterations=scenario.planner.max_iterations if max_iterations is None
        else max_iterations,
        goal_bias=0.1, neighbours="k_nearest", mode=mode)
    return Problem(start, primitives, goal, bias), settings


def _manipulation_primitive(scenario: Scenario, world: DiscWorld, mode: str,
                            lim: UnicycleLimits, file: str) -> Manipulation:
    if scenario.robot == "humanoid":
        return _humanoid_manipulation(scenario, world, mode, lim, file)
    params = MOBILE_MANIPULATOR
    obj = scenario.object
    arm = arm_model(params)
    if max(obj.size[0], obj.size[1]) > 2 * params.arm.finger_opening:
        raise ScenarioError(file, "object.size", "unsupported object: wider than the gripper "
                            f"opens ({2 * params.arm.finger_opening:.3f} m)")
    if obj.mass > 0.5:
        raise ScenarioError(file, "object.mass", "unsupported object: heavier than the arm "
                            "lifts (0.5 kg)")
    m = params.manipulation
    support = scenario.support
    others = [(*b.min, *b.max) for b in scenario.obstacles if b is not support]
    task = ManipulationTask(obj.position, arm, m.duration, m.max_base_speed, m.engage_tau,
                            m.reach_margin, lim.max_turn_rate, m.min_turn_radius,
                            sequential=(mode == "sequential"),
                            arm_obstacles=np.array(others, dtype=float).reshape(-1, 4))
    if task.reach <= params.base.radius:
        raise ScenarioError(file, "object.position", f"at height {obj.position[2]} m the "
                            "object is out of the arm's reach")
    ox, oy = obj.position[0], obj.position[1]
    r = task.reach + float(np.hypot(*arm.mount_xy))
    space = ImageSpace("manipulation [x y tau]", (0, 1, 4),
                       np.array([(ox - r, ox + r), (oy - r, oy + r), (0.0, 1.0)]), world,
                       weights=np.array([1.0, 1.0, TAU_WEIGHT]))
    return Manipulation(space, task)


@lru_cache(maxsize=4)
def humanoid_arms(height: float) -> HumanoidArms:
    """Both G1 arms from the URDF, with reach grids solved at the object's height."""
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
    return HumanoidArms(left, right, height, (stow_l, stow_r))


def _humanoid_manipulation(scenario: Scenario, world: DiscWorld, mode: str,
                           lim: UnicycleLimits, file: str) -> Manipulation:
    from models.g1_arm import G1_MANIPULATION as m
    from models.g1_arm import arm_data
    from models.g1_params import G1_WALK

    obj = scenario.object
    support = scenario.support
    surface = support.height if support is not None else 0.0
    if not m.min_surface <= surface <= m.max_surface:
        raise ScenarioError(file, "object.position", "unsupported object for the humanoid: "
                            f"it stands on a surface {surface:.2f} m high, outside "
                            f"{m.min_surface}-{m.max_surface} m")
    if obj.mass > m.max_object_mass:
        raise ScenarioError(file, "object.mass", f"unsupported object: heavier than "
                            f"{m.max_object_mass} kg")
    arms = humanoid_arms(float(obj.position[2]))
    walk = G1_WALK
    balance = BalanceCheck(
        arms, arm_data("left").robot_mass, walk.com_height, obj.mass, np.array(obj.position),
        SupportPolygon(walk.foot_length, walk.foot_width, walk.feet_spacing, m.zmp_margin),
        m.engage_tau, m.close_tau, m.lift_height)
    others = [(*b.min, *b.max) for b in scenario.obstacles if b is not support]
    task = ManipulationTask(obj.position, arms, m.duration, m.max_base_speed, m.engage_tau,
                            m.reach_margin, lim.max_turn_rate, m.min_turn_radius,
                            sequential=(mode == "sequential"),
                            arm_obstacles=np.array(others, dtype=float).reshape(-1, 4),
                            balance=balance)
    ox, oy = obj.position[0], obj.position[1]
    r = task.reach
    space = ImageSpace("manipulation [x y tau]", (0, 1, 4),
                       np.array([(ox - r, ox + r), (oy - r, oy + r), (0.0, 1.0)]), world,
                       weights=np.array([1.0, 1.0, TAU_WEIGHT]))
    manipulation = Manipulation(space, task)
    # the reach window of a walking humanoid is narrow: give the arm more of the rounds
    manipulation.sampling_share = HUMANOID_MANIPULATION_SHARE
    manipulation.entry_stop_share = 0.5  # a walker's reach window is short: stop more often
    return manipulation


def plan_scenario(scenario: Scenario, seed: int | None = None, mode: str | None = None,
                  **overrides: float) -> tuple[Plan, SearchResult]:
    """Plan a scenario with P-Search*; the plan holds timed waypoints every PLAN_DT."""
    problem, settings = build_problem(scenario, seed=seed, mode=mode, **overrides)
    result = PSearch(problem, settings).solve()
    if result.stopped_by == "time_limit":
        print(f"warning: {scenario.name}: the planner's time limit {settings.time_limit} s cut "
              f"the search at iteration {result.iterations} of {settings.max_iterations}; this "
              "plan depends on the machine's speed", file=sys.stderr)
    return result.to_plan(PLAN_DT, mode=settings.mode), result
