"""The unicycle's ways from one state to another, ranked and timed in compiled code
(numba, cached on disk, compiled at import).

ChooseParent and Rewire try every Near candidate, and each candidate has a dozen Dubins
words: building an edge object for each would cost far more than the search itself.
Here the ranking of the options (`option_table`) and each pair's least cost
(`fastest_words`) run on plain arrays, and `unicycle_valid` sweeps them against the
obstacles; the primitive builds an edge only for the option the search takes, with the
same numbers (the same functions compute them).

An option is a row (rank, radius index, word index): the word indexes WORDS, or is
TURN for a turn on the spot, drive straight, turn on the spot. The rank is the
option's duration (for the turn, its untruncated duration).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.primitives.dubins import word_lands, word_solutions_into
from planner.primitives.unicycle_timing import (
    N_WORDS,
    WORK_SHAPE,
    point_turn_plan,
    radius_time_bound,
    time_lower_bound,
    word_table,
    word_time_bound,
    word_timing,
)
from planner.state import THETA, V, X, Y

#: the word index of a turn on the spot (see the module docstring)
TURN = -1
#: the word index of "no option"
NONE = -2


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


@njit(cache=True)
def solve_radius(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, r: int,
                  max_speed: float, turn_rate: float, accel: float, unit: np.ndarray,
                  metres: np.ndarray, bound: np.ndarray) -> None:
    """Every word of radius r: unit-radius solutions unit[r] (6, 3) before the landing
    check, segment lengths in metres[r] (6, 3) and `word_time_bound` bound[r] (6,) onto
    z_to's speed."""
    radius = radii[r]
    word_solutions_into(z_from[X], z_from[Y], z_from[THETA], z_to[X], z_to[Y], z_to[THETA],
                        radius, unit[r])
    arc_speed = min(max_speed, turn_rate * radius)
    for w in range(N_WORDS):
        m = metres[r, w]
        m[0], m[1], m[2] = radius * unit[r, w, 0], radius * unit[r, w, 1], radius * unit[r, w, 2]
        bound[r, w] = word_time_bound(m, w, arc_speed, max_speed, z_from[V], z_to[V], accel)


@njit(cache=True)
def solutions(n: int, n_r: int) -> tuple:
    """What is known of the words of n pairs, nothing yet: per pair `solve_radius`'s
    unit, metres and bound (R, 6, 3), (R, 6, 3), (R, 6), `solved` (R,) saying which
    radii they hold, and for those `landing` (R, 6) (-1: not checked yet) and `timing`
    (R, 6, 2) (NaN: not timed yet). A pair's words are solved, checked and timed once,
    whether the cost ranking or the collision check asks first (`pair_solutions`)."""
    return (np.empty((n, n_r, N_WORDS, 3)), np.empty((n, n_r, N_WORDS, 3)),
            np.empty((n, n_r, N_WORDS)), np.zeros((n, n_r), dtype=np.bool_),
            np.empty((n, n_r, N_WORDS), dtype=np.int64), np.empty((n, n_r, N_WORDS, 2)))


@njit(cache=True)
def pair_solutions(known: tuple, i: int) -> tuple:
    """Pair i's part of `solutions`."""
    unit, metres, bound, solved, landing, timing = known
    return unit[i], metres[i], bound[i], solved[i], landing[i], timing[i]


@njit(cache=True)
def forget(known: tuple) -> None:
    """A pair's `solutions` back to nothing known, for the next pair."""
    solved = known[3]
    for r in range(solved.size):
        solved[r] = False


@njit(cache=True)
def solve_once(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, r: int, max_speed: float,
               turn_rate: float, accel: float, unit: np.ndarray, metres: np.ndarray,
               bound: np.ndarray, solved: np.ndarray, landing: np.ndarray,
               timing: np.ndarray) -> None:
    """`solve_radius` of radius r into a pair's `solutions` (none of its words checked
    or timed yet), unless they hold it."""
    if solved[r]:
        return
    solve_radius(z_from, z_to, radii, r, max_speed, turn_rate, accel, unit, metres, bound)
    solved[r] = True
    for w in range(N_WORDS):
        landing[r, w] = -1
        timing[r, w, 0] = math.nan


@njit(cache=True)
def lands(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, r: int, w: int,
          unit: np.ndarray, landing: np.ndarray) -> bool:
    """`word_lands` of word (r, w) of a solved radius, remembered in a pair's `landing`."""
    if landing[r, w] < 0:
        landing[r, w] = word_lands(z_from[X], z_from[Y], z_from[THETA], z_to[X], z_to[Y],
                                   z_to[THETA], radii[r], w, unit[r, w])
    return landing[r, w] == 1


@njit(cache=True)
def timed(z_from: np.ndarray, z_to: np.ndarray, radii: np.ndarray, r: int, w: int,
          max_speed: float, turn_rate: float, accel: float, metres: np.ndarray,
          timing: np.ndarray, work: np.ndarray) -> float:
    """The exact `word_timing` of word (r, w) of a solved radius onto z_to's speed,
    remembered in a pair's `timing` (its duration, and the profile's length)."""
    if math.isnan(timing[r, w, 0]):
        timing[r, w, 0], timing[r, w, 1] = word_timing(
            metres[r, w], w, min(max_speed, turn_rate * radii[r]), max_speed, z_from[V],
            z_to[V], accel, False, work)
    return timing[r, w, 0]


@njit(cache=True)
def _turn_bound(a: np.ndarray, b: np.ndarray, max_speed: float, max_turn_rate: float,
                accel: float, turn_in_place: bool) -> float:
    """What a turn on the spot offers `fastest_word` from a onto b: its `time_lower_bound`
    where the robot may turn on the spot and stands still, else nothing (inf)."""
    if turn_in_place and a[V] <= 1e-12:
        return time_lower_bound(a, b, max_speed, max_turn_rate, accel)
    return math.inf


@njit(cache=True)
def fastest_word_bound(a: np.ndarray, b: np.ndarray, radii: np.ndarray, max_speed: float,
                       max_turn_rate: float, accel: float, turn_in_place: bool) -> float:
    """A lower bound on `fastest_word` from a onto b without solving a word: the least of
    each radius's `radius_time_bound` and a turn on the spot's offer (`_turn_bound`), the
    bounds `fastest_word` starts from. A Near set is ranked by it before any candidate's
    words are solved."""
    out = _turn_bound(a, b, max_speed, max_turn_rate, accel, turn_in_place)
    for r in range(radii.size):
        out = min(out, radius_time_bound(a, b, radii[r], max_speed, max_turn_rate, accel))
    return out


@njit(cache=True)
def fastest_word(a: np.ndarray, b: np.ndarray, radii: np.ndarray, max_speed: float,
                 max_turn_rate: float, accel: float, budget: float, turn_in_place: bool,
                 known: tuple, work: np.ndarray, radius_bound: np.ndarray,
                 radius_order: np.ndarray, order: np.ndarray) -> float:
    """The least duration over every word and radius of `word_table` from a exactly
    onto b (inf where none lands with a feasible profile), with what it solves kept in
    the pair's `solutions` `known`. `turn_in_place`: from a standstill a turn on the
    spot competes, by its `time_lower_bound`. Where that least duration is at least
    `budget` it may stop early with inf: the radii go in the order of their
    `radius_time_bound`, each radius's words in the order of their `word_time_bound`,
    and none is solved or timed whose bound reaches the budget or the fastest found.
    `work`, `radius_bound`, `radius_order` (R,) and `order` (6,) are scratch."""
    n_r = radii.size
    unit, metres, bound, held, landing, timing = known
    out = _turn_bound(a, b, max_speed, max_turn_rate, accel, turn_in_place)
    for r in range(n_r):  # the radii, least bound first
        radius_bound[r] = radius_time_bound(a, b, radii[r], max_speed, max_turn_rate, accel)
        k = r
        while k > 0 and radius_bound[radius_order[k - 1]] > radius_bound[r]:
            radius_order[k] = radius_order[k - 1]
            k -= 1
        radius_order[k] = r
    for q in range(n_r):
        r = radius_order[q]
        if not radius_bound[r] < min(out, budget):
            break
        solve_once(a, b, radii, r, max_speed, max_turn_rate, accel, unit, metres, bound, held,
                   landing, timing)
        n_words = 0
        for w in range(N_WORDS):  # the words with a solution, least bound first
            if not math.isfinite(bound[r, w]):
                continue
            k = n_words
            while k > 0 and bound[r, order[k - 1]] > bound[r, w]:
                order[k] = order[k - 1]
                k -= 1
            order[k] = w
            n_words += 1
        for k in range(n_words):
            w = order[k]
            if not bound[r, w] < min(out, budget):
                break  # no later word can be faster
            if not lands(a, b, radii, r, w, unit, landing):
                continue  # checked only for the words worth timing
            out = min(out, timed(a, b, radii, r, w, max_speed, max_turn_rate, accel, metres,
                                 timing, work))
    return out


@njit("float64[:](float64[:, :], float64[:, :], float64[:], float64, float64, float64,"
      " float64[:], boolean)", cache=True)
def fastest_words(starts: np.ndarray, ends: np.ndarray, radii: np.ndarray, max_speed: float,
                  max_turn_rate: float, accel: float, budgets: np.ndarray,
                  turn_in_place: bool) -> np.ndarray:
    """(N,) `fastest_word` from starts[i] onto ends[i] under budgets[i]; either array
    may be one row, for every pair (and budgets (N,))."""
    n_r = radii.size
    n = max(starts.shape[0], ends.shape[0])
    out = np.empty(n)
    known = pair_solutions(solutions(1, n_r), 0)
    work = np.empty(WORK_SHAPE)
    radius_bound, radius_order = np.empty(n_r), np.empty(n_r, dtype=np.int64)
    order = np.empty(N_WORDS, dtype=np.int64)
    for i in range(n):
        forget(known)
        out[i] = fastest_word(starts[min(i, starts.shape[0] - 1)], ends[min(i, ends.shape[0] - 1)],
                              radii, max_speed, max_turn_rate, accel, budgets[i], turn_in_place,
                              known, work, radius_bound, radius_order, order)
    return out
