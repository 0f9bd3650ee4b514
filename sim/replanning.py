"""Online replanning: watch the measured world for what invalidates the plan, and plan again.

A `Replanner` wraps a robot's run-loop controller. Every tick, before the controller acts,
it compares the measured world with what the current plan assumed:

- `object_moved`: before the hand reaches in for it, the measured object is more than
  `object_threshold` (in the plane, or below its planned height) from where it was
  planned, and the target says the rest of the plan no longer takes it there
  (`plan_reaches`: a mobile manipulator's never does; a G1 hand that re-targets the
  measured object does while the plan still brings it in reach);
- `tracking_error`: the measured base is more than `tracking_bound` from the reference;
- `obstacle_on_path`: a box appeared (an `add_obstacle` event, which the robot learns of
  when it happens) and the disc of the robot's footprint swept along the rest of the plan
  hits it (planner/collision.DiscWorld);
- `grasp_failed`: the hand finished the grasp (tau = 1) `grasp_check_delay` ago but the
  object is not held (from the contacts), or the plan's tau has been 1 for
  `grasp_overdue` while the hand never got there; the retry is a replan with the object
  where it now is.

On a deviation the robot **brakes** (it holds its measured pose) until the target says
it stands (`stopped`: a wheeled base below its stop speed, a walker at the double support
that ends its gait) and an object not in the hand moves slower than `settle_speed` (or
`max_brake_time` passed), then the planner runs from the
**measured** state (x, y, theta, v, and the task's tau: 1 once the object is held, else 0,
the arm starting over), with the measured object and every obstacle seen so far. **Latency is
counted in simulated time**: the robot holds still for the planner's wall time, and the
new plan starts that much later (its first waypoint is the state it was planned from, so
the references do not jump). A replan that finds no plan leaves the robot standing and
ends the run with `replan_failed`. At most `max_replans` are made. The run's
simulated-time limit moves with each replan by `added_sim_time` (the braking, the
planning, and the new plan's walk beyond what was left of the old one).

The planner comes in as a function (scenarios/ passes one with a small budget), because
sim/ does not know how a scenario becomes a planning problem.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from models.events import AddObstacle
from models.scene import Box, Scenario, Start
from planner.collision import DiscWorld
from planner.plan import Plan
from sim.event_recording import record_replan


class Replanned(NamedTuple):
    """What a replan function returns: the plan, and the tree's states (N, 5) and parents
    for the recording (empty when there is none)."""

    plan: Plan
    tree_states: np.ndarray
    tree_parents: np.ndarray
    #: why there is no plan when the problem was refused before any search (the
    #: planner's or the walker's message); None when a search ran
    refused: str | None = None


#: (scenario to plan, replan index) -> Replanned; the index varies the planner's seed
PlanFunction = Callable[[Scenario, int], Replanned]


@dataclass(frozen=True)
class ReplanSettings:
    object_threshold: float = 0.02   # m between the measured and the planned object
    tracking_bound: float = 0.30     # m between the measured base and its reference
    grasp_check_delay: float = 0.6   # s after tau = 1 before an unheld object is a failure
    grasp_overdue: float = 3.0       # s after the plan's tau = 1 with the hand not there
    settle_speed: float = 0.02       # m/s: an object out of the hand at rest enough to plan
    max_brake_time: float = 2.0      # s of braking at most
    max_replans: int = 4


class ReplanTarget(Protocol):
    """What the replanner needs of a robot's controller: measured state and a plan switch."""

    footprint_radius: float  # m, with the planner's clearance

    def base_state(self) -> tuple[float, float, float, float]:
        """Measured (x, y, theta, v)."""

    def reference_xy(self, t: float) -> tuple[float, float]:
        """The current plan's base reference at sim time t."""

    def plan_time(self, t: float) -> float:
        """The current plan's own time at sim time t."""

    def achieved_tau(self) -> float: ...

    def planned_tau(self, t: float) -> float:
        """The current plan's tau at sim time t."""

    def reaching(self) -> bool:
        """The hand has begun to reach in for the object (it may touch it from now on)."""

    def object_position(self) -> np.ndarray | None: ...

    def holding(self) -> bool:
        """The object is held (judged from contacts)."""

    def restart_grasp(self) -> None:
        """Open the hand and start the manipulation over (tau back to 0)."""

    def switch_plan(self, plan: Plan, t_start: float) -> None: ...

    def hold(self, t: float) -> None:
        """Brake and stand at the measured pose from sim time t."""

    def stopped(self, t: float) -> bool:
        """Braked enough to plan from the measured state."""

    def plan_reaches(self, obj: np.ndarray, t: float) -> bool:
        """The rest of the current plan still takes the object where it was measured, at
        `obj` (then a moved object is no reason to replan)."""


class Replanner:
    """A run-loop controller that wraps `inner` and replans; see the module docstring."""

    def __init__(self, inner, target: ReplanTarget, scenario: Scenario, plan: Plan,
                 plan_function: PlanFunction, settings: ReplanSettings = ReplanSettings(),
                 recorder: object | None = None):
        self.inner, self.target, self.settings = inner, target, settings
        self.control_dt = inner.control_dt
        self.scenario, self.plan, self.plan_function = scenario, plan, plan_function
        self.recorder = recorder
        obj = scenario.object
        self._planned_object = None if obj is None else np.array(obj.position, dtype=float)
        self._obstacles: list[Box] = list(scenario.obstacles)
        self._new_boxes: list[Box] = []
        self.replans: list[dict] = []
        self._braking: dict | None = None   # the pending replan while the robot brakes
        self._failed = False
        self._tau_done_at: float | None = None    # sim time the hand reached tau = 1
        self._plan_done_at: float | None = None   # ... and the plan did
        self.added_sim_time = 0.0   # s the replans added to the run (its time limit moves)

    # -- the run loop's controller ---------------------------------------------------
    def tick(self, t: float) -> None:
        if self._braking is not None:
            self._continue_braking(t)
        elif not self._failed and len(self.replans) < self.settings.max_replans:
            reason = self._deviation(t)
            if reason is not None:
                self._braking = {"time": t, "reason": reason,
                                 "plan_time": self.target.plan_time(t)}
                self.target.hold(t)
        self.inner.tick(t)

    def after_physics(self) -> None:
        self.inner.after_physics()

    def finished(self, t: float) -> bool:
        return self._braking is None and self.inner.finished(t)

    def failure(self) -> str | None:
        return "replan_failed" if self._failed else self.inner.failure()

    def signals(self, t: float) -> dict[str, float]:
        scalars = self.inner.signals(t)
        scalars["replan/count"] = float(len(self.replans))
        scalars["replan/braking"] = float(self._braking is not None)
        return scalars

    def on_event(self, record: dict) -> None:
        """The robot learns of an appeared box when it appears."""
        if record.get("kind") == "add_obstacle":
            self._new_boxes.append(Box(tuple(record["min"]), tuple(record["max"]),
                                       float(record["height"])))

    # -- watching ----------------------------------------------------------------------
    def _deviation(self, t: float) -> str | None:
        target, s = self.target, self.settings
        if self._new_boxes:
            boxes, self._new_boxes = self._new_boxes, []
            self._obstacles += boxes
            if self._blocks_remaining_path(boxes, t):
                return "obstacle_on_path"
        tau = target.achieved_tau()
        obj = target.object_position()
        if obj is not None and self._planned_object is not None and not target.reaching():
            planned = self._planned_object
            off = math.hypot(*(obj[:2] - planned[:2]))
            if off > s.object_threshold or obj[2] < planned[2] - s.object_threshold:
                if not target.plan_reaches(obj, t):
                    return "object_moved"
        if self._planned_object is not None and self._grasp_failed(t, tau):
            return "grasp_failed"
        x, y, _, _ = target.base_state()
        rx, ry = target.reference_xy(t)
        if math.hypot(x - rx, y - ry) > s.tracking_bound:
            return "tracking_error"
        return None

    def _grasp_failed(self, t: float, tau: float) -> bool:
        """The hand closed (tau = 1) a while ago and holds nothing, or the plan's grasp
        ended long ago and the hand never got there."""
        s = self.settings
        if tau >= 1.0:
            if self._tau_done_at is None:
                self._tau_done_at = t
            return t - self._tau_done_at >= s.grasp_check_delay and not self.target.holding()
        if self.target.planned_tau(t) >= 1.0:
            if self._plan_done_at is None:
                self._plan_done_at = t
            return t - self._plan_done_at >= s.grasp_overdue
        return False

    def _blocks_remaining_path(self, boxes: list[Box], t: float) -> bool:
        plan = self.plan
        rest = plan.t >= self.target.plan_time(t) - 1e-9
        x, y, _, _ = self.target.base_state()
        xy = np.concatenate([[[x, y]], np.column_stack([plan.x[rest], plan.y[rest]])])
        rows = np.array([(*b.min, *b.max) for b in boxes], dtype=float)
        world = DiscWorld((-np.inf, np.inf, -np.inf, np.inf), rows,
                          self.target.footprint_radius)
        if len(xy) < 2:
            return not bool(world.points_free(xy).all())
        return not bool(world.segments_free(xy[:-1], xy[1:]).all())

    # -- replanning --------------------------------------------------------------------
    def _continue_braking(self, t: float) -> None:
        pending, target, s = self._braking, self.target, self.settings
        x, y, theta, v = target.base_state()
        still = target.stopped(t)
        settling = self._object_settling(pending)
        if (not still or settling) and t - pending["time"] < s.max_brake_time:
            return
        self._braking = None
        held = target.holding()
        if pending["reason"] == "grasp_failed" or (not held and target.achieved_tau() > 0.0):
            target.restart_grasp()
        self._tau_done_at = self._plan_done_at = None
        tau = 1.0 if held else 0.0
        left = max(0.0, float(self.plan.t[-1]) - pending["plan_time"])
        scenario = self._measured_scenario((x, y, theta, max(v, 0.0)), held)
        wall, cpu = time.perf_counter(), time.process_time()
        replanned = self.plan_function(scenario, len(self.replans))
        latency, cpu = time.perf_counter() - wall, time.process_time() - cpu
        plan = replanned.plan
        if plan.found and held:
            plan.tau = np.ones_like(plan.tau)  # the task stays done: the object is held
        record = {"time": pending["time"], "reason": pending["reason"],
                  "brake_time_s": t - pending["time"], "planning_time_s": latency,
                  "planning_cpu_s": cpu,  # this process's CPU: wall time less the waits
                  "found": plan.found, "cost": plan.cost if plan.found else None,
                  "old_plan_left_s": left,  # what the replaced plan had left to run
                  "start": [x, y, theta, v, tau], "resume_time": t + latency,
                  "iterations": plan.iterations, "refused": replanned.refused,
                  "first_solution_time_s": (plan.first_solution_time_s if plan.found
                                            and math.isfinite(plan.first_solution_time_s)
                                            else None)}
        self.replans.append(record)
        if self.recorder is not None:
            record_replan(self.recorder, len(self.replans) - 1, record, plan,
                          replanned.tree_states, replanned.tree_parents)
        if not plan.found:
            self._failed = True  # the robot stands where it braked
            return
        self.added_sim_time += max(0.0, t + latency - pending["time"] + plan.duration - left)
        self.plan, self.scenario = plan, scenario
        obj = target.object_position()
        if obj is not None and not held:
            self._planned_object = obj.copy()
        elif held:
            self._planned_object = None  # nothing left to watch on the object
        target.switch_plan(plan, t + latency)

    def _object_settling(self, pending: dict) -> bool:
        """An object not in the hand still moves (it slipped out and falls, or was just
        put down): planning for where it is this tick would only see it move again."""
        obj = self.target.object_position()
        last, pending["object"] = pending.get("object"), obj
        if obj is None or self.target.holding():
            return False
        if last is None:
            return True  # one more tick to see whether it moves
        step = float(np.linalg.norm(obj - last))
        return step > self.settings.settle_speed * self.control_dt

    def _measured_scenario(self, state: tuple[float, float, float, float],
                           held: bool) -> Scenario:
        """The scenario as measured now: start at the robot, the object where it is, every
        obstacle seen; once the object is held, only the drive to the goal is left."""
        s = self.scenario
        start = Start(*state)
        obstacles = tuple(self._obstacles)
        if held or s.object is None:
            return dataclasses.replace(s, start=start, obstacles=obstacles, object=None,
                                       goal=dataclasses.replace(s.goal, tau=0.0), events=())
        obj = dataclasses.replace(s.object, position=tuple(
            float(v) for v in self.target.object_position()))
        return dataclasses.replace(s, start=start, obstacles=obstacles, object=obj, events=())


def added_boxes(scenario: Scenario) -> list[Box]:
    """The boxes the scenario's add_obstacle events put up (for tests and campaigns)."""
    return [Box(e.min, e.max, e.height) for e in scenario.events if isinstance(e, AddObstacle)]
