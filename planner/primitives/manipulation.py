"""M, manipulation while driving: image space [x y tau], cost time.

The base keeps its trim speed v (the parent's) on a constant-curvature arc while tau,
the task's completion, rises at most at 1 / duration per second. The hand needs the object
only from engage_tau on (before, the arm unfolds toward it), so the trigger is a slow
enough base no farther from the object than the arm's reach plus what it can drive before
the hand must be there (v engage_tau duration); Unfeasible rejects an edge whose speed is
too high for manipulating, or along which the arm (numpy kinematics, IK with a horizontal
gripper) could not reach the object once the hand has to be at it.
In sequential mode the trim speed must be zero: stop, manipulate, drive on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
from numba import njit

from planner.collision import DiscWorld, point_clear, point_in_bounds
from planner.image_space import ImageSpace
from planner.planar import TWO_PI, to_local, wrap_angle
from planner.primitive import EPS, SAME_STATE_TOLERANCE, Edge, Primitive
from planner.primitives.arc import ArcEdge, arc_end
from planner.primitives.manipulation_connections import (
    child_arcs,
    completion_targets,
    connection_arc,
    connection_arcs,
    connection_end,
    max_curvature,
    parent_arcs,
    progress_times,
    reproduces,
)
from planner.primitives.manipulation_entries import EntryPlacement
from planner.primitives.manipulation_reach import arm_reach_kernel
from planner.primitives.manipulation_task import ManipulationTask
from planner.primitives.manipulation_trigger import trigger_holds, triggers_hold
from planner.state import TAU, THETA, V, X, Y, state

MIN_PROGRESS = 1e-3


class Manipulation(Primitive):
    filters_candidates = True
    symmetric_candidates = False

    def __init__(self, space: ImageSpace, task: ManipulationTask, max_duration: float = 1.5,
                 name: str = "manipulation", max_sagitta: float = 0.003,
                 check_step: float = 0.05, *, sampling_share: float = 0.3,
                 entry_stop_share: float = 0.2,
                 toward: tuple[float, float] | None = None):
        self.name = name
        self.sampling_share = sampling_share
        self.space = space
        self.task = task
        self.max_duration = max_duration
        self.max_sagitta = max_sagitta
        self.check_step = check_step
        self._obj = np.asarray(task.object_position, dtype=float)
        self._obj_xy = (float(self._obj[0]), float(self._obj[1]))
        self._reach = task.reach
        # per-task constants of the hot single-state checks
        self._rate = task.rate
        self._fastest = self._speed_cap() + 1e-12    # trim speeds up to this manipulate
        self._tightest = 1.0 / task.min_turn_radius  # curvature limit at low speed
        #: what the compiled connections take after the pairs: the fastest trim speed,
        #: tau's full rate and the turn limits (`connection_arc`)
        self._arc_constants = (self._fastest, self._rate, task.max_turn_rate, self._tightest)
        #: what the compiled completion arcs take after the entries: the object, the yaw
        #: axis' mount, engage_tau, the task's duration (`completion_targets`)
        self.completion_constants = (*self._obj_xy, *task.arm.mount_xy, task.engage_tau,
                                     task.duration)
        #: the trigger's (`trigger_holds`) object x, y, yaw axis mount x, y, reach, lead
        #: time and fastest speed
        self.trigger_constants = (self._obj_xy[0], self._obj_xy[1], *task.arm.mount_xy,
                                  task.reach, task.lead(1.0), self._fastest)
        self._arm_world = DiscWorld((-np.inf, np.inf, -np.inf, np.inf), task.arm_obstacles,
                                    task.arm_radius)
        #: the arm model's `_arm_reaches_each` kernel (`arm_reach_kernel`) and what it
        #: takes after the edges: the object, the arm's yaw axis, engage_tau, the trusted
        #: reach, the obstacles the arm clears and the arm model
        self._reach_kernel, arm_model = arm_reach_kernel(task.arm)
        self._reach_constants = (*map(float, self._obj), *map(float, task.arm.mount_xy),
                                 float(task.engage_tau), float(self._reach),
                                 *self._arm_world.arrays(), *arm_model)
        #: where a manipulation can begin (toward: the goal the robot heads to after it)
        self.entries = EntryPlacement(self, toward, entry_stop_share)

    # -- where the primitive lives ---------------------------------------------------
    def trigger(self, states: np.ndarray) -> np.ndarray:
        states = np.asarray(states, dtype=float)
        if states.ndim == 1:
            return np.array([self._triggers(states)])
        return triggers_hold(states, *self.trigger_constants)

    def _triggers(self, z: np.ndarray) -> bool:
        """`trigger` of one state, in plain floats."""
        return trigger_holds(*z.tolist(), *self.trigger_constants)

    def members(self, states: np.ndarray, origin: np.ndarray) -> np.ndarray:
        states = np.asarray(states, dtype=float)
        if states.ndim == 1:
            return np.array([states[TAU] > 0.0 or self._triggers(states)])
        return self.trigger(states) | (states[:, TAU] > 0.0)

    def candidate_mask(self, states: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Nodes with less progress than z may lead to it (tau only rises)."""
        return states[:, TAU] < min(z[TAU], 1.0)

    def end_mask(self, states: np.ndarray, z: np.ndarray) -> np.ndarray:
        return states[:, TAU] > z[TAU]

    def sample(self, rng: np.random.Generator, tries: int = 50) -> np.ndarray:
        """chi_M: base positions around the object (free ones, by rejection), any tau."""
        z = state()
        radius = self._reach + math.hypot(*self.task.arm.mount_xy)
        # the whole rejection round in one compiled call: all tries' draws at once, then
        # the stream rewound to just after the try taken, as though drawn one by one
        before = rng.bit_generator.state
        taken, z[X], z[Y] = first_free_around(rng.random(2 * tries), *self._obj_xy, radius,
                                              *self.space.world.arrays())
        rng.bit_generator.state = before
        rng.random(2 * (taken + 1))
        z[TAU] = 1.0 if rng.random() < 0.3 else rng.uniform(0.0, 1.0)
        return z

    def entry_sample(self, rng: np.random.Generator, tries: int = 400) -> np.ndarray:
        """A free state where the manipulation can begin and succeed (`EntryPlacement`)."""
        return self.entries.sample(rng, tries)

    # -- steering --------------------------------------------------------------------
    def cost_many(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Lower bound on time: tau's progress at the full rate (`progress_time`)."""
        return progress_times(starts, ends, self._rate)

    def steer(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        v = float(z_from[V])
        tau0, target = float(z_from[TAU]), min(float(z_to[TAU]), 1.0)
        if target - tau0 < MIN_PROGRESS or v > self._fastest:
            return None
        t_tau = (target - tau0) / self.task.rate
        if v <= 1e-9:
            return self._edge(z_from, 0.0, 0.0, min(t_tau, self.max_duration), self.task.rate)
        dx, dy = z_to[X] - z_from[X], z_to[Y] - z_from[Y]
        d = math.hypot(dx, dy)
        alpha = wrap_angle(math.atan2(dy, dx) - z_from[THETA]) if d > 1e-9 else 0.0
        k = 2.0 * math.sin(alpha) / d if d > 1e-9 else 0.0
        k_max = self._max_curvature(v)
        arc = d * (alpha / math.sin(alpha)) if abs(alpha) > 1e-9 else d
        if abs(k) > k_max:
            k, arc = math.copysign(k_max, k), d
        duration = min(t_tau, arc / v if arc > 0 else t_tau, self.max_duration)
        if duration <= 0:
            return None
        return self._edge(z_from, v, k, duration, self.task.rate)

    def connect(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        arc = self._connection(z_from, z_to)
        return None if arc is None else self._connection_edge(z_from, z_to, *arc)

    def connect_options(self, z_from: np.ndarray, z_to: np.ndarray,
                        budget: float = math.inf) -> Iterator[Edge]:
        """`connect`'s edge when cheaper than `budget`; its cost (the duration) is known
        before the edge is built, so dearer ones are never built."""
        arc = self._connection(z_from, z_to)
        if arc is not None and arc[2] < budget:
            yield self._connection_edge(z_from, z_to, *arc)

    def choose_parent(self, z_to: np.ndarray, states: np.ndarray, costs: np.ndarray,
                      candidates: np.ndarray, after: Callable[[np.ndarray], np.ndarray],
                      bar: float) -> tuple[int, Edge] | None:
        """`Primitive.choose_parent` with the candidates' bounds, their order and their
        arcs onto z_to from one compiled call (`parent_arcs`): each arc's exact cost is
        known before its edge is built, so only the candidates that can still win (in
        the order of their bounds, each one found valid lowering the bar, as there) get
        an edge and a check."""
        starts, costs = states.take(candidates, axis=0), costs[candidates]
        rows = parent_arcs(starts, z_to, costs, bar, EPS, *self._arc_constants)
        if rows.shape[0] == 0:
            return None
        best = None
        for k, lower, v, curvature, duration, tau_rate in rows.tolist():
            k = int(k)
            cost = float(costs[k])
            if lower < bar - EPS and duration < bar - cost - EPS:
                edge = self._connection_edge(starts[k], z_to, v, curvature, duration,
                                             tau_rate)
                if self.valid(edge, after(candidates[k])):
                    best, bar = (k, edge), cost + edge.cost
        return best

    def rewiring(self, z_from: np.ndarray, cost_from: float, states: np.ndarray,
                 costs: np.ndarray, candidates: np.ndarray, after: str | None
                 ) -> tuple[np.ndarray, list[Edge | None]]:
        """`Primitive.rewiring` with the candidates' bounds and arcs from one compiled call
        (`child_arcs`), less the improving ends that surely get no edge: those whose arc
        is not cheaper than their budget or whose edge would not reproduce them, and
        those whose edge is not valid (Rewire skips a None, and would find one again on
        asking after an earlier rewire lowered the end's cost and with it its budget)."""
        rows = child_arcs(z_from, states.take(candidates, axis=0), cost_from,
                          costs[candidates], EPS, SAME_STATE_TOLERANCE, *self._arc_constants)
        improving, edges = [], []
        for j, v, k, duration, tau_rate in rows.tolist():
            j = int(j)
            edge = self._connection_edge(z_from, states[candidates[j]], v, k, duration,
                                         tau_rate)
            if self.valid(edge, after):
                improving.append(j)
                edges.append(edge)
        return np.array(improving, dtype=np.int64), edges

    def valid_connections(self, z_from: np.ndarray, ends: np.ndarray, budgets: np.ndarray,
                          after: str | None) -> list[Edge | None]:
        """`Primitive.valid_connections` with every end's arc from one compiled call
        (`_connections`): only the ends with one cheaper than their budget get an edge,
        and only where it reproduces the end (`reproduces`, after the cheap test that
        the arc, keeping z_from's speed, keeps the end's)."""
        arcs = self._connections(z_from[None], ends)
        usable = (arcs[:, 2] < budgets) \
            & (np.abs(ends[:, V] - z_from[V]) <= SAME_STATE_TOLERANCE[V])
        for j in np.flatnonzero(usable).tolist():
            v, k, duration, _ = arcs[j].tolist()
            usable[j] = reproduces(z_from, v, k, duration, ends[j], SAME_STATE_TOLERANCE)
        return self._valid_arcs(z_from, ends, arcs, usable, after)

    def _valid_arcs(self, z_from: np.ndarray, ends: np.ndarray, arcs: np.ndarray,
                    usable: np.ndarray, after: str | None) -> list[Edge | None]:
        """Per end, the edge of its arc (rows v, curvature, duration, tau's rate) from
        z_from where `usable` (cheaper than its budget, reproducing the end) lets it
        compete and it is valid; else None."""
        out: list[Edge | None] = [None] * len(ends)
        for j in np.flatnonzero(usable).tolist():
            edge = self._connection_edge(z_from, ends[j], *arcs[j].tolist())
            if self.valid(edge, after):
                out[j] = edge
        return out

    def _connection(self, z_from: np.ndarray, z_to: np.ndarray
                    ) -> tuple[float, float, float, float] | None:
        """The exact arc onto z_to: v, curvature, duration and tau's rate, or None."""
        x0, y0, th0, v, tau0 = z_from.tolist()
        x1, y1, _, _, tau1 = z_to.tolist()
        arc = connection_arc(x0, y0, th0, v, tau0, x1, y1, tau1, *self._arc_constants)
        return None if math.isnan(arc[2]) else arc

    def _connections(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """`_connection` of pairs of starts and ends (N or 1, 5), broadcast: rows (N, 4)
        v, curvature, duration, tau's rate, NaN where none exists."""
        return connection_arcs(np.ascontiguousarray(starts, dtype=float),
                               np.ascontiguousarray(ends, dtype=float), *self._arc_constants)

    def _connection_edge(self, z_from: np.ndarray, z_to: np.ndarray, v: float, k: float,
                         duration: float, tau_rate: float) -> Edge:
        """The edge of `_connection`'s arc, ending exactly at z_to (its tau; its position
        too when the base moves: `connection_end`)."""
        x0, y0, th0 = z_from[:THETA + 1].tolist()
        x1, y1, _, _, tau1 = z_to.tolist()
        end = state(*connection_end(x0, y0, th0, v, k, duration, x1, y1, tau1))
        return ArcEdge(self.name, z_from.copy(), end, duration, duration, v, k, tau_rate,
                       self.max_sagitta)

    def completion_target(self, z: np.ndarray) -> np.ndarray | None:
        """From an entry (where the trigger holds), the whole task at the full rate, the
        base standing still or running on at its speed along the arc whose yaw axis
        is closest to the object halfway through the engaged window: the motion moving
        entries are placed for (straight for a straight entry). Nodes inside a
        manipulation get no shortcut: their entry had it already."""
        if not self._triggers(z):
            return None
        return self._completion_targets(z[None])[0]

    def _completion_targets(self, entries: np.ndarray) -> np.ndarray:
        """`completion_target` of entries (N, 5) where the trigger holds."""
        return completion_targets(np.ascontiguousarray(entries, dtype=float),
                                  *self.completion_constants, self.task.max_turn_rate,
                                  self._tightest)

    # -- Unfeasible ------------------------------------------------------------------
    def unfeasible(self, edge: ArcEdge, parent_primitive: str | None) -> bool:
        """Too fast to manipulate, or at one of the edge's evenly spaced samples (every
        check_step, its own arc's `sample_evenly`) out of the arm's reach or balance."""
        states = self._reaching_samples(edge)
        return states is None or not self._balanced(edge, states)

    def valid(self, edge: ArcEdge, parent_primitive: str | None) -> bool:
        """`Primitive.valid` with ObstacleFree before the balance, the dearest check of
        all (the same verdict: every check must pass)."""
        states = self._reaching_samples(edge)
        return states is not None and self.space.world.polyline_free(*edge.geometry()) \
            and self._balanced(edge, states)

    def _reaching_samples(self, edge: ArcEdge) -> np.ndarray | None:
        """The edge's samples for the checks (`unfeasible`), or None where it is too
        fast to manipulate or the arm does not reach at one of them."""
        if edge.start[V] > self._fastest:
            return None
        states = edge.sample_evenly(self._check_count(edge))
        return states if self._arm_reaches(states) else None

    def _check_count(self, edge: ArcEdge) -> int:
        """How many evenly spaced samples of the edge the checks look at."""
        return max(2, int(math.ceil(edge.duration / self.check_step)) + 1)

    def _balanced(self, edge: ArcEdge, states: np.ndarray) -> bool:
        """The balance of the whole body along the edge at its samples (if the task asks)."""
        balance = self.task.balance
        return balance is None or balance(states, edge.duration / (len(states) - 1))

    def _arm_reaches(self, states: np.ndarray) -> bool:
        """Whether the hand can be at the object wherever tau has reached engage_tau:
        within the trusted reach, inside the joint limits, the arm clear of obstacles."""
        return bool(self._arm_reaches_each(states, np.zeros(len(states), dtype=np.int64),
                                           1)[0])

    def _arm_reaches_each(self, states: np.ndarray, group: np.ndarray, n: int) -> np.ndarray:
        """`_arm_reaches` of n edges at once: states (M, 5) of all, group (M,) which edge
        each belongs to; each check only on the edges that passed the cheaper ones."""
        return self._reach_kernel(np.ascontiguousarray(states, dtype=float),
                                  np.ascontiguousarray(group, np.int64), n,
                                  *self._reach_constants)

    def object_in_base(self, states: np.ndarray) -> np.ndarray:
        """The object's centre in the base frame of each state (N, 3)."""
        out = np.full((len(states), 3), self._obj[2])
        for i, pose in enumerate(states[:, :THETA + 1].tolist()):
            out[i, :2] = to_local(tuple(pose), *self._obj_xy)
        return out

    # -- helpers ---------------------------------------------------------------------
    def _speed_cap(self) -> float:
        return 0.0 if self.task.sequential else self.task.max_base_speed

    def _max_curvature(self, v: float) -> float:
        return max_curvature(v, self.task.max_turn_rate, self._tightest)

    def _edge(self, z_from: np.ndarray, v: float, k: float, duration: float,
              tau_rate: float) -> Edge:
        """The steered edge: v and curvature k for duration, tau rising at tau_rate."""
        x, y, theta = arc_end(z_from, v, k, duration)
        tau = min(z_from[TAU] + tau_rate * duration, 1.0)
        end = state(x, y, wrap_angle(theta), v, tau)
        return ArcEdge(self.name, z_from.copy(), end, duration, duration, v, k, tau_rate,
                       self.max_sagitta)


@njit("Tuple((int64, float64, float64))(float64[::1], float64, float64, float64, float64[:],"
      " float64[:, :], float64)", cache=True)
def first_free_around(draws: np.ndarray, x: float, y: float, radius: float,
                      bounds: np.ndarray, boxes: np.ndarray, clearance: float
                      ) -> tuple[int, float, float]:
    """`Manipulation.sample`'s rejection round: per try two of the uniform `draws` in
    [0, 1) (2 tries,) in turn, a point uniform on the disc of `radius` about (x, y)
    (the radius by the square root of the first, the angle as rng.uniform(-pi, pi) makes
    it of the second); the first try whose point is free (`points_free` of the world's
    arrays), else the last: its index and the point."""
    r2 = clearance * clearance
    tries = draws.size // 2
    for i in range(tries):
        r = radius * math.sqrt(draws[2 * i])
        a = -math.pi + TWO_PI * draws[2 * i + 1]
        px, py = x + r * math.cos(a), y + r * math.sin(a)
        if (point_in_bounds(px, py, bounds, 0.0) and point_clear(px, py, boxes, r2)) \
                or i == tries - 1:
            return i, px, py
    return -1, math.nan, math.nan  # no tries at all
