"""The members of one image space, with a grid over their weighted coordinates so that
Nearest and Near stay cheap on large trees.

A query answers exactly, in one compiled call: the k nearest members within a range
(ties at the k-th taken in insertion order), in insertion order; or the nearest one.
Members are measured in the space's metric (`squared_distances`, to the last bit), so
neighbours, and plans, are the same as a brute-force scan's.

Coordinates are stored one row per axis, so that a scan measures a run of members with
loops the compiler vectorises. The grid (planner/neighbour_grid.py) holds the members
up to its size cell by cell; the newest members, not yet in it, are scanned whole;
below MIN_INDEXED members there is no grid and every member is (where a filter admits
some, only those: their coordinates gathered first). The grid is rebuilt, in linear
time, whenever the tail outgrows a fixed share of it.
A query with k nearest guesses its ball from the last k-th distance and widens it until
it holds k members (or reaches the range), inside the same compiled call.
A filter of candidates (`admit`, a function of the members' states) is asked once per
query, about every member, since it is plain numpy; the states are stored one column
per value, so that it reads each value of them all as one run.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

from planner.neighbour_grid import Grid, ball, collect
from planner.neighbour_selection import first_k_in_order
from planner.state import STATE_SIZE

#: below this many members a brute-force scan is as fast as any query
MIN_INDEXED = 2048
#: the unindexed tail may grow to this share of the indexed members before a rebuild
TAIL_SHARE = 1 / 64
#: a ball that holds too few members is widened by at least this factor, by this one
#: if it holds none, and by at most this one
WIDEN, WIDEN_EMPTY, WIDEN_MOST = 1.15, 2.25, 5.0
#: the first guess of a k-nearest ball is the last k-th distance times this
BALL_SLACK = 1.1

Admit = Callable[[np.ndarray], np.ndarray]


class NeighbourIndex:
    """`periods`: per coordinate, the period of a circular (weighted) coordinate, 0 for
    a plain one; distances are the image space's (`squared_distances`). Each member
    keeps its full state (`state_size` values) beside its coordinates, so that a filter
    of candidates reads the members' states as they lie, not gathered from the tree."""

    def __init__(self, dimension: int, periods: np.ndarray, capacity: int = 1024,
                 state_size: int = STATE_SIZE):
        self.ids = np.zeros(capacity, dtype=np.int64)
        self.coords = np.zeros((dimension, capacity))  # one row per coordinate
        self.states = _state_rows(capacity, state_size)
        self.n = 0
        self._periods = np.asarray(periods, dtype=np.float64)
        #: the last k-th distance, by kind of query (`_slot`); 0 while none
        self._guess = np.zeros(4)
        self._grid = Grid(self.coords[:, :0], self._periods)  # (empty: none)
        self._everyone = np.zeros(0, dtype=np.bool_)  # (no filter)
        #: a query's buffers: the metric's work rows, the candidates' distances and room
        #: for the coordinates of the admitted members (`_scan_admitted`); positions
        self._work = np.empty((4 + dimension, capacity))
        self._pos = np.empty(capacity, dtype=np.int64)

    def add(self, node: int, coord: np.ndarray, state: np.ndarray) -> None:
        """A new member (`extend` with one)."""
        if self.n == self.ids.shape[0]:
            self._grow()
        self.ids[self.n] = node
        self.coords[:, self.n] = coord
        self.states[self.n] = state
        self.n += 1
        self._regrid()

    def extend(self, nodes: np.ndarray, coords: np.ndarray, states: np.ndarray) -> None:
        """New members, in their order (coordinates and states one row per member), as
        many `add`s would insert them: queries answer the same (the grid, which only
        speeds them, is rebuilt once at most)."""
        end = self.n + len(nodes)
        while end > self.ids.shape[0]:
            self._grow()
        self.ids[self.n:end] = nodes
        self.coords[:, self.n:end] = coords.T
        self.states[self.n:end] = states
        self.n = end
        self._regrid()

    def _regrid(self) -> None:
        """Past MIN_INDEXED members, rebuild the grid once the tail outgrows its share."""
        size = self._grid.size
        if self.n >= MIN_INDEXED and self.n - size > TAIL_SHARE * size:
            self._grid = Grid(self.coords[:, : self.n], self._periods)

    def members(self) -> tuple[np.ndarray, np.ndarray]:
        """Ids and coordinates (one row per member) in insertion order."""
        return self.ids[: self.n], self.coords[:, : self.n].T

    def closest(self, coord: np.ndarray, admit: Admit | None = None) -> int | None:
        """The id of the member nearest to `coord` (of equally near ones the first
        inserted), among those `admit(states)` admits if given; None if there is none."""
        node = self._ask(_closest, coord, 1, 0.0, np.inf, admit)
        return node if node >= 0 else None

    def nearest(self, coord: np.ndarray, k: int, radius: float = np.inf,
                admit: Admit | None = None) -> np.ndarray:
        """Ids, in insertion order, of the k members nearest to `coord` among those within
        `radius` (fewer if fewer are; ties at the k-th broken by insertion order: a
        stable sort's first k), among those `admit(states)` admits if given."""
        return self._ask(_nearest, coord, k, 0.0, radius, admit)

    def within(self, coord: np.ndarray, radius: float, admit: Admit | None = None,
               at_most: int | None = None) -> np.ndarray:
        """Ids, in insertion order, of every member within `radius` of `coord` (only the
        `at_most` nearest of them, as `nearest` takes them, if given); `admit(states)`
        -> bool mask of the members' full states, if given, keeps only those it admits."""
        k = self.n if at_most is None else at_most
        return self._ask(_nearest, coord, k, radius, radius, admit)

    def _ask(self, query: Callable[..., int | np.ndarray], coord: np.ndarray, k: int,
             start: float, limit: float, admit: Admit | None) -> int | np.ndarray:
        """`query` (`_closest` or `_nearest`) of the members that `admit` admits."""
        keep = self._everyone if admit is None else admit(self.states[: self.n])
        return query(coord, k, start, limit, keep, self._guess, self.ids, self.coords,
                     self.n, self._periods, *self._grid.arrays, self._work, self._pos)

    def _grow(self) -> None:
        """Twice the capacity."""
        self.ids = np.concatenate([self.ids, np.zeros_like(self.ids)])
        self.coords = np.concatenate([self.coords, np.zeros_like(self.coords)], axis=1)
        states, self.states = self.states, _state_rows(len(self.ids), self.states.shape[1])
        self.states[: len(states)] = states
        self._work = np.empty((self._work.shape[0], self.ids.shape[0]))
        self._pos = np.empty(self.ids.shape[0], dtype=np.int64)


def _state_rows(capacity: int, state_size: int) -> np.ndarray:
    """Room for `capacity` states, one row each, stored one column per state value, so
    that a filter of candidates reads one value of every member as one contiguous run."""
    return np.zeros((state_size, capacity)).T


@njit("int64(boolean[::1], int64, int64, int64[::1])", cache=True)
def _few_admitted(keep: np.ndarray, n: int, k: int, pos: np.ndarray) -> int:
    """Where `keep` admits k of the n members or fewer (an empty `keep`: all), their
    positions at the front of pos, in order, and how many; else -1 (found out at the
    (k+1)-th admitted member)."""
    if keep.shape[0] == 0:
        if n > k:
            return -1
        for i in range(n):
            pos[i] = i
        return n
    m = 0
    for i in range(n):
        if keep[i]:
            if m == k:
                return -1
            pos[m] = i
            m += 1
    return m


@njit("int64(float64[:], float64, boolean[::1], float64[:, ::1], int64, float64[::1], "
      "float64[:, ::1], int64[::1])", cache=True)
def _scan_admitted(q: np.ndarray, r: float, keep: np.ndarray, coords: np.ndarray, n: int,
                   periods: np.ndarray, work: np.ndarray, pos: np.ndarray) -> int:
    """The members within r of q that `keep` (not empty) admits, as candidates, as the
    ball of a query with no grid would append them (`collect`), but measuring the
    admitted alone: their positions first (in order), their coordinates gathered into
    work[4:], then measured as one run. Returns how many."""
    m = 0
    for i in range(n):  # (branch-free: each position written, kept if admitted)
        pos[m] = i
        m += keep[i]
    gathered = work[4:]
    for j in range(coords.shape[0]):
        column, row = coords[j], gathered[j]
        for t in range(m):
            row[t] = column[pos[t]]
    return collect(gathered, 0, m, pos, True, q, r, keep, periods, work, pos, 0, 0)[0]


@njit("int64(int64, boolean[::1])", cache=True)
def _slot(k: int, keep: np.ndarray) -> int:
    """The kind of a query, for its guess of the ball: Nearest or not, filtered or not."""
    return 2 * (k == 1) + (keep.shape[0] > 0)


@njit("int64(float64[:], int64, float64, float64, boolean[::1], float64[::1], "
      "float64[:, ::1], int64, float64[::1], int64[::1], float64[:, ::1], int64[::1], "
      "float64[::1], float64[::1], int64[::1], float64[:, ::1], int64[::1])", cache=True)
def _query(q: np.ndarray, k: int, r: float, limit: float, keep: np.ndarray,
           guess: np.ndarray, coords: np.ndarray, n: int, periods: np.ndarray,
           order: np.ndarray, grid_coords: np.ndarray, start: np.ndarray, lo: np.ndarray,
           width: np.ndarray, cells: np.ndarray, work: np.ndarray, pos: np.ndarray) -> int:
    """The query of `NeighbourIndex`: the k nearest members to q within `limit` that
    `keep` admits, by `first_k_in_order`; returns how many (their positions at the
    front of pos). With no range, where k or fewer are admitted, those are the answer
    (`_few_admitted`: no distance needed). Else the ball starts at radius r (r <= 0:
    the last k-th distance of this kind of query, `guess[_slot]`, or one grid cell) and
    widens until it holds k of them, reaches `limit` or holds every member; with no
    grid (empty `order`) it is `limit` at once, and a filter's members are measured
    alone (`_scan_admitted`)."""
    if limit == np.inf:
        few = _few_admitted(keep, n, k, pos)
        if few >= 0:
            return few
    slot = _slot(k, keep)
    if order.shape[0] == 0 and keep.shape[0] > 0:  # (no grid: the ball is `limit` at once)
        found = _scan_admitted(q, limit, keep, coords, n, periods, work, pos)
    elif order.shape[0] == 0:
        found = ball(q, limit, keep, coords, n, periods, order, grid_coords, start, lo,
                     width, cells, work, pos)[0]
    else:
        if r <= 0.0:
            r = min(limit, guess[slot] * BALL_SLACK if guess[slot] > 0.0 else width.min())
        while True:
            found, inside = ball(q, r, keep, coords, n, periods, order, grid_coords, start,
                                 lo, width, cells, work, pos)
            if found >= k or r >= limit or inside == n:
                break
            # wider by what the missing members need if spread evenly (at least WIDEN)
            grow = (k / found) ** (1 / q.shape[0]) * BALL_SLACK if found else WIDEN_EMPTY
            r = min(limit, r * min(max(grow, WIDEN), WIDEN_MOST))
    found, kth = first_k_in_order(pos, work[3], found, k)
    if kth >= 0.0:
        guess[slot] = kth
    return found


@njit("int64(float64[:], int64, float64, float64, boolean[::1], float64[::1], int64[::1], "
      "float64[:, ::1], int64, float64[::1], int64[::1], float64[:, ::1], int64[::1], "
      "float64[::1], float64[::1], int64[::1], float64[:, ::1], int64[::1])", cache=True)
def _closest(q: np.ndarray, k: int, r: float, limit: float, keep: np.ndarray,
             guess: np.ndarray, ids: np.ndarray, coords: np.ndarray, n: int,
             periods: np.ndarray, order: np.ndarray, grid_coords: np.ndarray,
             start: np.ndarray, lo: np.ndarray, width: np.ndarray, cells: np.ndarray,
             work: np.ndarray, pos: np.ndarray) -> int:
    """`_query` (k = 1): the id of the nearest member, -1 if none."""
    found = _query(q, k, r, limit, keep, guess, coords, n, periods, order, grid_coords,
                   start, lo, width, cells, work, pos)
    return ids[pos[0]] if found else -1


@njit("int64[::1](float64[:], int64, float64, float64, boolean[::1], float64[::1], "
      "int64[::1], float64[:, ::1], int64, float64[::1], int64[::1], float64[:, ::1], "
      "int64[::1], float64[::1], float64[::1], int64[::1], float64[:, ::1], int64[::1])",
      cache=True)
def _nearest(q: np.ndarray, k: int, r: float, limit: float, keep: np.ndarray,
             guess: np.ndarray, ids: np.ndarray, coords: np.ndarray, n: int,
             periods: np.ndarray, order: np.ndarray, grid_coords: np.ndarray,
             start: np.ndarray, lo: np.ndarray, width: np.ndarray, cells: np.ndarray,
             work: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """`_query`: the ids of the k nearest members, in insertion order."""
    found = _query(q, k, r, limit, keep, guess, coords, n, periods, order, grid_coords,
                   start, lo, width, cells, work, pos)
    out = np.empty(found, dtype=np.int64)
    for i in range(found):
        out[i] = ids[pos[i]]
    return out
