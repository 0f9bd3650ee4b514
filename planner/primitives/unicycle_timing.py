"""How long a unicycle option takes, in compiled code: the exact time-optimal duration
of a Dubins word or of turning on the spot, driving and turning, and admissible lower
bounds on them (never above a computed duration) that let the option search skip words
and radii without solving or timing them.

The choice among options (`unicycle_options`) ranks and prunes by these numbers; the
primitive builds its edges with the same ones.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.compiled_planar import compiled_wrap_angle
from planner.primitives.dubins import word_lengths_into
from planner.primitives.speed_profile import TOL, least_run_time, phases_into
from planner.state import THETA, V, X, Y

#: the number of Dubins words (dubins.WORDS)
N_WORDS = 6
#: scratch for timing one word (speed_profile.phases_into's rows and work, the limits)
WORK_SHAPE = (10, 10)


def turn_drive_turn_time(turn1: float, turn2: float, drive_time: float,
                         turn_rate: float) -> float:
    """Duration of turning by turn1 on the spot, driving for drive_time, turning by turn2."""
    return abs(turn1) / turn_rate + drive_time + abs(turn2) / turn_rate


compiled_turn_drive_turn_time = njit(cache=True)(turn_drive_turn_time)  # the one definition


@njit("Tuple((boolean, int64, float64))(float64[:], int64, float64, float64, float64, float64,"
      " float64, boolean, float64[:, :])", cache=True)
def word_profile(lengths: np.ndarray, word: int, arc_speed: float, max_speed: float,
                 v_start: float, v_end: float, accel: float, free_end: bool,
                 work: np.ndarray) -> tuple[bool, int, float]:
    """The time-optimal profile along one word: arcs at most at arc_speed, the straight
    middle of LSL RSR LSR RSL at max_speed; onto v_end, or where that cannot be met and
    `free_end`, as fast as possible at the end. Returns (feasible, rows, end speed) of
    `phases_into`, whose rows it leaves in work[:4]. `work` (WORK_SHAPE) is scratch,
    reused for every word a kernel times."""
    limits = work[9, :3]
    limits[:] = arc_speed
    if word < 4:  # LSL RSR LSR RSL: the middle segment is straight
        limits[1] = max_speed
    ok, rows, end_speed = phases_into(lengths, limits, v_start, v_end, accel, work[:4],
                                      work[4:9])
    if not ok and free_end:
        ok, rows, end_speed = phases_into(lengths, limits, v_start, math.nan, accel, work[:4],
                                          work[4:9])
    return ok, rows, end_speed


@njit("UniTuple(float64, 2)(float64[:], int64, float64, float64, float64, float64, float64,"
      " boolean, float64[:, :])", cache=True)
def word_timing(lengths: np.ndarray, word: int, arc_speed: float, max_speed: float,
                v_start: float, v_end: float, accel: float, free_end: bool,
                work: np.ndarray) -> tuple[float, float]:
    """(duration, length) of `word_profile` (duration inf: no profile); the length is
    the profile's, which may differ from the word's by round-off."""
    ok, rows, _ = word_profile(lengths, word, arc_speed, max_speed, v_start, v_end, accel,
                               free_end, work)
    if not ok:
        return math.inf, 0.0
    return (work[1, rows - 1], work[0, rows - 1]) if rows else (0.0, 0.0)


@njit("Tuple((boolean, float64, float64, float64, float64, float64, float64, float64))"
      "(float64[:], float64[:], float64, float64, float64, boolean, float64[:, :])", cache=True)
def point_turn_plan(z_from: np.ndarray, z_to: np.ndarray, max_speed: float, turn_rate: float,
                    accel: float, exact: bool, work: np.ndarray
                    ) -> tuple[bool, float, float, float, float, float, float, float]:
    """Turn on the spot toward z_to, drive straight, turn on the spot to its heading,
    from a standstill only. Returns (possible, distance, bearing, turn1, turn2, end
    speed (NaN: as fast as possible), the drive's duration, the untruncated duration).
    Exactly: arriving at speed needs the bearing to be z_to's heading. Toward a sample
    the end speed may be free. `work` (WORK_SHAPE) is scratch."""
    if z_from[V] > 1e-12:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, math.inf, math.inf
    dx, dy = z_to[X] - z_from[X], z_to[Y] - z_from[Y]
    d = math.hypot(dx, dy)
    bearing = math.atan2(dy, dx) if d > 1e-9 else z_from[THETA]
    turn1 = compiled_wrap_angle(bearing - z_from[THETA])
    v_end = z_to[V] if exact else min(z_to[V], max_speed)
    if exact and v_end > 0 and abs(compiled_wrap_angle(z_to[THETA] - bearing)) > 1e-6:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, math.inf, math.inf
    turn2 = compiled_wrap_angle(z_to[THETA] - bearing) if v_end == 0 else 0.0
    lengths, limits = work[9, 0:1], work[9, 1:2]
    lengths[0], limits[0] = d, max_speed
    ok, rows, _ = phases_into(lengths, limits, 0.0, v_end, accel, work[:4], work[4:9])
    if not ok and not exact:
        v_end, turn2 = math.nan, 0.0
        ok, rows, _ = phases_into(lengths, limits, 0.0, v_end, accel, work[:4], work[4:9])
    if not ok:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, math.inf, math.inf
    drive = work[1, rows - 1] if rows else 0.0
    total = (abs(turn1) + abs(turn2)) / turn_rate + drive
    return True, d, bearing, turn1, turn2, v_end, drive, total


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
    lengths = np.empty((n_r, N_WORDS, 3))
    durations = np.full((n_r, N_WORDS), np.inf)
    work = np.empty(WORK_SHAPE)
    for r in range(n_r):
        rows = lengths[r]
        word_lengths_into(z_from[X], z_from[Y], z_from[THETA], z_to[X], z_to[Y], z_to[THETA],
                          radii[r], rows)
        arc_speed = min(max_speed, max_turn_rate * radii[r])
        for w in range(N_WORDS):
            if math.isnan(rows[w, 0]):
                continue
            durations[r, w] = word_timing(rows[w], w, arc_speed, max_speed, z_from[V],
                                          v_end, accel, free_end, work)[0]
    return lengths, durations


@njit(cache=True)
def _shaved(bound: float) -> float:
    """A lower bound on a duration, lowered past the round-off and tolerances (TOL) of
    the computed profiles, so that it never exceeds a computed duration."""
    return bound * (1.0 - 1e-9) - 1e-7


@njit(cache=True)
def word_time_bound(lengths: np.ndarray, word: int, arc_speed: float, max_speed: float,
                    v_start: float, v_end: float, accel: float) -> float:
    """A lower bound on `word_timing`'s duration along a word's segments (metres): each
    segment at its speed limit, and the whole length at least as slow as the speed
    change allows. Inf where the word has no solution, or no profile: ending on an arc
    (the last segment longer than TOL, as `phases_into` keeps them) above its speed limit."""
    total = lengths[0] + lengths[1] + lengths[2]
    if math.isnan(total):
        return math.inf
    if v_end > arc_speed + TOL and (lengths[2] > TOL or (lengths[1] > TOL and word >= 4)
                                    or (lengths[1] <= TOL and lengths[0] > TOL)):
        return math.inf
    straight = lengths[1] if word < 4 else 0.0
    at_limits = (total - straight) / arc_speed + straight / max_speed
    return _shaved(max(at_limits, least_run_time(total, v_start, v_end, max_speed, accel)))


@njit(cache=True)
def distance_time_bound(z_from: np.ndarray, z_to: np.ndarray, max_speed: float) -> float:
    """A lower bound on the duration of every motion from z_from to z_to, at a fraction
    of `radius_time_bound`'s price: the straight line at the top speed (no path is
    shorter, none faster). It never exceeds that bound of any radius, nor
    `time_lower_bound`: a Near set's candidates that it rules out need no more."""
    return _shaved(math.hypot(z_to[X] - z_from[X], z_to[Y] - z_from[Y]) / max_speed)


@njit(cache=True)
def radius_time_bound(z_from: np.ndarray, z_to: np.ndarray, radius: float, max_speed: float,
                      turn_rate: float, accel: float) -> float:
    """A lower bound on the duration of every word of this turning radius from z_from
    exactly onto z_to: its arcs turn at least by the heading change, at most at the arc
    speed, and the whole path is at least the straight line, at the speed change's pace.
    Every word begins with an arc: none has a profile (inf) from above its speed limit
    (`phases_into`'s first test)."""
    arc_speed = min(max_speed, turn_rate * radius)
    if z_from[V] > arc_speed + TOL:
        return math.inf
    d = math.hypot(z_to[X] - z_from[X], z_to[Y] - z_from[Y])
    arcs = radius * abs(compiled_wrap_angle(z_to[THETA] - z_from[THETA]))
    at_limits = arcs / arc_speed + max(d - arcs, 0.0) / max_speed
    return _shaved(max(at_limits, least_run_time(max(d, arcs), z_from[V], z_to[V], max_speed,
                                                 accel)))


@njit("float64(float64[:], float64[:], float64, float64, float64)", cache=True)
def time_lower_bound(z_from: np.ndarray, z_to: np.ndarray, max_speed: float, turn_rate: float,
                     accel: float) -> float:
    """A lower bound on the time of any motion from z_from to z_to: the larger of the
    turn at the top turn rate and the fastest run along the straight line from the start
    speed to the end speed (any path is at least that long, and at least as long as the
    speed change needs)."""
    d = math.hypot(z_to[X] - z_from[X], z_to[Y] - z_from[Y])
    turn = abs(compiled_wrap_angle(z_to[THETA] - z_from[THETA]))
    return max(least_run_time(d, z_from[V], z_to[V], max_speed, accel), turn / turn_rate)


@njit("float64[:](float64[:, :], float64[:, :], float64, float64, float64)", cache=True)
def time_lower_bounds(starts: np.ndarray, ends: np.ndarray, max_speed: float,
                      turn_rate: float, accel: float) -> np.ndarray:
    """`time_lower_bound` of each pair (starts[i], ends[i]); either may be one row."""
    n = max(starts.shape[0], ends.shape[0])
    out = np.empty(n)
    for i in range(n):
        out[i] = time_lower_bound(starts[i if starts.shape[0] > 1 else 0],
                                  ends[i if ends.shape[0] > 1 else 0], max_speed, turn_rate,
                                  accel)
    return out
