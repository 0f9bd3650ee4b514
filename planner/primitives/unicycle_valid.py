"""The first option of a pair that beats its budget and is free of the obstacles, in
compiled code (numba, cached on disk): what ChooseParent and Rewire ask of every Near
candidate in turn.

The options go in `option_table`'s order, but no word is solved, checked for landing,
timed or swept that cannot change the answer (see `first_valid_option`); each option
is swept as the edge the primitive would build is (`Edge.geometry`), with the
polyline's vertices computed in an order that finds a collision after a few.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.collision import (
    point_clear,
    point_in_bounds,
    polyline_free,
    segment_clear,
    segments_clear,
)
from planner.primitives.dubins import chord_mark, cut_lengths, polyline_frames, vertex_at
from planner.primitives.unicycle_options import (
    NONE,
    TURN,
    forget,
    lands,
    pair_solutions,
    solutions,
    solve_once,
    timed,
)
from planner.primitives.unicycle_timing import (
    N_WORDS,
    WORK_SHAPE,
    compiled_turn_drive_turn_time,
    point_turn_plan,
    radius_time_bound,
)
from planner.state import TAU, THETA, X, Y


@njit(cache=True)
def _shortest_landing(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, r: int,
                      known: tuple) -> int:
    """The word of solved radius r that lands with the least total length (the first of
    equal ones; -1: none lands): the words are checked shortest first, so that few are
    (`known`: the pair's `solutions`)."""
    unit, metres, landing = known[0], known[1], known[4]
    while True:
        w_short, short = -1, math.inf
        for w in range(N_WORDS):
            total = metres[r, w, 0] + metres[r, w, 1] + metres[r, w, 2]
            if total < short and landing[r, w] != 0:  # (NaN: no word, never shorter)
                w_short, short = w, total
        if w_short < 0 or lands(z_from, z_to, radii, r, w_short, unit, landing):
            return w_short


@njit(cache=True)
def _option_free(z_from: np.ndarray, z_to: np.ndarray, r: int, w: int, metres: np.ndarray,
                 timing: np.ndarray, radii: np.ndarray, max_speed: float, turn_rate: float,
                 accel: float, budget: float, max_sagitta: float, bounds: np.ndarray,
                 boxes: np.ndarray, radius: float, work: np.ndarray, vertices: np.ndarray,
                 frames: np.ndarray) -> int:
    """Whether the exact option (r, w), a timed word or the turn, is cheaper than
    `budget` (1), free of the obstacles as well (2), or neither (0): the edge the
    primitive would build, swept as `Edge.geometry` sweeps it (a Dubins path cut to its
    profile's length; a turn's straight drive onto z_to). `work`, `vertices` and
    `frames` are scratch (see `_word_free`)."""
    if w == TURN:
        _, _, _, turn1, turn2, _, drive, _ = point_turn_plan(z_from, z_to, max_speed, turn_rate,
                                                             accel, True, work)
        cost = compiled_turn_drive_turn_time(turn1, turn2, drive, turn_rate)
        if not cost < budget:
            return 0
        pts = np.empty((2, 2))
        pts[0, 0], pts[0, 1], pts[1, 0], pts[1, 1] = z_from[X], z_from[Y], z_to[X], z_to[Y]
        return 2 if polyline_free(pts, bounds, boxes, radius, 0.0) else 1
    if not timing[r, w, 0] < budget:
        return 0
    seg = work[9, 4:7]
    seg[0], seg[1], seg[2] = metres[r, w, 0], metres[r, w, 1], metres[r, w, 2]
    length = timing[r, w, 1]
    if length < seg[0] + seg[1] + seg[2]:  # the profile ends a hair short: so does the path
        cut_lengths(seg, length)
    return 2 if _word_free(z_from, radii[r], w, seg, max_sagitta, bounds, boxes, radius, vertices,
                           frames) else 1


@njit(cache=True)
def _word_free(z_from: np.ndarray, turn_radius: float, w: int, seg: np.ndarray,
               max_sagitta: float, bounds: np.ndarray, boxes: np.ndarray, radius: float,
               vertices: np.ndarray, frames: np.ndarray) -> bool:
    """`polyline_free` of the word's `polyline_of`, computing its vertices in a spread
    order (every 2^k-th first, then the ones halfway between, ...; the start, a node of
    the tree, last) and stopping at the first one out of bounds or inside a box: where
    a path collides, a few vertices tell, and the verdict is the same in any order.
    A straight middle is one chord, which crosses a box between vertices that are clear
    of it more often than not: it is tested first, ahead of them all.
    `vertices` (K, 2) and `frames` (6, 5) are scratch."""
    m, sagitta = polyline_frames(z_from[X], z_from[Y], z_from[THETA], turn_radius, w, seg,
                                 max_sagitta, frames)
    pts = vertices if vertices.shape[0] >= m else np.empty((m, 2))
    r = radius + sagitta
    r2 = r * r
    if w < 4 and frames[4, 1] == 1.0:  # (LSL RSR LSR RSL: the middle, if any, is straight)
        j = int(frames[4, 0])  # its chord runs from vertex j to j + 1
        ax, ay = vertex_at(frames, seg, chord_mark(frames, seg, j))
        bx, by = vertex_at(frames, seg, chord_mark(frames, seg, j + 1))
        if not (point_in_bounds(ax, ay, bounds, sagitta)
                and point_in_bounds(bx, by, bounds, sagitta)
                and segment_clear(ax, ay, bx, by, boxes, r)):
            return False
    gap = 1
    while gap * 2 < m:
        gap *= 2
    start, step = gap, gap  # the multiples of gap, then those of each half with an odd factor
    while True:
        for i in range(start, m, step):
            x, y = vertex_at(frames, seg, chord_mark(frames, seg, i))
            if not (point_in_bounds(x, y, bounds, sagitta) and point_clear(x, y, boxes, r2)):
                return False
            pts[i, 0], pts[i, 1] = x, y
        if start == 0:
            break
        gap //= 2
        start, step = gap, 2 * gap  # (gap 0: the start alone)
        if gap == 0:
            step = m
    return m == 1 or segments_clear(pts[:m], boxes, r)


@njit("boolean(float64[:], float64, int64, float64[:], float64, float64[:], float64[:, :],"
      " float64)", cache=True)
def word_free(pose: np.ndarray, turn_radius: float, w: int, seg: np.ndarray,
              max_sagitta: float, bounds: np.ndarray, boxes: np.ndarray, radius: float) -> bool:
    """`_word_free` of the path of word w with segments seg from pose (x, y, theta), with
    its own scratch: the swept-disc verdict of a Dubins edge on its own."""
    return _word_free(pose, turn_radius, w, seg, max_sagitta, bounds, boxes, radius,
                      np.empty((256, 2)), np.empty((6, 5)))


@njit("int64(float64[:, :], int64, float64, int64, int64, int64)", cache=True)
def _insert_option(rows: np.ndarray, n: int, rank: float, key: int, r: int, w: int) -> int:
    """Insert (rank, key, r, w) into rows[:n], sorted by rank, then by key."""
    k = n
    while k > 0 and (rows[k - 1, 0] > rank or (rows[k - 1, 0] == rank and rows[k - 1, 1] > key)):
        for c in range(4):
            rows[k, c] = rows[k - 1, c]
        k -= 1
    rows[k, 0], rows[k, 1], rows[k, 2], rows[k, 3] = rank, key, r, w
    return n + 1


@njit(cache=True)
def first_valid_option(z_from: np.ndarray, z_to: np.ndarray, budget: float,
                       radii: np.ndarray, max_speed: float, turn_rate: float, accel: float,
                       turn_in_place: bool, alternatives: int, max_sagitta: float,
                       bounds: np.ndarray, boxes: np.ndarray, radius: float, known: tuple,
                       scratch: tuple) -> tuple[int, int]:
    """(radius index, word index) of the first exact option, in `option_table`'s order,
    that is cheaper than `budget` and collision-free; word NONE when the options run out
    or one that is not cheaper comes first. No word is solved, timed or checked for
    landing that cannot beat `budget` (its radius's or its own bound reaches it): such
    a word would end the search wherever it ranked. `known`: the pair's `solutions`
    (what is solved stays there); `scratch`: `option_scratch`."""
    if z_from[TAU] != z_to[TAU]:
        return -1, NONE  # locomotion keeps tau
    live, shortest, rows, pending, work, vertices, frames = scratch
    unit, metres, bound, held, landing, timing = known
    n_r = radii.size
    # the first option: the fastest of each radius's shortest word (and the turn)
    best, best_r, best_w = math.inf, -1, NONE
    for r in range(n_r):
        live[r] = radius_time_bound(z_from, z_to, radii[r], max_speed, turn_rate, accel) < budget
        if not live[r]:  # no word of this radius can beat the budget
            shortest[r] = -1
            continue
        solve_once(z_from, z_to, radii, r, max_speed, turn_rate, accel, unit, metres, bound,
                   held, landing, timing)
        w_short = _shortest_landing(z_from, z_to, radii, r, known)
        shortest[r] = w_short
        if w_short < 0 or not bound[r, w_short] < min(budget, best):
            continue  # it cannot beat the budget (first or not, it ends the search) or best
        duration = timed(z_from, z_to, radii, r, w_short, max_speed, turn_rate, accel, metres,
                         timing, work)
        if math.isfinite(duration) and duration < best:
            best, best_r, best_w = duration, r, w_short
    turn_rank = math.inf
    if turn_in_place:
        ok, _, _, _, _, _, _, total = point_turn_plan(z_from, z_to, max_speed, turn_rate, accel,
                                                      True, work)
        if ok:
            turn_rank = total
            if total < best:
                best, best_r, best_w = total, -1, TURN
    if best_w == NONE or not best < budget:
        return -1, NONE
    verdict = _option_free(z_from, z_to, best_r, best_w, metres, timing, radii, max_speed,
                           turn_rate, accel, budget, max_sagitta, bounds, boxes, radius, work,
                           vertices, frames)
    if verdict != 1:
        return (best_r, best_w) if verdict == 2 else (-1, NONE)
    # the alternatives that beat the budget, in `option_table`'s order (rank, then key:
    # the other first options by their place in it, then every other word after them).
    # The words go in the order of their bounds (`pending`), and one is timed only
    # while the next option known could still be preceded by it: its duration is at
    # least its bound, so the options tried are those timing every word would give.
    n_pending = 0
    for r in range(n_r):
        if not live[r]:
            continue
        for w in range(N_WORDS):
            if not (r == best_r and w == best_w) and bound[r, w] < budget:
                n_pending = _insert_option(pending, n_pending, bound[r, w], 0, r, w)
    n = 0
    if best_w != TURN and turn_rank < budget:
        n = _insert_option(rows, n, turn_rank, n_r, -1, TURN)
    p = 0
    for k in range(alternatives):
        while p < n_pending and (k == n or not rows[k, 0] < pending[p, 0]):
            r, w = int(pending[p, 2]), int(pending[p, 3])
            p += 1
            if not lands(z_from, z_to, radii, r, w, unit, landing):
                continue
            duration = timed(z_from, z_to, radii, r, w, max_speed, turn_rate, accel, metres,
                             timing, work)
            if duration < budget:  # at least rows[k]'s rank: it goes after rows[:k]
                key = r if w == shortest[r] else n_r + 1 + r * N_WORDS + w
                n = _insert_option(rows, n, duration, key, r, w)
        if k == n:
            break
        r, w = int(rows[k, 2]), int(rows[k, 3])
        verdict = _option_free(z_from, z_to, r, w, metres, timing, radii, max_speed, turn_rate,
                               accel, budget, max_sagitta, bounds, boxes, radius, work,
                               vertices, frames)
        if verdict == 0:
            break
        if verdict == 2:
            return r, w
    return -1, NONE


@njit(cache=True)
def option_scratch(n_r: int) -> tuple:
    """live, shortest, rows, pending, work, vertices, frames: the scratch of
    `first_valid_option`, for a kernel to reuse across calls."""
    return (np.empty(n_r, dtype=np.bool_), np.empty(n_r, dtype=np.int64),
            np.empty((n_r * N_WORDS + 1, 4)), np.empty((n_r * N_WORDS, 4)), np.empty(WORK_SHAPE),
            np.empty((256, 2)), np.empty((6, 5)))


@njit("Tuple((int64[:], int64[:]))(float64[:, :], float64[:, :], float64[:], float64[:],"
      " float64, float64, float64, boolean, int64, float64, float64[:], float64[:, :],"
      " float64, boolean)", cache=True)
def valid_options(starts: np.ndarray, ends: np.ndarray, budgets: np.ndarray,
                  radii: np.ndarray, max_speed: float, turn_rate: float, accel: float,
                  turn_in_place: bool, alternatives: int, max_sagitta: float,
                  bounds: np.ndarray, boxes: np.ndarray, radius: float, first_only: bool
                  ) -> tuple[np.ndarray, np.ndarray]:
    """`first_valid_option` from starts[i] onto ends[i] under budgets[i] (either array
    may be one row, for every pair): (N,) radius indices and (N,) word indices (NONE
    where there is none). `first_only` (ChooseParent): stop at the first pair that has
    one, the rest left NONE."""
    n = max(starts.shape[0], ends.shape[0])
    rs = np.full(n, -1, dtype=np.int64)
    ws = np.full(n, NONE, dtype=np.int64)
    known = pair_solutions(solutions(1, radii.size), 0)
    scratch = option_scratch(radii.size)
    for i in range(n):
        forget(known)
        rs[i], ws[i] = first_valid_option(starts[min(i, starts.shape[0] - 1)],
                                          ends[min(i, ends.shape[0] - 1)], budgets[i], radii,
                                          max_speed, turn_rate, accel, turn_in_place,
                                          alternatives, max_sagitta, bounds, boxes, radius,
                                          known, scratch)
        if first_only and ws[i] != NONE:
            break
    return rs, ws
