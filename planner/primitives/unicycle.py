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
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numba import njit

from planner.image_space import TAU, ImageSpace
from planner.planar import wrap_angle, wrap_angles
from planner.primitive import Edge, Primitive
from planner.primitives.dubins import WORDS, DubinsPath, word_lengths
from planner.primitives.speed_profile import SpeedProfile, phases, time_optimal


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


class UnicycleEdge(Edge):
    path: DubinsPath
    profile: SpeedProfile
    max_sagitta: float

    def geometry(self) -> tuple[np.ndarray, float]:
        return self.path.polyline(self.max_sagitta)

    def sample(self, times: np.ndarray) -> np.ndarray:
        s, v = self.profile.at_time(times)
        pose = self.path.pose_at(s)
        out = np.empty((pose.shape[0], 5))
        out[:, :3] = pose
        out[:, 2] = wrap_angles(out[:, 2])
        out[:, 3] = v
        out[:, 4] = self.start[TAU]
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


class PointTurnEdge(Edge):
    """Turn on the spot (turn1), drive straight along `bearing`, turn on the spot (turn2)."""

    bearing: float
    turn1: float
    turn2: float
    profile: SpeedProfile
    omega: float

    @classmethod
    def build(cls, name: str, z_from: np.ndarray, bearing: float, turn1: float,
              profile: SpeedProfile, turn2: float, omega: float) -> PointTurnEdge:
        t1, t3 = abs(turn1) / omega, abs(turn2) / omega
        end = z_from.copy()
        end[0] += profile.length * math.cos(bearing)
        end[1] += profile.length * math.sin(bearing)
        end[2] = wrap_angle(bearing + turn2)
        end[3] = profile.end_speed
        duration = t1 + profile.duration + t3
        edge = cls(name, z_from.copy(), end, duration, duration)
        edge.bearing, edge.turn1, edge.turn2 = bearing, turn1, turn2
        edge.profile, edge.omega = profile, omega
        return edge

    def _phases(self, times: np.ndarray):
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        t1 = abs(self.turn1) / self.omega
        t2 = t1 + self.profile.duration
        return t, t1, t2

    def sample(self, times: np.ndarray) -> np.ndarray:
        t, t1, t2 = self._phases(times)
        s, v = self.profile.at_time(t - t1)
        out = np.empty((t.size, 5))
        out[:, 0] = self.start[0] + s * math.cos(self.bearing)
        out[:, 1] = self.start[1] + s * math.sin(self.bearing)
        first = self.start[2] + np.sign(self.turn1) * self.omega * np.minimum(t, t1)
        last = self.bearing + np.sign(self.turn2) * self.omega * np.maximum(t - t2, 0.0)
        out[:, 2] = np.where(t < t1, first, np.where(t <= t2, self.bearing, last))
        out[:, 2] = wrap_angles(out[:, 2])
        out[:, 3] = np.where((t >= t1) & (t <= t2), v, np.where(t > t2, self.end[3], 0.0))
        out[:, 4] = self.start[TAU]
        return out

    def controls(self, times: np.ndarray) -> np.ndarray:
        t, t1, t2 = self._phases(times)
        v = self.sample(times)[:, 3]
        omega = np.where(t < t1, np.sign(self.turn1) * self.omega,
                         np.where(t > t2, np.sign(self.turn2) * self.omega, 0.0))
        return np.stack([v, omega], axis=1)

    def geometry(self) -> tuple[np.ndarray, float]:
        """A disc turning on the spot sweeps nothing new: the straight part is all."""
        return np.array([self.start[:2], self.end[:2]]), 0.0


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

    def members(self, states: np.ndarray, origin: np.ndarray) -> np.ndarray:
        tau = np.atleast_2d(states)[:, TAU]
        return np.isin(tau, self.sheets)

    def trigger(self, states: np.ndarray) -> np.ndarray:
        return self.members(states, np.zeros(len(np.atleast_2d(states)), dtype=int))

    def candidate_mask(self, states: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Same tau as z; a sample with tau = NaN lets every sheet compete for it."""
        if np.isnan(z[TAU]):
            return np.ones(len(states), dtype=bool)
        return states[:, TAU] == z[TAU]

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        z = self.space.sample_uniform(rng, np.zeros(5))
        u = rng.random()
        if u < self.stop_probability:
            z[3] = 0.0  # stops are points of measure zero: draw them on purpose
        elif u < self.stop_probability + self.cruise_probability:
            z[3] = self.limits.max_speed  # so is cruising, where fast paths spend most time
        z[TAU] = np.nan  # the nearest node's tau carries on
        return z

    def cost_many(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Lower bound on time: the larger of the turn at the top turn rate and the
        fastest run along a straight line from the start speed to the end speed (any
        path is at least that long, and at least as long as the speed change needs)."""
        lim = self.limits
        d = np.hypot(ends[:, 0] - starts[:, 0], ends[:, 1] - starts[:, 1])
        turn = np.abs((ends[:, 2] - starts[:, 2] + np.pi) % (2 * np.pi) - np.pi)
        run = min_run_time(d, starts[:, 3], ends[:, 3], lim.max_speed, lim.max_accel)
        return np.maximum(run, turn / lim.max_turn_rate)

    def connect_costs(self, starts: np.ndarray, ends: np.ndarray,
                      budgets: np.ndarray | None = None) -> np.ndarray:
        """The cheapest exact connection's cost for each pair, inf where none exists, in
        one compiled call (every Dubins word and radius with its speed profile). A turn
        on the spot is not computed here: from a standstill its analytic bound stands in.
        Pairs that cannot beat their budget come back with some value >= it."""
        lim = self.limits
        starts, ends = np.broadcast_arrays(starts, ends)
        n = starts.shape[0]
        budgets = np.full(n, np.inf) if budgets is None \
            else np.array(np.broadcast_to(budgets, (n,)), dtype=float)
        costs = fastest_words(np.ascontiguousarray(starts), np.ascontiguousarray(ends),
                              np.array(lim.radii()), lim.max_speed, lim.max_turn_rate,
                              lim.max_accel, budgets)
        if self.turn_in_place:
            standing = starts[:, 3] <= 1e-12
            costs[standing] = np.minimum(costs[standing],
                                         self.cost_many(starts[standing], ends[standing]))
        return costs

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
        for edge in self._options(z_from, z_to, exact=True, budget=budget):
            edge.end = z_to.copy()  # equal up to round-off; keep the node's exact state
            yield edge

    def _options(self, z_from: np.ndarray, z_to: np.ndarray, exact: bool,
                 budget: float = math.inf) -> Iterator[Edge]:
        """The fastest edge first: the shortest word for each radius (and a turn on the
        spot when the robot may and stands still). Only if the caller asks for more (the
        first collided) the other words follow, fastest first, up to `alternatives`.
        Every word's duration comes from one compiled call; edges are built only for
        the words the caller takes, and none whose duration reaches `budget`."""
        lim = self.limits
        radii = np.array(lim.radii())
        v_end = float(z_to[3]) if exact else min(float(z_to[3]), lim.max_speed)
        lengths, durations = word_table(z_from, z_to, radii, lim.max_speed, lim.max_turn_rate,
                                        lim.max_accel, v_end, not exact)
        totals = np.where(np.isnan(lengths[:, :, 0]), np.inf, lengths.sum(axis=2))
        first: list[tuple[float, int, int]] = []  # (duration, radius index, word index)
        for r in range(radii.size):
            w = int(np.argmin(totals[r]))
            if np.isfinite(totals[r, w]) and np.isfinite(durations[r, w]):
                first.append((float(durations[r, w]), r, w))
        turn = self._point_turn(z_from, z_to, exact) if self.turn_in_place else None
        if turn is not None:
            first.append((turn[0], -1, -1))
        first.sort(key=lambda item: item[0])
        if not first or first[0][0] >= budget:
            return
        yield self._build(z_from, z_to, first[0], radii, lengths, exact, turn)
        taken = {(r, w) for _, r, w in first}
        rest = first[1:] + [(float(durations[r, w]), int(r), int(w))
                            for r, w in zip(*np.nonzero(np.isfinite(durations)), strict=True)
                            if (int(r), int(w)) not in taken]
        rest.sort(key=lambda item: item[0])
        for item in rest[: self.alternatives]:
            if item[0] >= budget:
                return
            yield self._build(z_from, z_to, item, radii, lengths, exact, turn)

    def _build(self, z_from: np.ndarray, z_to: np.ndarray, item: tuple[float, int, int],
               radii: np.ndarray, lengths: np.ndarray, exact: bool,
               turn: tuple[float, Edge] | None) -> Edge:
        _, r, w = item
        if r < 0:
            return turn[1]  # the turn on the spot, built whole by _point_turn
        path = DubinsPath((float(z_from[0]), float(z_from[1]), float(z_from[2])),
                          float(radii[r]), WORDS[w], tuple(float(v) for v in lengths[r, w]))
        profile = self._profile(path, z_from, z_to, exact)
        if not exact and profile.length > self.max_length:
            profile = profile.truncated(self.max_length)
        return self._edge(z_from, path, profile)

    def _point_turn(self, z_from: np.ndarray, z_to: np.ndarray,
                    exact: bool) -> tuple[float, Edge] | None:
        """Turn on the spot toward the target, drive straight, turn on the spot to its
        heading: how a walker (or a differential drive) turns around in a corridor.
        Returns the untruncated duration (for ranking) and the edge."""
        if z_from[3] > 1e-12:
            return None
        lim = self.limits
        dx, dy = z_to[0] - z_from[0], z_to[1] - z_from[1]
        d = math.hypot(dx, dy)
        bearing = math.atan2(dy, dx) if d > 1e-9 else float(z_from[2])
        turn1 = wrap_angle(bearing - z_from[2])
        v_end = float(z_to[3]) if exact else min(float(z_to[3]), lim.max_speed)
        if exact and v_end > 0 and abs(wrap_angle(z_to[2] - bearing)) > 1e-6:
            return None  # arriving at speed, the heading must be the bearing
        turn2 = wrap_angle(z_to[2] - bearing) if v_end == 0 else 0.0
        profile = time_optimal([d], [lim.max_speed], 0.0, v_end, lim.max_accel)
        if profile is None and not exact:
            profile, turn2 = time_optimal([d], [lim.max_speed], 0.0, None, lim.max_accel), 0.0
        if profile is None:
            return None
        total = (abs(turn1) + abs(turn2)) / lim.max_turn_rate + profile.duration
        if not exact and d > self.max_length:
            profile, turn2 = profile.truncated(self.max_length), 0.0
        edge = PointTurnEdge.build(self.name, z_from, bearing, turn1, profile, turn2,
                                   lim.max_turn_rate)
        return total, edge

    def _profile(self, path: DubinsPath, z_from: np.ndarray, z_to: np.ndarray,
                 exact: bool) -> SpeedProfile | None:
        lim = self.limits
        arc_speed = min(lim.max_speed, lim.max_turn_rate * path.radius)
        limits = [arc_speed if c != "S" else lim.max_speed for c in path.word]
        v_end = float(z_to[3]) if exact else min(float(z_to[3]), lim.max_speed)
        profile = time_optimal(list(path.lengths), limits, float(z_from[3]), v_end,
                               lim.max_accel)
        if profile is None and not exact:
            profile = time_optimal(list(path.lengths), limits, float(z_from[3]), None,
                                   lim.max_accel)
        return profile

    def _edge(self, z_from: np.ndarray, path: DubinsPath, profile: SpeedProfile) -> Edge:
        if profile.length < path.length:
            path = DubinsPath(path.start, path.radius, path.word,
                              _cut(path.lengths, profile.length))
        end = np.empty(5)
        end[:3] = path.end()
        end[2] = wrap_angle(end[2])
        end[3] = profile.end_speed
        end[TAU] = z_from[TAU]
        edge = UnicycleEdge(self.name, z_from.copy(), end, profile.duration, profile.duration)
        edge.path, edge.profile, edge.max_sagitta = path, profile, self.max_sagitta
        return edge


@njit("float64(float64[:], int64, float64, float64, float64, float64, float64, boolean,"
      " float64[:])", cache=True)
def _word_duration(lengths: np.ndarray, word: int, arc_speed: float, max_speed: float,
                   v_start: float, v_end: float, accel: float, free_end: bool,
                   limits: np.ndarray) -> float:
    """Time-optimal duration along one word (inf: no profile); `limits` is scratch."""
    limits[:] = arc_speed
    if word < 4:  # LSL RSR LSR RSL: the middle segment is straight
        limits[1] = max_speed
    ok, _, t0, _, _, _ = phases(lengths, limits, v_start, v_end, accel)
    if not ok and free_end:
        ok, _, t0, _, _, _ = phases(lengths, limits, v_start, math.nan, accel)
    if not ok:
        return math.inf
    return t0[-1] if t0.size else 0.0


@njit("Tuple((float64[:, :, :], float64[:, :]))(float64[:], float64[:], float64[:], float64,"
      " float64, float64, float64, boolean)", cache=True)
def word_table(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, max_speed: float,
               max_turn_rate: float, accel: float, v_end: float,
               free_end: bool) -> tuple[np.ndarray, np.ndarray]:
    """Every Dubins word for each radius: segment lengths (R, 6, 3), NaN where the word
    does not land, and the time-optimal duration (R, 6) from z_from's speed to v_end,
    inf where no profile exists (`free_end`: then as fast as possible at the end).
    Arcs are limited to the speed the turn-rate limit allows on them."""
    n_r = radii.size
    lengths = np.full((n_r, 6, 3), np.nan)
    durations = np.full((n_r, 6), np.inf)
    limits = np.empty(3)
    for r in range(n_r):
        rows = word_lengths(z_from[0], z_from[1], z_from[2], z_to[0], z_to[1], z_to[2],
                            radii[r])
        arc_speed = min(max_speed, max_turn_rate * radii[r])
        for w in range(6):
            if math.isnan(rows[w, 0]):
                continue
            lengths[r, w] = rows[w]
            durations[r, w] = _word_duration(rows[w], w, arc_speed, max_speed, z_from[3],
                                             v_end, accel, free_end, limits)
    return lengths, durations


@njit("float64[:](float64[:, :], float64[:, :], float64[:], float64, float64, float64,"
      " float64[:])", cache=True)
def fastest_words(starts: np.ndarray, ends: np.ndarray, radii: np.ndarray, max_speed: float,
                  max_turn_rate: float, accel: float, budgets: np.ndarray) -> np.ndarray:
    """(N,) least duration over every word and radius of `word_table` from starts[i]
    exactly onto ends[i] (inf where none lands with a feasible profile). Where that
    least duration is at least budgets[i], the pair may stop early with inf: no word
    is timed that cannot beat the budget at the top speed."""
    out = np.full(starts.shape[0], np.inf)
    limits = np.empty(3)
    for i in range(starts.shape[0]):
        a, b = starts[i], ends[i]
        if not math.hypot(b[0] - a[0], b[1] - a[1]) / max_speed < budgets[i]:
            continue  # every path is at least the straight line
        for r in range(radii.size):
            rows = word_lengths(a[0], a[1], a[2], b[0], b[1], b[2], radii[r])
            totals = rows.sum(axis=1)
            arc_speed = min(max_speed, max_turn_rate * radii[r])
            for w in np.argsort(totals):  # NaN (no word) last
                if not totals[w] / max_speed < min(out[i], budgets[i]):
                    break  # no longer word can be faster at the top speed
                out[i] = min(out[i], _word_duration(rows[w], w, arc_speed, max_speed, a[3],
                                                    b[3], accel, False, limits))
    return out


def min_run_time(length: np.ndarray, v0: np.ndarray, v1: np.ndarray, top: float,
                 accel: float) -> np.ndarray:
    """Least time to cover at least `length` from speed v0 to speed v1 under the top
    speed and acceleration: accelerate, cruise, brake, over no less than the distance
    the speed change itself takes (the time only grows with the distance from there)."""
    v0, v1 = np.broadcast_arrays(np.asarray(v0, dtype=float), np.asarray(v1, dtype=float))
    length = np.maximum(length, np.abs(v1 * v1 - v0 * v0) / (2 * accel))
    peak = np.sqrt((v0 * v0 + v1 * v1) / 2 + accel * length)
    triangle = (2 * peak - v0 - v1) / accel
    cruise = length / top + ((top - v0) ** 2 + (top - v1) ** 2) / (2 * accel * top)
    return np.where(peak <= top, triangle, cruise)


def _cut(lengths: tuple[float, float, float], total: float) -> tuple[float, float, float]:
    out, left = [], total
    for seg in lengths:
        take = min(seg, max(left, 0.0))
        out.append(take)
        left -= take
    return tuple(out)
