"""Admissible time bounds for informed search (planner/informed.py): g_lb(z), a lower
bound on the time from the start to a state z, and h_lb(z), on the time from z to the
goal, for time-cost plans over the locomotion and manipulation image spaces. Both are
built from what every plan must do:

- drive at least the free path length (planner/geodesic.py), no faster than the top
  speed, with the speed changes the acceleration limit allows
  (`speed_profile.least_run_time`);
- pass within reach of the object before tau can rise (the manipulation's trigger
  holds only there), so a state before the task must still detour by the object and a
  state after it has detoured already;
- spend the manipulation time still owed by tau, (1 - tau) times the task's duration:
  in sequential mode standing still, so it adds to the driving time; in parallel mode
  at most at the trim speed, so it overlaps the driving but every second of it covers
  at most trim-speed metres: time >= owed + (distance - trim * owed) / top speed.

The formulas are compiled once (`_sheet_bounds`); `time_bounds_kernel` applies them to
arrays of states and `first_admitted` to a sampler's batch, which it judges in one call,
path lengths included. `time_bounds` builds a problem's bounds, where it has them.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from planner.collision import DiscWorld
from planner.geodesic import BANK, GeodesicDistance, PathLengths, source_length
from planner.goal import GoalRegion, PoseGoal
from planner.primitive import EPS, Primitive
from planner.primitives.manipulation import Manipulation
from planner.primitives.speed_profile import least_run_time
from planner.primitives.unicycle import UnicycleLocomotion
from planner.state import TAU, XY, V, X, Y

#: the path lengths' sources in a `TimeBounds.lengths` bank
FROM_START, TO_GOAL, TO_OBJECT = 0, 1, 2
#: the numba type of `TimeBounds.terms`
TERMS = "UniTuple(float64, 10)"
#: the one "sheet" of bounds on states whose tau is given: NaN, where it is open
NO_SHEETS = np.full(1, np.nan)


@dataclass(frozen=True)
class TaskBounds:
    """What the bounds need from the manipulation: where the base must pass (a disc
    around the object) and how long the task takes, at what base speed."""

    object_xy: tuple[float, float]
    radius: float        # the base's centre is this near the object when tau rises
    duration: float      # s for tau 0 -> 1 at the full rate
    trim_speed: float    # the base's top speed while manipulating (0: sequential)

    @classmethod
    def of(cls, manipulation: Manipulation) -> TaskBounds:
        task = manipulation.task
        mount = math.hypot(*task.arm.mount_xy)
        trim = 0.0 if task.sequential else task.max_base_speed
        return cls((task.object_position[0], task.object_position[1]), task.reach + mount,
                   task.duration, trim)


@dataclass(frozen=True)
class TimeBounds:
    """Admissible bounds on the time from the start to a state and from a state to the
    goal. States are (N, 5); a NaN speed means "any speed" (a sample whose image space
    leaves the speed open), bounded by distance over top speed alone."""

    start: np.ndarray
    goal_xy: tuple[float, float]
    goal_tolerance: float
    goal_tau: float
    top_speed: float
    accel: float
    task: TaskBounds | None
    #: lower bounds on the free path length from points to the start, to the goal and
    #: to the object (planner/geodesic.py); None: the straight line
    from_start: GeodesicDistance | None = None
    to_goal: GeodesicDistance | None = None
    to_object: GeodesicDistance | None = None

    def cost_to_come(self, states: np.ndarray) -> np.ndarray:
        """Lower bound on the time from the start to each state."""
        return self._bounds(states, NO_SHEETS)[:, 0, 0]

    def cost_to_go(self, states: np.ndarray) -> np.ndarray:
        """Lower bound on the time from each state to the goal."""
        return self._bounds(states, NO_SHEETS)[:, 0, 1]

    def bounds_of(self, z: np.ndarray) -> tuple[float, float]:
        """`cost_to_come` and `cost_to_go` of one state (5,), float64 (asked of every
        new node: the kernel straight away)."""
        come, go = time_bounds_kernel(z[None], NO_SHEETS, self.lengths.bank,
                                      self.task is not None, self.terms)[0, 0].tolist()
        return come, go

    def through(self, states: np.ndarray) -> np.ndarray:
        """Lower bound on the cost of any plan through each state."""
        return self.through_sheets(states, NO_SHEETS)[:, 0]

    def through_sheets(self, states: np.ndarray, sheets: np.ndarray) -> np.ndarray:
        """(N, S) `through` of each state (N, 5), where its tau is open (NaN) with tau
        set to each of `sheets` (S,) in turn (the same S bounds where it is not)."""
        b = self._bounds(states, sheets)
        return b[:, :, 0] + b[:, :, 1]

    def _bounds(self, states: np.ndarray, sheets: np.ndarray) -> np.ndarray:
        """(N, S, 2) the bounds from the start to each state and from it to the goal on
        each sheet (`time_bounds_kernel`)."""
        s = np.atleast_2d(np.asarray(states, dtype=float))
        return time_bounds_kernel(s, sheets, self.lengths.bank, self.task is not None,
                                  self.terms)

    @functools.cached_property
    def lengths(self) -> PathLengths:
        """The path lengths to the start, the goal and (with a task) the object."""
        sources = [(self.start[XY], self.from_start), (self.goal_xy, self.to_goal)]
        if self.task is not None:
            sources.append((self.task.object_xy, self.to_object))
        return PathLengths(sources)

    @functools.cached_property
    def terms(self) -> tuple[float, ...]:
        """The bounds' constants as `_sheet_bounds` takes them: the start's speed, the
        goal's tolerance and tau, the top speed and acceleration, and (0 without a task)
        the object disc's radius, the task's duration, the trim speed, and the start's
        and the goal's least path lengths into the disc."""
        task = self.task
        head = (self.start[V], self.goal_tolerance, self.goal_tau, self.top_speed, self.accel)
        if task is None:
            return tuple(map(float, head + (0.0,) * 5))
        ends = np.array([self.start[XY], self.goal_xy], dtype=float)
        discs = np.maximum(self.lengths(ends)[TO_OBJECT] - task.radius, 0.0)
        return tuple(map(float, head + (task.radius, task.duration, task.trim_speed, *discs)))


@njit("float64(float64, float64, float64, float64, float64)", cache=True)
def _run(length: float, v0: float, v1: float, top: float, accel: float) -> float:
    """Least driving time over `length` from speed v0 to v1 (NaN: any speed)."""
    if math.isnan(v0) or math.isnan(v1):
        return length / top
    return least_run_time(length, v0, v1, top, accel)


@njit("float64(float64, float64, float64, float64, float64, float64, float64)", cache=True)
def _with_task(length: float, v0: float, v1: float, owed: float, top: float, accel: float,
               trim: float) -> float:
    """Least time to drive `length` and manipulate for `owed` seconds meanwhile."""
    run = _run(length, v0, v1, top, accel)
    if trim <= 0.0:
        return run + owed  # standing still while manipulating
    return max(run, owed + max(length - trim * owed, 0.0) / top)


@njit(f"UniTuple(float64, 2)(float64, float64, float64, float64, float64, boolean, {TERMS})",
      cache=True)
def _sheet_bounds(v: float, tau: float, from_start: float, to_goal: float,
                  to_object: float, task: bool, terms: tuple) -> tuple[float, float]:
    """Cost-to-come and cost-to-go of a state of speed v at tau, from its path lengths
    to the start, the goal and the object (unused without a task); `terms` are
    `TimeBounds.terms` (see the module docstring for the terms)."""
    start_v, goal_tolerance, goal_tau, top, accel, radius, duration, trim, start_disc, \
        goal_disc = terms
    come = from_start
    go = max(to_goal - goal_tolerance, 0.0)
    if not task:
        return _run(come, start_v, v, top, accel), _run(go, v, 0.0, top, accel)
    disc = max(to_object - radius, 0.0)
    if tau >= 1.0:  # done: it detoured by the object
        come = max(come, start_disc + disc)
    if tau <= 0.0:  # not begun: it must detour by it
        go = max(go, disc + max(goal_disc - goal_tolerance, 0.0))
    owed = max(goal_tau - tau, 0.0) * duration
    return (_with_task(come, start_v, v, tau * duration, top, accel, trim),
            _with_task(go, v, 0.0, owed, top, accel, trim))


@njit(f"UniTuple(float64, 3)(float64, float64, {BANK}, boolean)", cache=True)
def _lengths_of(x: float, y: float, lengths: tuple, task: bool) -> tuple[float, float, float]:
    """A point's path lengths to the start, the goal and (with a task) the object."""
    to_object = source_length(TO_OBJECT, x, y, lengths) if task else 0.0
    return (source_length(FROM_START, x, y, lengths), source_length(TO_GOAL, x, y, lengths),
            to_object)


@njit(f"float64[:, :, :](float64[:, :], float64[:], {BANK}, boolean, {TERMS})", cache=True)
def time_bounds_kernel(states: np.ndarray, sheets: np.ndarray, lengths: tuple, task: bool,
                       terms: tuple) -> np.ndarray:
    """`TimeBounds` of each state (N, 5) on each sheet (S,) (the tau it takes where its
    own is NaN) as (N, S, 2): cost-to-come, cost-to-go; `lengths` and `terms` are the
    `TimeBounds`' own."""
    out = np.empty((states.shape[0], sheets.size, 2))
    for i in range(states.shape[0]):
        from_start, to_goal, to_object = _lengths_of(states[i, X], states[i, Y], lengths, task)
        for j in range(sheets.size):
            tau = sheets[j] if math.isnan(states[i, TAU]) else states[i, TAU]
            out[i, j, 0], out[i, j, 1] = _sheet_bounds(states[i, V], tau, from_start, to_goal,
                                                       to_object, task, terms)
    return out


@njit(f"UniTuple(int64, 2)(float64[:, :], float64[:], float64, {BANK}, boolean, {TERMS})",
      cache=True)
def first_admitted(states: np.ndarray, sheets: np.ndarray, below: float, lengths: tuple,
                   task: bool, terms: tuple) -> tuple[int, int]:
    """The first state (N, 5) through which a plan could cost less than `below` (the
    sum of its `time_bounds_kernel` bounds on some sheet), and the first sheet where it
    can if it cannot on them all (-1 where it can: its tau is set, or any will do);
    (-1, -1) if none. States after that one are not judged."""
    for i in range(states.shape[0]):
        from_start, to_goal, to_object = _lengths_of(states[i, X], states[i, Y], lengths, task)
        first, admitted = -1, 0
        for j in range(sheets.size):
            tau = sheets[j] if math.isnan(states[i, TAU]) else states[i, TAU]
            come, go = _sheet_bounds(states[i, V], tau, from_start, to_goal, to_object, task,
                                     terms)
            if come + go < below:
                admitted += 1
                first = j if first < 0 else first
        if admitted == sheets.size:
            return i, -1
        if admitted:
            return i, first
    return -1, -1


def time_bounds(start: np.ndarray, primitives: list[Primitive],
                goal: GoalRegion) -> TimeBounds | None:
    """The bounds of a problem made of unicycle locomotion (and at most one
    manipulation) toward a pose goal; None for any other problem (no informed search)."""
    loco = [p for p in primitives if isinstance(p, UnicycleLocomotion)]
    manip = [p for p in primitives if isinstance(p, Manipulation)]
    if not isinstance(goal, PoseGoal) or len(loco) != 1 or len(manip) > 1 \
            or len(loco) + len(manip) != len(primitives):
        return None
    if goal.tau not in (0.0, 1.0) or (goal.tau == 1.0) != bool(manip):
        return None
    lim = loco[0].limits
    task = TaskBounds.of(manip[0]) if manip else None
    start = np.asarray(start, dtype=float).copy()
    world = loco[0].space.world
    # a path ends anywhere in the goal's disc and tau rises anywhere in the object's:
    # around the obstacles that keep clear of such a disc, its centre's distance less
    # its radius bounds the path's
    to_goal = _geodesic(world, (goal.x, goal.y), goal.tolerance)
    to_object = _geodesic(world, task.object_xy, task.radius) if task else None
    return TimeBounds(start, (goal.x, goal.y), goal.tolerance, goal.tau, lim.max_speed,
                      lim.max_accel, task, from_start=_geodesic(world, start[XY], 0.0),
                      to_goal=to_goal, to_object=to_object)


def _geodesic(world: DiscWorld, centre, radius: float) -> GeodesicDistance | None:
    """Path lengths to `centre` around the obstacles that keep clear of the disc of
    `radius` about it; None where no obstacle is left (the straight line is as good)."""
    b = world.boxes
    cx, cy = float(centre[0]), float(centre[1])
    gap = np.hypot(np.maximum.reduce([b[:, 0] - cx, np.zeros(len(b)), cx - b[:, 2]]),
                   np.maximum.reduce([b[:, 1] - cy, np.zeros(len(b)), cy - b[:, 3]]))
    clear = b[gap - world.radius > radius + EPS]
    if len(clear) == 0:
        return None
    return GeodesicDistance(dataclasses.replace(world, boxes=clear), (cx, cy))
