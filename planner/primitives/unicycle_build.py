"""An option's edge as numbers, in one compiled call: the speed profile's phases (cut
to the steering range toward a sample), the Dubins segments cut where the profile
ends, and where the motion ends.

The primitive wraps these numbers into its edge objects; computing them here, with the
kernels that time and rank the options, spares Python a dozen small numpy calls per
edge, and the same functions give the same numbers as the ranking used. Steering toward
a sample sweeps its options here too (`first_free_steer`), so that the search's
Steer - ObstacleFree loop builds one edge, the one it takes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.collision import polyline_free
from planner.compiled_planar import compiled_wrap_angle
from planner.primitives.dubins import cut_lengths, path_end, word_lengths_into
from planner.primitives.speed_profile import TOL, phases_into, truncation
from planner.primitives.unicycle_options import NONE, TURN, option_table
from planner.primitives.unicycle_timing import (
    WORK_SHAPE,
    compiled_turn_drive_turn_time,
    point_turn_plan,
    word_profile,
)
from planner.primitives.unicycle_valid import word_free
from planner.state import THETA, V, X, Y

#: a built option's profile phases: rows s0, t0, v0, acc (speed_profile.SpeedProfile)
PHASES_SHAPE = (4, WORK_SHAPE[1])
#: a built option's numbers, META entries: the phases kept, the profile's length,
#: duration and end speed, then for a word its cut segments, for a turn on the spot its
#: bearing, first and second turn, and for both the end pose (x, y, theta wrapped)
META = 10


@njit(cache=True)
def _profile_into(work: np.ndarray, rows: int, v_start: float, end_speed: float,
                  phases: np.ndarray, meta: np.ndarray) -> None:
    """`speed_profile.time_optimal`'s profile from the `rows` phase rows `phases_into`
    left in work[:4]: into phases and meta[:4]."""
    if rows == 0:  # no phases: the robot stays where it is
        phases[:, 0] = 0.0
        phases[2, 0] = v_start
        meta[0], meta[1], meta[2], meta[3] = 1, 0.0, 0.0, v_start
        return
    n = rows - 1
    phases[:, :n] = work[:4, :n]
    meta[0], meta[1], meta[2], meta[3] = n, work[0, n], work[1, n], end_speed


@njit(cache=True)
def _truncate(phases: np.ndarray, meta: np.ndarray, s_max: float) -> None:
    """`SpeedProfile.truncated` of the profile in phases and meta[:4], in place."""
    n = int(meta[0])
    if s_max >= meta[1] - TOL:
        return
    meta[0], meta[2], meta[3] = truncation(phases[0, :n], phases[1, :n], phases[2, :n],
                                           phases[3, :n], s_max)
    meta[1] = s_max


@njit("void(float64[:], float64[:], float64[:], int64, int64, float64[:], float64, float64,"
      " float64, boolean, float64, float64[:, :], float64[:], float64[:, :])", cache=True)
def build_into(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, r: int, w: int,
               segments: np.ndarray, max_speed: float, turn_rate: float, accel: float,
               exact: bool, max_length: float, phases: np.ndarray, meta: np.ndarray,
               work: np.ndarray) -> None:
    """The edge of an option `option_table` offered, (r, w) with the word's segment
    lengths (unused for TURN), into phases (PHASES_SHAPE) and meta (META). `exact`: onto
    z_to, else toward it (its speed capped at the top speed, free where it cannot be met,
    and no farther than max_length). `work` (WORK_SHAPE) is scratch."""
    if w == TURN:
        _, d, bearing, turn1, turn2, v_end, _, _ = point_turn_plan(
            z_from, z_to, max_speed, turn_rate, accel, exact, work)
        drive, limit = work[9, 0:1], work[9, 1:2]
        drive[0], limit[0] = d, max_speed
        _, rows, end_speed = phases_into(drive, limit, 0.0, v_end, accel, work[:4], work[4:9])
        _profile_into(work, rows, 0.0, end_speed, phases, meta)
        if not exact and d > max_length:
            _truncate(phases, meta, max_length)
            turn2 = 0.0
        meta[4], meta[5], meta[6] = bearing, turn1, turn2
        meta[7] = z_from[X] + meta[1] * math.cos(bearing)
        meta[8] = z_from[Y] + meta[1] * math.sin(bearing)
        meta[9] = compiled_wrap_angle(bearing + turn2)
        return
    radius = radii[r]
    v_end = z_to[V] if exact else min(z_to[V], max_speed)
    _, rows, end_speed = word_profile(segments, w, min(max_speed, turn_rate * radius),
                                      max_speed, z_from[V], v_end, accel, not exact, work)
    _profile_into(work, rows, z_from[V], end_speed, phases, meta)
    if not exact and meta[1] > max_length:
        _truncate(phases, meta, max_length)
    seg = meta[4:7]
    seg[:] = segments
    if meta[1] < seg[0] + seg[1] + seg[2]:  # the profile ends short: so does the path
        cut_lengths(seg, meta[1])
    x, y, theta = path_end(z_from[X], z_from[Y], z_from[THETA], radius, w, seg[0], seg[1],
                           seg[2])
    meta[7], meta[8], meta[9] = x, y, compiled_wrap_angle(theta)


@njit(cache=True)
def built_cost(w: int, meta: np.ndarray, turn_rate: float) -> float:
    """The cost of the edge of option w that `build_into`'s meta describe, as the
    primitive's edge has it: its duration, for a turn on the spot the turns' as well."""
    if w == TURN:
        return compiled_turn_drive_turn_time(meta[5], meta[6], meta[2], turn_rate)
    return meta[2]


@njit(cache=True)
def _build_row(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, row: np.ndarray,
               lengths: np.ndarray, max_speed: float, turn_rate: float, accel: float,
               exact: bool, max_length: float, phases: np.ndarray, meta: np.ndarray,
               work: np.ndarray) -> None:
    """`build_into` of an `option_table` row, with its word's segment `lengths`."""
    r, w = max(int(row[1]), 0), int(row[2])  # a turn's row has no radius, no word
    build_into(z_from, z_to, radii, r, w, lengths[r, max(w, 0)], max_speed, turn_rate, accel,
               exact, max_length, phases, meta, work)


@njit("Tuple((float64[:, :], float64[:, :, :], float64[:, :]))(float64[:], float64[:],"
      " float64[:], float64, float64, float64, boolean, boolean, int64, float64)", cache=True)
def built_options(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, max_speed: float,
                  turn_rate: float, accel: float, exact: bool, turn_in_place: bool,
                  alternatives: int, max_length: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`option_table`'s rows (K, 3) and each one's `build_into` numbers: phases
    (K, *PHASES_SHAPE) and meta (K, META)."""
    rows, lengths = option_table(z_from, z_to, radii, max_speed, turn_rate, accel, exact,
                                 turn_in_place, alternatives)
    k = rows.shape[0]
    phases, meta = np.empty((k, PHASES_SHAPE[0], PHASES_SHAPE[1])), np.empty((k, META))
    work = np.empty(WORK_SHAPE)
    for i in range(k):
        _build_row(z_from, z_to, radii, rows[i], lengths, max_speed, turn_rate, accel, exact,
                   max_length, phases[i], meta[i], work)
    return rows, phases, meta


@njit("Tuple((float64[:, :], float64[:]))(float64[:], float64[:], float64[:], int64, int64,"
      " float64, float64, float64)", cache=True)
def built_connection(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, r: int, w: int,
                     max_speed: float, turn_rate: float, accel: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    """`build_into`'s phases and meta of the exact option (r, w) onto z_to, its word
    solved here (`word_lengths`)."""
    phases, meta = np.empty(PHASES_SHAPE), np.empty(META)
    words = np.empty((6, 3))
    if w != TURN:
        word_lengths_into(z_from[X], z_from[Y], z_from[THETA], z_to[X], z_to[Y], z_to[THETA],
                          radii[r], words)
    build_into(z_from, z_to, radii, max(r, 0), w, words[max(w, 0)], max_speed, turn_rate,
               accel, True, math.inf, phases, meta, np.empty(WORK_SHAPE))
    return phases, meta


@njit(cache=True)
def built_free(z_from: np.ndarray, radii: np.ndarray, r: int, w: int, meta: np.ndarray,
               max_sagitta: float, bounds: np.ndarray, boxes: np.ndarray, radius: float
               ) -> bool:
    """The swept-disc verdict of the edge of option (r, w) that `build_into`'s meta
    describe, as `UnicycleLocomotion.valid` has it: a word's path (`word_free`), a
    turn's straight drive (`polyline_free`, the turns on the spot sweep nothing new)."""
    if w == TURN:
        pts = np.empty((2, 2))
        pts[0, 0], pts[0, 1], pts[1, 0], pts[1, 1] = z_from[X], z_from[Y], meta[7], meta[8]
        return polyline_free(pts, bounds, boxes, radius, 0.0)
    return word_free(z_from, radii[r], w, meta[4:7], max_sagitta, bounds, boxes, radius)


@njit("Tuple((int64, int64, int64, float64[:, :], float64[:]))(float64[:], float64[:],"
      " float64[:], float64, float64, float64, boolean, int64, float64, float64, float64[:],"
      " float64[:, :], float64)", cache=True)
def first_free_steer(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray,
                     max_speed: float, turn_rate: float, accel: float, turn_in_place: bool,
                     alternatives: int, max_length: float, max_sagitta: float,
                     bounds: np.ndarray, boxes: np.ndarray, radius: float
                     ) -> tuple[int, int, int, np.ndarray, np.ndarray]:
    """The first of `built_options`' options toward z_to (not exact) that is free of the
    obstacles (`built_free`): its position among them (-1: none), its (r, w) and
    `build_into`'s numbers. Each option is built only when the ones before it collided."""
    rows, lengths = option_table(z_from, z_to, radii, max_speed, turn_rate, accel, False,
                                 turn_in_place, alternatives)
    phases, meta, work = np.empty(PHASES_SHAPE), np.empty(META), np.empty(WORK_SHAPE)
    for k in range(rows.shape[0]):
        _build_row(z_from, z_to, radii, rows[k], lengths, max_speed, turn_rate, accel, False,
                   max_length, phases, meta, work)
        r, w = int(rows[k, 1]), int(rows[k, 2])
        if built_free(z_from, radii, r, w, meta, max_sagitta, bounds, boxes, radius):
            return k, r, w, phases, meta
    return -1, -1, NONE, phases, meta
