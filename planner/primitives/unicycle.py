"""L, locomotion: a unicycle in [x y theta v] with speed, acceleration and turn-rate
limits; cost is time.

Steering is near time-optimal: the geometric path is the shortest Dubins curve for each
of a few turning radii (a tight one, and the one where the turn-rate limit still allows
full speed), the speed along it is the time-optimal profile under the limits, and the
faster of the candidates wins. Positions follow from v and omega = v * curvature, so
integrating an edge's controls reproduces its states. The robot never reverses.

Locomotion keeps tau: it drives before the manipulation (tau = 0) and carries the
result after it (tau = 1), never in the middle of one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from planner.image_space import ImageSpace
from planner.planar import wrap_angles
from planner.primitive import Edge, Primitive
from planner.primitives.dubins import WORDS, DubinsPath
from planner.primitives.speed_profile import SpeedProfile
from planner.primitives.unicycle_build import built_connection, built_options, first_free_steer
from planner.primitives.unicycle_near_set import cheapest_valid_parent, improving_valid_children
from planner.primitives.unicycle_options import NONE, TURN, fastest_words
from planner.primitives.unicycle_timing import time_lower_bounds, turn_drive_turn_time
from planner.primitives.unicycle_valid import valid_options, word_free
from planner.state import TAU, THETA, XY, V, X, Y, state, states


@dataclass(frozen=True)
class UnicycleLimits:
    max_speed: float
    max_accel: float
    max_turn_rate: float
    min_turn_radius: float

    def radii(self) -> tuple[float, ...]:
        fast = self.max_speed / self.max_turn_rate
        return (self.min_turn_radius,) if fast <= self.min_turn_radius * 1.05 \
            else (self.min_turn_radius, fast)


@dataclass
class UnicycleEdge(Edge):
    """Along a Dubins path, at a time-optimal speed profile. Both are made from the
    compiled build's numbers (`unicycle_build.build_into`) when first asked for: the
    search keeps many more edges than it samples or checks."""

    radius: float
    word: int
    phases: np.ndarray  # the profile's rows s0, t0, v0, acc (4, phases)
    segments: tuple[float, float, float]  # the path's segments (metres)
    profile_length: float
    end_speed: float
    max_sagitta: float

    @cached_property
    def path(self) -> DubinsPath:
        start = self.start
        return DubinsPath((float(start[X]), float(start[Y]), float(start[THETA])),
                          self.radius, WORDS[self.word], self.segments)

    @cached_property
    def profile(self) -> SpeedProfile:
        s0, t0, v0, acc = self.phases
        return SpeedProfile(s0, t0, v0, acc, self.profile_length, self.duration,
                            self.end_speed)

    def geometry(self) -> tuple[np.ndarray, float]:
        return self.path.polyline(self.max_sagitta)

    def sample(self, times: np.ndarray) -> np.ndarray:
        s, v = self.profile.at_time(times)
        pose = self.path.pose_at(s)
        out = states(pose.shape[0])
        out[:, XY], out[:, THETA] = pose[:, :2], wrap_angles(pose[:, 2])
        out[:, V] = v
        out[:, TAU] = self.start[TAU]
        return out

    def controls(self, times: np.ndarray) -> np.ndarray:
        s, v = self.profile.at_time(times)
        lengths = np.array(self.path.lengths)
        used = np.flatnonzero(lengths > 0)
        if used.size == 0:
            return np.stack([v, np.zeros_like(v)], axis=1)
        bounds = np.cumsum(lengths[used])
        seg = used[np.minimum(np.searchsorted(bounds, s, side="left"), used.size - 1)]
        curvature = np.array(self.path.curvatures())[seg]
        return np.stack([v, v * curvature], axis=1)


@dataclass
class PointTurnEdge(Edge):
    """Turn on the spot (turn1), drive straight along `bearing`, turn on the spot (turn2)."""

    bearing: float
    turn1: float
    turn2: float
    profile: SpeedProfile
    omega: float

    @classmethod
    def build(cls, name: str, z_from: np.ndarray, bearing: float, turn1: float,
              profile: SpeedProfile, turn2: float, omega: float,
              end: np.ndarray) -> PointTurnEdge:
        """The edge from z_from to `end`: a node's state, or where its motion ends
        (`unicycle_build.build_into`)."""
        duration = turn_drive_turn_time(turn1, turn2, profile.duration, omega)
        return cls(name, z_from.copy(), end, duration, duration, bearing, turn1, turn2,
                   profile, omega)

    def _phases(self, times: np.ndarray):
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        t1 = abs(self.turn1) / self.omega
        t2 = t1 + self.profile.duration
        return t, t1, t2

    def sample(self, times: np.ndarray) -> np.ndarray:
        t, t1, t2 = self._phases(times)
        s, v = self.profile.at_time(t - t1)
        out = states(t.size)
        out[:, X] = self.start[X] + s * math.cos(self.bearing)
        out[:, Y] = self.start[Y] + s * math.sin(self.bearing)
        first = self.start[THETA] + np.sign(self.turn1) * self.omega * np.minimum(t, t1)
        last = self.bearing + np.sign(self.turn2) * self.omega * np.maximum(t - t2, 0.0)
        out[:, THETA] = wrap_angles(np.where(t < t1, first,
                                             np.where(t <= t2, self.bearing, last)))
        out[:, V] = np.where((t >= t1) & (t <= t2), v, np.where(t > t2, self.end[V], 0.0))
        out[:, TAU] = self.start[TAU]
        return out

    def controls(self, times: np.ndarray) -> np.ndarray:
        t, t1, t2 = self._phases(times)
        v = self.sample(times)[:, V]
        omega = np.where(t < t1, np.sign(self.turn1) * self.omega,
                         np.where(t > t2, np.sign(self.turn2) * self.omega, 0.0))
        return np.stack([v, omega], axis=1)

    def geometry(self) -> tuple[np.ndarray, float]:
        """A disc turning on the spot sweeps nothing new: the straight part is all."""
        return np.array([self.start[XY], self.end[XY]]), 0.0


class UnicycleLocomotion(Primitive):
    filters_candidates = True

    def __init__(self, space: ImageSpace, limits: UnicycleLimits, max_length: float = 0.6,
                 stop_probability: float = 0.2, cruise_probability: float = 0.4,
                 name: str = "locomotion",
                 sheets: tuple[float, ...] = (0.0,), max_sagitta: float = 0.003,
                 alternatives: int = 3, turn_in_place: bool = False):
        self.name = name
        self.space = space
        self.limits = limits
        self.max_length = max_length
        self.stop_probability = stop_probability
        self.cruise_probability = cruise_probability
        self.sheets = sheets
        self.max_sagitta = max_sagitta
        self.alternatives = alternatives
        self.turn_in_place = turn_in_place
        self._radii = np.array(limits.radii())
        self._radius_of = self._radii.tolist()  # (plain floats, for the edges)

    def members(self, states: np.ndarray, origin: np.ndarray) -> np.ndarray:
        """The nodes on one of the sheets (tau values) locomotion drives on; one state
        (the search asks so of every new node) in plain floats."""
        if states.ndim == 1:
            return np.array([float(states[TAU]) in self.sheets])
        tau = states[:, TAU]
        inside = tau == self.sheets[0]
        for sheet in self.sheets[1:]:
            inside |= tau == sheet
        return inside

    def trigger(self, states: np.ndarray) -> np.ndarray:
        return self.members(states, np.zeros(len(np.atleast_2d(states)), dtype=int))

    def candidate_mask(self, states: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Same tau as z; a sample with tau = NaN lets every sheet compete for it."""
        if math.isnan(z[TAU]):
            return np.ones(len(states), dtype=bool)
        return states[:, TAU] == z[TAU]

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        z = self.space.sample_uniform(rng, state())
        u = rng.random()
        if u < self.stop_probability:
            z[V] = 0.0  # stops are points of measure zero: draw them on purpose
        elif u < self.stop_probability + self.cruise_probability:
            z[V] = self.limits.max_speed  # so is cruising, where fast paths spend most time
        z[TAU] = np.nan  # the nearest node's tau carries on
        return z

    def cost_many(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """`time_lower_bound` of each pair: the turn, and the straight run at the
        speed change's pace."""
        lim = self.limits
        return time_lower_bounds(np.ascontiguousarray(starts, dtype=float),
                                 np.ascontiguousarray(ends, dtype=float), lim.max_speed,
                                 lim.max_turn_rate, lim.max_accel)

    def connect_costs(self, starts: np.ndarray, ends: np.ndarray,
                      budgets: np.ndarray | None = None) -> np.ndarray:
        """The cheapest exact connection's cost for each pair, inf where none exists, in
        one compiled call (every Dubins word and radius with its speed profile). A turn
        on the spot is not computed here: from a standstill its analytic bound stands in.
        Pairs that cannot beat their budget come back with some value >= it."""
        lim = self.limits
        starts = np.ascontiguousarray(starts, dtype=float)
        ends = np.ascontiguousarray(ends, dtype=float)
        n = max(starts.shape[0], ends.shape[0])
        if min(starts.shape[0], ends.shape[0]) not in (1, n):
            raise ValueError(f"connect_costs: {starts.shape[0]} starts and {ends.shape[0]} ends")
        if budgets is None:
            budgets = np.full(n, np.inf)
        elif not (type(budgets) is np.ndarray and budgets.shape == (n,)
                  and budgets.dtype == np.float64 and budgets.flags.c_contiguous):
            budgets = np.array(np.broadcast_to(budgets, (n,)), dtype=float)
        return fastest_words(starts, ends, self._radii, lim.max_speed, lim.max_turn_rate,
                             lim.max_accel, budgets, self.turn_in_place)

    def steer(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        return next(self.steer_options(z_from, z_to), None)

    def connect(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        return next(self.connect_options(z_from, z_to), None)

    def steer_options(self, z_from: np.ndarray, z_to: np.ndarray) -> Iterator[Edge]:
        yield from self._options(z_from, z_to, exact=False)

    def connect_options(self, z_from: np.ndarray, z_to: np.ndarray,
                        budget: float = math.inf) -> Iterator[Edge]:
        if z_from[TAU] != z_to[TAU]:
            return
        yield from self._options(z_from, z_to, exact=True, budget=budget)

    def _options(self, z_from: np.ndarray, z_to: np.ndarray, exact: bool,
                 budget: float = math.inf) -> Iterator[Edge]:
        """The fastest edge first: the shortest word for each radius (and a turn on the
        spot when the robot may and stands still). Only if the caller asks for more (the
        first collided) the other words follow, fastest first, up to `alternatives`.
        The ranking and every option's numbers come from one compiled call
        (`built_options`); edges are made only for the options the caller takes, and
        none whose duration reaches `budget`."""
        lim = self.limits
        rows, phases, meta = built_options(z_from, z_to, self._radii, lim.max_speed,
                                           lim.max_turn_rate, lim.max_accel, exact,
                                           self.turn_in_place, self.alternatives,
                                           self.max_length)
        for k, (rank, r, w) in enumerate(rows.tolist()):
            if rank >= budget:
                return
            yield self._edge(z_from, z_to, int(r), int(w), phases[k], meta[k], exact)

    def first_valid_steer(self, z_from: np.ndarray, z_to: np.ndarray,
                          parent_primitive: str | None) -> Edge | None:
        """The options are built and swept in one compiled call (`first_free_steer`), as
        `steer_options` and `valid` would; one edge is built, the one taken."""
        lim = self.limits
        k, r, w, phases, meta = first_free_steer(
            z_from, z_to, self._radii, lim.max_speed, lim.max_turn_rate, lim.max_accel,
            self.turn_in_place, self.alternatives, self.max_length, self.max_sagitta,
            *self.space.world.arrays())
        if k < 0:
            return None
        return self._edge(z_from, z_to, r, w, phases, meta, False)

    def valid(self, edge: Edge, parent_primitive: str | None) -> bool:
        """The swept disc (locomotion has no dynamic check beyond its limits); along a
        Dubins edge in one compiled call that stops at the first vertex in collision
        (`word_free`: the verdict of the edge's polyline)."""
        if not isinstance(edge, UnicycleEdge):
            return super().valid(edge, parent_primitive)
        return word_free(edge.start[:THETA + 1], edge.radius, edge.word, np.array(edge.segments),
                         edge.max_sagitta, *self.space.world.arrays())

    def choose_parent(self, z_to: np.ndarray, states: np.ndarray, costs: np.ndarray,
                      candidates: np.ndarray, after: Callable[[np.ndarray], np.ndarray],
                      bar: float) -> tuple[int, Edge] | None:
        """The whole Near set in one compiled call (`cheapest_valid_parent`), which
        solves each candidate's words once for the ranking and the sweep; one edge is
        built, the one taken."""
        k, r, w, phases, meta = cheapest_valid_parent(
            z_to, states, costs, np.asarray(candidates, dtype=np.int64), bar,
            *self._kernel_args())
        if k < 0:
            return None
        return k, self._edge(states[candidates[k]], z_to, r, w, phases, meta, True)

    def rewiring(self, z_from: np.ndarray, cost_from: float, states: np.ndarray,
                 costs: np.ndarray, candidates: np.ndarray, after: str | None
                 ) -> tuple[np.ndarray, list[Edge | None]]:
        """The whole Near set in one compiled call (`improving_valid_children`)."""
        improving, rs, ws, phases, meta = improving_valid_children(
            z_from, cost_from, states, costs, np.asarray(candidates, dtype=np.int64),
            *self._kernel_args())
        ends = states[candidates[improving]]
        return improving, [None if w == NONE else
                           self._edge(z_from, ends[i], r, w, phases[i], meta[i], True)
                           for i, (r, w) in enumerate(zip(rs.tolist(), ws.tolist(), strict=True))]

    def first_valid_connection(self, starts: np.ndarray, z_to: np.ndarray,
                               budgets: np.ndarray, after: Sequence[str | None]
                               ) -> tuple[int, Edge] | None:
        """Locomotion's only check is the swept disc: the options of every start are
        ranked, timed and swept in one compiled call, and one edge is built."""
        rs, ws = valid_options(np.ascontiguousarray(starts), z_to[None],
                               np.ascontiguousarray(budgets, dtype=float), *self._kernel_args(),
                               first_only=True)
        found = np.flatnonzero(ws != NONE)
        if found.size == 0:
            return None
        k = int(found[0])
        return k, self._connection(starts[k], z_to, int(rs[k]), int(ws[k]))

    def valid_connections(self, z_from: np.ndarray, ends: np.ndarray, budgets: np.ndarray,
                          after: str | None) -> list[Edge | None]:
        rs, ws = valid_options(z_from[None], np.ascontiguousarray(ends),
                               np.ascontiguousarray(budgets, dtype=float), *self._kernel_args(),
                               first_only=False)
        return [None if w == NONE else self._connection(z_from, end, r, w)
                for end, r, w in zip(ends, rs.tolist(), ws.tolist(), strict=True)]

    def _kernel_args(self) -> tuple:
        lim, world = self.limits, self.space.world
        bounds, boxes, radius = world.arrays()
        return (self._radii, lim.max_speed, lim.max_turn_rate, lim.max_accel, self.turn_in_place,
                self.alternatives, self.max_sagitta, bounds, boxes, radius)

    def _connection(self, z_from: np.ndarray, z_to: np.ndarray, r: int, w: int) -> Edge:
        """The exact edge of option (r, w) from z_from onto z_to."""
        lim = self.limits
        phases, meta = built_connection(z_from, z_to, self._radii, r, w, lim.max_speed,
                                        lim.max_turn_rate, lim.max_accel)
        return self._edge(z_from, z_to, r, w, phases, meta, True)

    def _edge(self, z_from: np.ndarray, z_to: np.ndarray, r: int, w: int,
              phases: np.ndarray, meta: np.ndarray, exact: bool) -> Edge:
        """The edge of option (r, w) from `build_into`'s numbers. An exact edge ends in
        z_to itself, which its motion reaches up to round-off; one toward a sample ends
        where its motion does."""
        n, length, duration, end_speed, a, b, c, x, y, theta = meta.tolist()
        end = z_to.copy() if exact else state(x, y, theta, end_speed, z_from[TAU])
        rows = phases[:, :int(n)]
        if w == TURN:
            profile = SpeedProfile(*rows, length, duration, end_speed)
            return PointTurnEdge.build(self.name, z_from, a, b, profile, c,
                                       self.limits.max_turn_rate, end)
        return UnicycleEdge(self.name, z_from.copy(), end, duration, duration,
                            self._radius_of[r], w, rows, (a, b, c), length, end_speed,
                            self.max_sagitta)

