"""ChooseParent and Rewire of the unicycle over a whole Near set, each in one compiled
call (numba, cached on disk): the cost ranking, the order it gives and each candidate's
options swept against the obstacles, as `Primitive.choose_parent` and
`Primitive.rewiring` do it pair by pair with `fastest_words` and `valid_options`.

Within a call every candidate's words are solved, checked for landing and timed at
most once (`solutions`): the ranking's least duration and the sweep of the options
share them. Only the taken options' edges are computed (`built_connection`), as
numbers the primitive wraps.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planner.primitive import EPS
from planner.primitives.unicycle_build import META, PHASES_SHAPE, built_connection, built_cost
from planner.primitives.unicycle_options import (
    NONE,
    fastest_word,
    fastest_word_bound,
    forget,
    pair_solutions,
    solutions,
)
from planner.primitives.unicycle_timing import N_WORDS, distance_time_bound
from planner.primitives.unicycle_valid import first_valid_option, option_scratch


@njit(cache=True)
def _ranking_scratch(n_r: int) -> tuple:
    """radius_bound, radius_order, order: the scratch of `fastest_word` besides `work`."""
    return np.empty(n_r), np.empty(n_r, dtype=np.int64), np.empty(N_WORDS, dtype=np.int64)


@njit(cache=True)
def _before(bound: float, k: int, other: float, j: int) -> bool:
    """Whether candidate k with `bound` goes before candidate j with `other`: the
    lesser bound first, ties in position order."""
    return bound < other or (bound == other and k < j)


@njit("Tuple((int64, int64, int64, float64[:, :], float64[:]))(float64[:], float64[:, :],"
      " float64[:], int64[:], float64, float64[:], float64, float64, float64, boolean, int64,"
      " float64, float64[:], float64[:, :], float64)", cache=True)
def cheapest_valid_parent(z_to: np.ndarray, states: np.ndarray, costs: np.ndarray,
                          candidates: np.ndarray, bar: float, radii: np.ndarray,
                          max_speed: float, turn_rate: float, accel: float,
                          turn_in_place: bool, alternatives: int, max_sagitta: float,
                          bounds: np.ndarray, boxes: np.ndarray, radius: float
                          ) -> tuple[int, int, int, np.ndarray, np.ndarray]:
    """`Primitive.choose_parent` for the unicycle: of the candidates (rows of states and
    costs-to-come), those whose cost bound (cost-to-come + `fastest_word` under
    bar - cost-to-come) is below `bar` by EPS are tried in the order of that bound (ties
    in position order) for a `first_valid_option` under bar - cost-to-come - EPS; each
    found lowers the bar to its cost through it, for the rest. Returns the position of
    the last found (-1: none), its option (r, w) and `built_connection`'s numbers.

    The order is found lazily: every candidate gets a lower bound (`fastest_word_bound`
    where `distance_time_bound` leaves it a chance: no word solved), and a candidate's
    `fastest_word` is computed only when that lower bound comes first among the
    candidates not yet tried (a merge of the two orders, `_before`). So the candidates
    go in the same order as if every bound were computed first, and none whose lower
    bound the lowered bar already beats has a word solved; under the lower bar
    `fastest_word` may stop earlier, but exactly where its candidate could no longer
    be tried."""
    n = candidates.shape[0]
    n_r = radii.size
    known = solutions(n, n_r)
    scratch = option_scratch(n_r)
    radius_bound, radius_order, order = _ranking_scratch(n_r)
    least = np.empty(n)
    for k in range(n):  # (the distance alone rules out most where the bar is finite)
        least[k] = costs[candidates[k]] + distance_time_bound(states[candidates[k]], z_to,
                                                              max_speed)
        if least[k] < bar - EPS:
            least[k] = costs[candidates[k]] + fastest_word_bound(
                states[candidates[k]], z_to, radii, max_speed, turn_rate, accel, turn_in_place)
    below = np.flatnonzero(least < bar - EPS)
    by_least = below[np.argsort(least[below], kind="mergesort")]
    ranked, ranked_bound = np.empty(n, dtype=np.int64), np.empty(n)  # [head, tail): by bound
    head = tail = p = 0
    best_k, best_r, best_w = -1, -1, NONE
    phases, meta = np.empty(PHASES_SHAPE), np.empty(META)
    while True:
        if p < by_least.size and (head == tail or _before(least[by_least[p]], by_least[p],
                                                          ranked_bound[head], ranked[head])):
            k = by_least[p]
            p += 1
            if not least[k] < bar - EPS:
                p = by_least.size  # neither it nor any after it can beat the parent found
                continue
            cost = costs[candidates[k]]
            bound = cost + fastest_word(states[candidates[k]], z_to, radii, max_speed,
                                        turn_rate, accel, bar - cost, turn_in_place,
                                        pair_solutions(known, k), scratch[4], radius_bound,
                                        radius_order, order)
            if bound < bar - EPS:
                i = tail
                while i > head and _before(bound, k, ranked_bound[i - 1], ranked[i - 1]):
                    ranked[i], ranked_bound[i] = ranked[i - 1], ranked_bound[i - 1]
                    i -= 1
                ranked[i], ranked_bound[i] = k, bound
                tail += 1
            continue
        if head == tail or not ranked_bound[head] < bar - EPS:
            break  # no candidate left can beat the parent found
        k = ranked[head]
        head += 1
        start, cost = states[candidates[k]], costs[candidates[k]]
        r, w = first_valid_option(start, z_to, bar - cost - EPS, radii, max_speed, turn_rate,
                                  accel, turn_in_place, alternatives, max_sagitta, bounds,
                                  boxes, radius, pair_solutions(known, k), scratch)
        if w == NONE:
            continue
        phases, meta = built_connection(start, z_to, radii, r, w, max_speed, turn_rate, accel)
        best_k, best_r, best_w = k, r, w
        bar = cost + built_cost(w, meta, turn_rate)
    return best_k, best_r, best_w, phases, meta


@njit("Tuple((int64[:], int64[:], int64[:], float64[:, :, :], float64[:, :]))(float64[:],"
      " float64, float64[:, :], float64[:], int64[:], float64[:], float64, float64, float64,"
      " boolean, int64, float64, float64[:], float64[:, :], float64)", cache=True)
def improving_valid_children(z_from: np.ndarray, cost_from: float, states: np.ndarray,
                             costs: np.ndarray, candidates: np.ndarray, radii: np.ndarray,
                             max_speed: float, turn_rate: float, accel: float,
                             turn_in_place: bool, alternatives: int, max_sagitta: float,
                             bounds: np.ndarray, boxes: np.ndarray, radius: float
                             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                        np.ndarray]:
    """`Primitive.rewiring` for the unicycle: the positions of the candidates (rows of
    states and costs-to-come) whose cost bound through z_from (cost_from +
    `fastest_word` under cost - cost_from, unless `distance_time_bound` already rules
    them out) is below their cost by EPS, and per such
    node its `first_valid_option` under cost - cost_from - EPS (word NONE: none) with
    `built_connection`'s numbers of those found."""
    n_r = radii.size
    known = pair_solutions(solutions(1, n_r), 0)
    scratch = option_scratch(n_r)
    radius_bound, radius_order, order = _ranking_scratch(n_r)
    improving = np.empty(candidates.shape[0], dtype=np.int64)
    rs = np.full(candidates.shape[0], -1, dtype=np.int64)
    ws = np.full(candidates.shape[0], NONE, dtype=np.int64)
    phases = np.empty((candidates.shape[0], PHASES_SHAPE[0], PHASES_SHAPE[1]))
    meta = np.empty((candidates.shape[0], META))
    n = 0
    for k in range(candidates.shape[0]):
        end, cost = states[candidates[k]], costs[candidates[k]]
        if not cost_from + distance_time_bound(z_from, end, max_speed) < cost - EPS:
            continue  # (most are ruled out so, before any radius is looked at)
        forget(known)
        if not cost_from + fastest_word(z_from, end, radii, max_speed, turn_rate, accel,
                                        cost - cost_from, turn_in_place, known, scratch[4],
                                        radius_bound, radius_order, order) < cost - EPS:
            continue
        improving[n] = k
        rs[n], ws[n] = first_valid_option(z_from, end, cost - cost_from - EPS, radii, max_speed,
                                          turn_rate, accel, turn_in_place, alternatives,
                                          max_sagitta, bounds, boxes, radius, known, scratch)
        if ws[n] != NONE:
            phases[n], meta[n] = built_connection(z_from, end, radii, rs[n], ws[n], max_speed,
                                                  turn_rate, accel)
        n += 1
    return improving[:n], rs[:n], ws[:n], phases[:n], meta[:n]
