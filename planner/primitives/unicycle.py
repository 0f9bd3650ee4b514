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

from planner.image_space import TAU, ImageSpace
from planner.planar import wrap_angle, wrap_angles
from planner.primitive import Edge, Primitive
from planner.primitives.dubins import DubinsPath, all_paths, shortest_path
from planner.primitives.speed_profile import SpeedProfile, time_optimal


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
                 stop_probability: float = 0.2, name: str = "locomotion",
                 sheets: tuple[float, ...] = (0.0,), max_sagitta: float = 0.003,
                 alternatives: int = 3, turn_in_place: bool = False):
        self.name = name
        self.space = space
        self.limits = limits
        self.max_length = max_length
        self.stop_probability = stop_probability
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
        if rng.random() < self.stop_probability:
            z[3] = 0.0  # stops are points of measure zero: draw them on purpose
        z[TAU] = np.nan  # the nearest node's tau carries on
        return z

    def cost_many(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Lower bound on time: the straight distance at full speed."""
        d = np.hypot(ends[:, 0] - starts[:, 0], ends[:, 1] - starts[:, 1])
        return d / self.limits.max_speed

    def steer(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        return next(self.steer_options(z_from, z_to), None)

    def connect(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        return next(self.connect_options(z_from, z_to), None)

    def steer_options(self, z_from: np.ndarray, z_to: np.ndarray) -> Iterator[Edge]:
        yield from self._options(z_from, z_to, exact=False)

    def connect_options(self, z_from: np.ndarray, z_to: np.ndarray) -> Iterator[Edge]:
        if z_from[TAU] != z_to[TAU]:
            return
        for edge in self._options(z_from, z_to, exact=True):
            edge.end = z_to.copy()  # equal up to round-off; keep the node's exact state
            yield edge

    def _options(self, z_from: np.ndarray, z_to: np.ndarray, exact: bool) -> Iterator[Edge]:
        """The fastest edge first: the shortest word for each radius (and a turn on the
        spot when the robot may and stands still). Only if the caller asks for more (the
        first collided) the other words follow, fastest first, up to `alternatives`."""
        first = []
        for radius in self.limits.radii():
            path = shortest_path(z_from, z_to, radius)
            profile = self._profile(path, z_from, z_to, exact) if path else None
            if profile is not None:
                first.append((profile.duration, path, profile))
        turn = self._point_turn(z_from, z_to, exact) if self.turn_in_place else None
        if turn is not None:
            first.append((turn[0], None, turn[1]))
        first.sort(key=lambda item: item[0])
        if not first:
            return
        yield self._build(z_from, first[0], exact)
        rest = [item for item in first[1:]]
        for radius in self.limits.radii():
            for path in all_paths(z_from, z_to, radius):
                if any(path == item[1] for item in first):
                    continue
                profile = self._profile(path, z_from, z_to, exact)
                if profile is not None:
                    rest.append((profile.duration, path, profile))
        rest.sort(key=lambda item: item[0])
        for item in rest[: self.alternatives]:
            yield self._build(z_from, item, exact)

    def _build(self, z_from: np.ndarray, item: tuple, exact: bool) -> Edge:
        _, path, profile = item
        if path is None:
            return profile  # a ready PointTurnEdge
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


def _cut(lengths: tuple[float, float, float], total: float) -> tuple[float, float, float]:
    out, left = [], total
    for seg in lengths:
        take = min(seg, max(left, 0.0))
        out.append(take)
        left -= take
    return tuple(out)
