"""From a scenario and its robot's registration (sim/robot.py) to a P-Search* problem,
and a plan.

This is where robot parameters meet the planner, which never imports models/ itself:
the registration hands over the footprint, the base limits and how the robot
manipulates; the primitives are built here the same way for every robot.
"""

from __future__ import annotations

import sys

import numpy as np

from models.scene import Scenario, UnsupportedScene
from planner.collision import DiscWorld
from planner.goal import PoseGoal
from planner.image_space import ImageSpace
from planner.plan import Plan
from planner.primitive import Primitive
from planner.primitives.manipulation import Manipulation
from planner.primitives.manipulation_task import ManipulationTask
from planner.primitives.unicycle import UnicycleLimits, UnicycleLocomotion
from planner.psearch import BiasSampler, Problem, PSearch, SearchResult, SearchSettings
from scenarios.schema import ScenarioError
from sim.robot import Locomotion, get_robot

CLEARANCE = 0.03          # the clearance delta added to the footprint, metres
THETA_WEIGHT = 0.6        # metres per radian in the locomotion metric
SPEED_WEIGHT = 1.0        # metres per m/s
TAU_WEIGHT = 0.3          # metres per unit of task completion
PLAN_DT = 0.05            # seconds between the plan's waypoints
GOAL_SHARE = 0.5          # plans end within this share of the judged goal tolerance,
#                           leaving the rest to the controllers' tracking error


def robot_model(scenario: Scenario) -> Locomotion:
    """The planner's view of the scenario's robot's base."""
    return get_robot(scenario.robot).locomotion()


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
                  iterations_after_solution: int | None = None,
                  ) -> tuple[Problem, SearchSettings]:
    """The P-Search* problem of a scenario; bad geometry raises ScenarioError. The
    keywords override the scenario's planner settings (None: keep them)."""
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
    primitives: list[Primitive] = [UnicycleLocomotion(loco_space, lim, name=robot.name,
                                                      sheets=sheets,
                                                      turn_in_place=robot.turn_in_place)]
    bias = []
    if manipulating:
        try:
            manipulation, share = _manipulation_primitive(scenario, world, mode, lim)
        except UnsupportedScene as err:
            raise ScenarioError(file, err.key, err.reason) from None
        primitives.append(manipulation)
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
        goal_bias=0.1, neighbours="k_nearest", mode=mode,
        iterations_after_solution=iterations_after_solution)
    return Problem(start, primitives, goal, bias), settings


def _manipulation_primitive(scenario: Scenario, world: DiscWorld, mode: str,
                            lim: UnicycleLimits) -> tuple[Manipulation, float]:
    """The robot's manipulation of the scenario's object, and the share of locomotion
    samples drawn where it may start; UnsupportedScene for an object it cannot take."""
    robot = get_robot(scenario.robot)
    if robot.manipulation is None:
        raise UnsupportedScene("goal.tau", f"the robot {robot.name} cannot manipulate")
    recipe = robot.manipulation(scenario)
    obj, m = scenario.object, recipe.timing
    support = scenario.support
    others = [(*b.min, *b.max) for b in scenario.obstacles if b is not support]
    task = ManipulationTask(obj.position, recipe.arm, m.duration, m.max_base_speed,
                            m.engage_tau, m.reach_margin, lim.max_turn_rate, m.min_turn_radius,
                            sequential=(mode == "sequential"),
                            arm_obstacles=np.array(others, dtype=float).reshape(-1, 4),
                            balance=recipe.balance)
    if recipe.min_reach is not None and task.reach <= recipe.min_reach:
        raise UnsupportedScene("object.position", f"at height {obj.position[2]} m the "
                               "object is out of the arm's reach")
    ox, oy = obj.position[0], obj.position[1]
    r = task.reach + float(np.hypot(*recipe.arm.mount_xy))
    space = ImageSpace("manipulation [x y tau]", (0, 1, 4),
                       np.array([(ox - r, ox + r), (oy - r, oy + r), (0.0, 1.0)]), world,
                       weights=np.array([1.0, 1.0, TAU_WEIGHT]))
    manipulation = Manipulation(space, task, sampling_share=recipe.sampling_share,
                                entry_stop_share=recipe.entry_stop_share,
                                toward=(scenario.goal.x, scenario.goal.y))
    return manipulation, recipe.object_bias


def plan_scenario(scenario: Scenario, seed: int | None = None, mode: str | None = None,
                  **overrides: float | None) -> tuple[Plan, SearchResult]:
    """Plan a scenario with P-Search*; the plan holds timed waypoints every PLAN_DT."""
    problem, settings = build_problem(scenario, seed=seed, mode=mode, **overrides)
    result = PSearch(problem, settings).solve()
    if result.stopped_by == "time_limit":
        print(f"warning: {scenario.name}: the planner's time limit {settings.time_limit} s cut "
              f"the search at iteration {result.iterations} of {settings.max_iterations}; this "
              "plan depends on the machine's speed", file=sys.stderr)
    return result.to_plan(PLAN_DT, mode=settings.mode), result
