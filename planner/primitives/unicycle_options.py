"""The unicycle's ways from one state to another, ranked, timed and swept against the
obstacles in compiled code (numba, cached on disk, compiled at import).

ChooseParent and Rewire try every Near candidate, and each candidate has a dozen Dubins
words: building an edge object for each would cost far more than the search itself.
Here the ranking of the options (`option_table`), each option's cost and its
swept-disc check run on plain arrays; the primitive builds an edge only for the option
the search takes, with the same numbers (the same functions compute them).

An option is a row (rank, radius index, word index): the word indexes WORDS, or is
TURN for a turn on the spot, drive straight, turn on the spot. The rank is the
option's duration (for the turn, its untruncated duration).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.collision import polyline_free
from planner.primitives.dubins import (
    polyline_of,
    word_lands,
    word_lengths_into,
    word_solutions_into,
    wrap_compiled,
)
from planner.primitives.speed_profile import phases_into
from planner.state import TAU, THETA, V, X, Y

#: the word index of a turn on the spot (see the module docstring)
TURN = -1
#: the word index of "no option"
NONE = -2
N_WORDS = 6
#: scratch for timing one word (speed_profile.phases_into's rows and work, the limits)
WORK_SHAPE = (10, 10)


def turn_drive_turn_time(turn1: float, turn2: float, drive_time: float,
                         turn_rate: float) -> float:
    """Duration of turning by turn1 on the spot, driving for drive_time, turning by turn2."""
    return abs(turn1) / turn_rate + drive_time + abs(turn2) / turn_rate


_turn_drive_turn_time = njit(cache=True)(turn_drive_turn_time)  # the one definition, compiled
_wrap = wrap_compiled


@njit("UniTuple(float64, 2)(float64[:], int64, float64, float64, float64, float64, float64,"
      " boolean, float64[:, :])", cache=True)
def word_timing(lengths: np.ndarray, word: int, arc_speed: float, max_speed: float,
                v_start: float, v_end: float, accel: float, free_end: bool,
                work: np.ndarray) -> tuple[float, float]:
    """Time-optimal (duration, length) along one word (duration inf: no profile); the
    length is the profile's, which may differ from the word's by round-off. `work`
    (WORK_SHAPE) is scratch, reused for every word a kernel times."""
    limits = work[9, :3]
    limits[:] = arc_speed
    if word < 4:  # LSL RSR LSR RSL: the middle segment is straight
        limits[1] = max_speed
    ok, rows, _ = phases_into(lengths, limits, v_start, v_end, accel, work[:4], work[4:9])
    if not ok and free_end:
        ok, rows, _ = phases_into(lengths, limits, v_start, math.nan, accel, work[:4],
                                  work[4:9])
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
    turn1 = _wrap(bearing - z_from[THETA])
    v_end = z_to[V] if exact else min(z_to[V], max_speed)
    if exact and v_end > 0 and abs(_wrap(z_to[THETA] - bearing)) > 1e-6:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, math.inf, math.inf
    turn2 = _wrap(z_to[THETA] - bearing) if v_end == 0 else 0.0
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


@njit("int64(float64[:, :], int64, float64, int64, int64)", cache=True)
def _insert_sorted(rows: np.ndarray, n: int, rank: float, r: int, w: int) -> int:
    """Insert (rank, r, w) into rows[:n], sorted by rank, after any equal rank (stable)."""
    k = n
    while k > 0 and rows[k - 1, 0] > rank:
        rows[k, 0], rows[k, 1], rows[k, 2] = rows[k - 1, 0], rows[k - 1, 1], rows[k - 1, 2]
        k -= 1
    rows[k, 0], rows[k, 1], rows[k, 2] = rank, r, w
    return n + 1


@njit("Tuple((float64[:, :], float64[:, :, :]))(float64[:], float64[:], float64[:], float64,"
      " float64, float64, boolean, boolean, int64)", cache=True)
def option_table(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, max_speed: float,
                 turn_rate: float, accel: float, exact: bool, turn_in_place: bool,
                 alternatives: int) -> tuple[np.ndarray, np.ndarray]:
    """The options from z_from to z_to in the order the search tries them, (K, 3) rows
    (rank, radius index, word index), and the words' segment lengths (R, 6, 3).

    First the fastest of: each radius's shortest word, and the turn on the spot where
    the robot may and stands still. Then, for a caller whose first option collided, up
    to `alternatives` more, fastest first, from the rest of those and every other word
    that has a profile. `exact`: onto z_to's speed, else toward it (capped at the top
    speed, free where it cannot be met)."""
    v_end = z_to[V] if exact else min(z_to[V], max_speed)
    lengths, durations = word_table(z_from, z_to, radii, max_speed, turn_rate, accel, v_end,
                                    not exact)
    n_r = radii.size
    first = np.empty((n_r + 1, 3))
    n_first = 0
    for r in range(n_r):
        w_best, best = 0, math.inf
        for w in range(N_WORDS):
            total = lengths[r, w, 0] + lengths[r, w, 1] + lengths[r, w, 2]
            if total < best:  # NaN (no word) never wins
                w_best, best = w, total
        if math.isfinite(best) and math.isfinite(durations[r, w_best]):
            n_first = _insert_sorted(first, n_first, durations[r, w_best], r, w_best)
    if turn_in_place:
        ok, _, _, _, _, _, _, total = point_turn_plan(z_from, z_to, max_speed, turn_rate, accel,
                                                      exact, np.empty(WORK_SHAPE))
        if ok:
            n_first = _insert_sorted(first, n_first, total, -1, TURN)
    out = np.empty((1 + alternatives, 3))
    if n_first == 0:
        return out[:0], lengths
    out[0, 0], out[0, 1], out[0, 2] = first[0, 0], first[0, 1], first[0, 2]
    rest = np.empty((n_first + n_r * N_WORDS, 3))
    n_rest = 0
    for k in range(1, n_first):
        n_rest = _insert_sorted(rest, n_rest, first[k, 0], int(first[k, 1]), int(first[k, 2]))
    for r in range(n_r):
        for w in range(N_WORDS):
            if not math.isfinite(durations[r, w]):
                continue
            taken = False
            for k in range(n_first):
                taken = taken or (first[k, 1] == r and first[k, 2] == w)
            if not taken:
                n_rest = _insert_sorted(rest, n_rest, durations[r, w], r, w)
    n = 1 + min(alternatives, n_rest)
    for k in range(1, n):
        out[k, 0], out[k, 1], out[k, 2] = rest[k - 1, 0], rest[k - 1, 1], rest[k - 1, 2]
    return out[:n], lengths


@njit("int64(float64[:], float64[:], int64, int64, float64[:], float64[:], float64, float64,"
      " float64, float64, float64, float64[:], float64[:, :], float64, float64[:, :])",
      cache=True)
def _exact_option_valid(z_from: np.ndarray, z_to: np.ndarray, r: int, w: int,
                        segments: np.ndarray, radii: np.ndarray, max_speed: float,
                        turn_rate: float, accel: float, budget: float, max_sagitta: float,
                        bounds: np.ndarray, boxes: np.ndarray, radius: float,
                        work: np.ndarray) -> int:
    """Whether the exact option (r, w) (a word's `segments` in metres) is cheaper than
    `budget` (1), free of the obstacles as well (2), or neither (0): the edge the
    primitive would build, swept as `Edge.geometry` sweeps it (a Dubins path cut to its
    profile's length; a turn's straight drive onto z_to)."""
    if w == TURN:
        _, _, _, turn1, turn2, _, drive, _ = point_turn_plan(z_from, z_to, max_speed, turn_rate,
                                                             accel, True, work)
        cost = _turn_drive_turn_time(turn1, turn2, drive, turn_rate)
        if not cost < budget:
            return 0
        pts = np.empty((2, 2))
        pts[0, 0], pts[0, 1], pts[1, 0], pts[1, 1] = z_from[X], z_from[Y], z_to[X], z_to[Y]
        return 2 if polyline_free(pts, bounds, boxes, radius, 0.0) else 1
    seg = segments.copy()
    arc_speed = min(max_speed, turn_rate * radii[r])
    cost, length = word_timing(seg, w, arc_speed, max_speed, z_from[V], z_to[V], accel, False,
                               work)
    if not cost < budget:
        return 0
    if length < seg[0] + seg[1] + seg[2]:  # the profile ends a hair short: so does the path
        left = length
        for k in range(3):
            take = min(seg[k], max(left, 0.0))
            left -= take
            seg[k] = take
    pts, sagitta = polyline_of(z_from[X], z_from[Y], z_from[THETA], radii[r], w, seg, max_sagitta)
    return 2 if polyline_free(pts, bounds, boxes, radius + sagitta, sagitta) else 1


@njit(cache=True)
def _first_exact_option(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray,
                        max_speed: float, turn_rate: float, accel: float, turn_in_place: bool,
                        unit: np.ndarray, segments: np.ndarray, work: np.ndarray
                        ) -> tuple[float, int, int]:
    """(rank, radius index, word index) of the first row of the exact `option_table`,
    word NONE if it has none, without timing the words it would rank after it."""
    best, best_r, best_w = math.inf, -1, NONE
    for r in range(radii.size):
        radius = radii[r]
        word_solutions_into(z_from[X], z_from[Y], z_from[THETA], z_to[X], z_to[Y], z_to[THETA],
                            radius, unit)
        w_short, short = 0, math.inf
        for w in range(N_WORDS):  # the shortest word that lands
            segments[0], segments[1], segments[2] = radius * unit[w, 0], radius * unit[w, 1], \
                radius * unit[w, 2]
            total = segments[0] + segments[1] + segments[2]
            if total < short and word_lands(z_from[X], z_from[Y], z_from[THETA], z_to[X], z_to[Y],
                                            z_to[THETA], radius, w, unit[w]):
                w_short, short = w, total
        if not math.isfinite(short):
            continue
        segments[0], segments[1], segments[2] = radius * unit[w_short, 0], \
            radius * unit[w_short, 1], radius * unit[w_short, 2]
        duration = word_timing(segments, w_short, min(max_speed, turn_rate * radius), max_speed,
                               z_from[V], z_to[V], accel, False, work)[0]
        if math.isfinite(duration) and duration < best:
            best, best_r, best_w = duration, r, w_short
    if turn_in_place:
        ok, _, _, _, _, _, _, total = point_turn_plan(z_from, z_to, max_speed, turn_rate, accel,
                                                      True, work)
        if ok and total < best:
            best, best_r, best_w = total, -1, TURN
    return best, best_r, best_w


@njit("UniTuple(int64, 2)(float64[:], float64[:], float64, float64[:], float64, float64,"
      " float64, boolean, int64, float64, float64[:], float64[:, :], float64)", cache=True)
def first_valid_option(z_from: np.ndarray, z_to: np.ndarray, budget: float,
                       radii: np.ndarray, max_speed: float, turn_rate: float, accel: float,
                       turn_in_place: bool, alternatives: int, max_sagitta: float,
                       bounds: np.ndarray, boxes: np.ndarray, radius: float
                       ) -> tuple[int, int]:
    """(radius index, word index) of the first exact option, in `option_table`'s order,
    that is cheaper than `budget` and collision-free; word NONE when the options run out
    or one that is not cheaper comes first."""
    if z_from[TAU] != z_to[TAU]:
        return -1, NONE  # locomotion keeps tau
    work, unit = np.empty(WORK_SHAPE), np.empty((N_WORDS, 3))
    segments = np.empty(3)
    # the first option alone, as `option_table` ranks it: most often it is taken
    rank, r, w = _first_exact_option(z_from, z_to, radii, max_speed, turn_rate, accel,
                                     turn_in_place, unit, segments, work)
    if w == NONE or not rank < budget:
        return -1, NONE
    if w != TURN:
        word_lengths_into(z_from[X], z_from[Y], z_from[THETA], z_to[X], z_to[Y], z_to[THETA],
                          radii[r], unit)
        segments[0], segments[1], segments[2] = unit[w, 0], unit[w, 1], unit[w, 2]
    verdict = _exact_option_valid(z_from, z_to, r, w, segments, radii, max_speed, turn_rate,
                                  accel, budget, max_sagitta, bounds, boxes, radius, work)
    if verdict != 1:
        return (r, w) if verdict == 2 else (-1, NONE)
    rows, lengths = option_table(z_from, z_to, radii, max_speed, turn_rate, accel, True,
                                 turn_in_place, alternatives)
    for k in range(1, rows.shape[0]):
        if not rows[k, 0] < budget:
            break
        r, w = int(rows[k, 1]), int(rows[k, 2])
        verdict = _exact_option_valid(z_from, z_to, r, w, lengths[r, w] if w != TURN
                                      else segments, radii, max_speed, turn_rate, accel,
                                      budget, max_sagitta, bounds, boxes, radius, work)
        if verdict == 0:
            break
        if verdict == 2:
            return r, w
    return -1, NONE


@njit("Tuple((int64, int64, int64))(float64[:, :], float64[:], float64[:], float64[:],"
      " float64, float64, float64, boolean, int64, float64, float64[:], float64[:, :],"
      " float64)", cache=True)
def first_valid_start(starts: np.ndarray, z_to: np.ndarray, budgets: np.ndarray,
                      radii: np.ndarray, max_speed: float, turn_rate: float, accel: float,
                      turn_in_place: bool, alternatives: int, max_sagitta: float,
                      bounds: np.ndarray, boxes: np.ndarray, radius: float
                      ) -> tuple[int, int, int]:
    """The first start (index, radius index, word index) with a `first_valid_option`
    onto z_to under its budget; index -1 if none."""
    for i in range(starts.shape[0]):
        r, w = first_valid_option(starts[i], z_to, budgets[i], radii, max_speed, turn_rate,
                                  accel, turn_in_place, alternatives, max_sagitta, bounds,
                                  boxes, radius)
        if w != NONE:
            return i, r, w
    return -1, -1, NONE


@njit("Tuple((int64[:], int64[:]))(float64[:], float64[:, :], float64[:], float64[:],"
      " float64, float64, float64, boolean, int64, float64, float64[:], float64[:, :],"
      " float64)", cache=True)
def valid_option_each(z_from: np.ndarray, ends: np.ndarray, budgets: np.ndarray,
                      radii: np.ndarray, max_speed: float, turn_rate: float, accel: float,
                      turn_in_place: bool, alternatives: int, max_sagitta: float,
                      bounds: np.ndarray, boxes: np.ndarray, radius: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """`first_valid_option` from z_from onto each end under its budget: (M,) radius
    indices and (M,) word indices (NONE where there is none)."""
    rs = np.full(ends.shape[0], -1, dtype=np.int64)
    ws = np.full(ends.shape[0], NONE, dtype=np.int64)
    for i in range(ends.shape[0]):
        rs[i], ws[i] = first_valid_option(z_from, ends[i], budgets[i], radii, max_speed,
                                          turn_rate, accel, turn_in_place, alternatives,
                                          max_sagitta, bounds, boxes, radius)
    return rs, ws


@njit("float64[:](float64[:, :], float64[:, :], float64[:], float64, float64, float64,"
      " float64[:])", cache=True)
def fastest_words(starts: np.ndarray, ends: np.ndarray, radii: np.ndarray, max_speed: float,
                  max_turn_rate: float, accel: float, budgets: np.ndarray) -> np.ndarray:
    """(N,) least duration over every word and radius of `word_table` from starts[i]
    exactly onto ends[i] (inf where none lands with a feasible profile). Where that
    least duration is at least budgets[i], the pair may stop early with inf: no word
    is timed that cannot beat the budget at the top speed."""
    out = np.full(starts.shape[0], np.inf)
    work = np.empty(WORK_SHAPE)
    unit, rows, totals = np.empty((N_WORDS, 3)), np.empty((N_WORDS, 3)), np.empty(N_WORDS)
    order = np.empty(N_WORDS, dtype=np.int64)
    for i in range(starts.shape[0]):
        a, b = starts[i], ends[i]
        if not math.hypot(b[X] - a[X], b[Y] - a[Y]) / max_speed < budgets[i]:
            continue  # every path is at least the straight line
        for r in range(radii.size):
            radius = radii[r]
            word_solutions_into(a[X], a[Y], a[THETA], b[X], b[Y], b[THETA], radius, unit)
            n = 0
            for w in range(N_WORDS):  # the words with a solution, shortest first
                rows[w, 0], rows[w, 1], rows[w, 2] = radius * unit[w, 0], \
                    radius * unit[w, 1], radius * unit[w, 2]
                totals[w] = rows[w, 0] + rows[w, 1] + rows[w, 2]
                if math.isnan(totals[w]):
                    continue
                k = n
                while k > 0 and totals[order[k - 1]] > totals[w]:
                    order[k] = order[k - 1]
                    k -= 1
                order[k] = w
                n += 1
            arc_speed = min(max_speed, max_turn_rate * radius)
            for k in range(n):
                w = order[k]
                if not totals[w] / max_speed < min(out[i], budgets[i]):
                    break  # no longer word can be faster at the top speed
                if not word_lands(a[X], a[Y], a[THETA], b[X], b[Y], b[THETA], radius, w, unit[w]):
                    continue  # checked only for the words worth timing
                out[i] = min(out[i], word_timing(rows[w], w, arc_speed, max_speed, a[V],
                                                 b[V], accel, False, work)[0])
    return out

