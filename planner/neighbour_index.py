"""The members of one image space, with a grid over their weighted coordinates so that
Nearest and Near stay cheap on large trees.

A query answers exactly, in one compiled call: the k nearest members within a range
(ties at the k-th taken in insertion order), in insertion order; or the nearest one.
Members are measured in the space's metric (`squared_distances`, to the last bit), so
neighbours, and plans, are the same as a brute-force scan's.

Coordinates are stored one row per axis, so that a scan measures a run of members with
loops the compiler vectorises. The grid's cells hold a few members each (circular
coordinates wrap around); its members are stored cell by cell, so that a ball query
scans, in runs, the cells of the ball's box that the ball reaches. The newest members,
not yet in the grid, are scanned whole; below MIN_INDEXED members there is no grid and
every member is. The grid is rebuilt, in linear time, whenever the tail outgrows a
fixed share of it.
A query with k nearest guesses its ball from the last k-th distance and widens it until
it holds k members (or reaches the range), inside the same compiled call.
A filter of candidates (`admit`, a function of the members' states) is asked once per
query, about every member, since it is plain numpy.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit

from planner.image_space import squared_distances
from planner.neighbour_selection import first_k_in_order, square_bound
from planner.state import STATE_SIZE

#: below this many members a brute-force scan is as fast as any query
MIN_INDEXED = 2048
#: the unindexed tail may grow to this share of the indexed members before a rebuild
TAIL_SHARE = 1 / 64
#: members per grid cell, on average
OCCUPANCY = 8.0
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
        self._grid = _Grid(self.coords[:, :0], self._periods)  # (empty: none)
        self._everyone = np.zeros(0, dtype=np.bool_)  # (no filter)
        #: a query's buffers: the metric's work rows and the candidates' distances; their
        #: positions
        self._work = np.empty((4, capacity))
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
            self._grid = _Grid(self.coords[:, : self.n], self._periods)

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
        self._work = np.empty((4, self.ids.shape[0]))
        self._pos = np.empty(self.ids.shape[0], dtype=np.int64)


def _state_rows(capacity: int, state_size: int) -> np.ndarray:
    """Room for `capacity` states, one row each, stored one column per state value, so
    that a filter of candidates reads one value of every member as one contiguous run."""
    return np.zeros((state_size, capacity)).T


class _Grid:
    """Members 0 .. size-1 bucketed into cells of about OCCUPANCY members: `order` lists
    their positions cell by cell (in insertion order within a cell), `start[c]` where
    cell c begins, `coords` their coordinates in that order (one row per axis)."""

    def __init__(self, coords: np.ndarray, periods: np.ndarray):
        self.size = n = coords.shape[1]
        circular = periods > 0
        lo = np.where(circular, -periods / 2, coords.min(axis=1) if n else 0.0)
        extent = np.where(circular, periods, coords.max(axis=1) - lo if n else 1.0)
        extent = np.maximum(extent, 1e-12)
        self.cells = _cells_per_axis(extent, max(1.0, n / OCCUPANCY))
        self.lo = lo.astype(np.float64)
        self.width = (extent / self.cells).astype(np.float64)
        self.order, self.start = _bucket(coords, self.lo, self.width, self.cells, periods)
        self.coords = np.ascontiguousarray(coords[:, self.order])
        #: what a query's kernel takes of the grid, in its order
        self.arrays = (self.order, self.coords, self.start, self.lo, self.width, self.cells)


@njit("int64[::1](float64[::1], float64)", cache=True)
def _cells_per_axis(extent: np.ndarray, target: float) -> np.ndarray:
    """Cells along each axis, of one common width, about `target` cells in all
    (compiled: a bisection of some 60 steps, each a few tiny array operations)."""
    lo, hi = 1e-12, extent.max()
    for _ in range(60):  # bisect the width: fewer cells the wider
        mid = math.sqrt(lo * hi)
        cells = 1.0
        for e in extent:
            cells *= max(1.0, math.floor(e / mid))
        if cells > target:
            lo = mid
        else:
            hi = mid
    out = np.empty(extent.shape[0], dtype=np.int64)
    for j in range(extent.shape[0]):
        out[j] = int(max(1.0, math.floor(extent[j] / hi)))
    return out


@njit("Tuple((int64[::1], int64[::1]))(float64[:, :], float64[::1], float64[::1], "
      "int64[::1], float64[::1])", cache=True)
def _bucket(coords: np.ndarray, lo: np.ndarray, width: np.ndarray, cells: np.ndarray,
            periods: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Counting sort of the members (columns of `coords`) by their flat grid cell
    (outside the grid: the nearest edge cell): (positions in cell order, cell starts)."""
    d, n = coords.shape
    total = 1
    for j in range(d):
        total *= cells[j]
    cell = np.zeros(n, dtype=np.int64)
    for j in range(d):
        for i in range(n):
            u = coords[j, i] - lo[j]
            if periods[j] > 0.0:
                u = u % periods[j]
            c = min(max(int(np.floor(u / width[j])), 0), cells[j] - 1)
            cell[i] = cell[i] * cells[j] + c
    start = np.zeros(total + 1, dtype=np.int64)
    for i in range(n):
        start[cell[i] + 1] += 1
    for c in range(total):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return order, start


@njit("Tuple((int64, int64))(float64[:, ::1], int64, int64, int64[::1], boolean, "
      "float64[:], float64, boolean[::1], float64[::1], float64[:, ::1], int64[::1], int64, "
      "int64)", cache=True)
def _collect(columns: np.ndarray, first: int, stop: int, order: np.ndarray,
             in_cells: bool, q: np.ndarray, r: float, keep: np.ndarray,
             periods: np.ndarray, work: np.ndarray, pos: np.ndarray, found: int,
             inside: int) -> tuple[int, int]:
    """Measure the run first..stop-1 of `columns` (the grid's, `in_cells`: positions
    by `order`; else the members' own) and append those within r that `keep` admits
    (an empty `keep`: all) to the candidates: positions to pos, squared distances to
    work[3], from `found` on. Returns found and inside (members within r, admitted or
    not). Only a square near r^2 or below takes its root."""
    squared_distances(columns, first, stop, q, periods, work)
    squares, chosen = work[0], work[3]
    bound = square_bound(r)
    everyone = keep.shape[0] == 0
    for s in range(first, stop):
        if squares[s] <= bound and (r == np.inf or math.sqrt(squares[s]) <= r):
            inside += 1
            p = order[s] if in_cells else s
            if everyone or keep[p]:
                pos[found] = p
                chosen[found] = squares[s]
                found += 1
    return found, inside


@njit("UniTuple(int64, 2)(float64, float64, float64, float64, int64, float64)", cache=True)
def _cell_span(q: float, r: float, lo: float, width: float, cells: int, period: float
               ) -> tuple[int, int]:
    """Along one axis of the grid: the first cell and how many cells the span q -+ r
    touches (beyond a circular axis' last cell it goes on at its first)."""
    if r >= width * cells:  # (an infinite r included)
        a, b = 0, cells - 1
    else:
        pad = 1e-9 * (r + width)  # round-off at cell borders
        a = int(np.floor((q - r - pad - lo) / width))
        b = int(np.floor((q + r + pad - lo) / width))
    if period > 0.0:
        if b - a + 1 >= cells:
            a, b = 0, cells - 1
        b -= a - a % cells  # a in the grid; b past its last cell wraps around
        a %= cells
    else:
        a = min(max(a, 0), cells - 1)
        b = min(max(b, 0), cells - 1)
    return a, b - a + 1


@njit("float64(float64, float64, float64, int64, int64, float64, float64)", cache=True)
def _cell_gap(q: float, lo: float, width: float, cell: int, cells: int, period: float,
              r: float) -> float:
    """Along one axis: a bound below the distance from q to any member of the cell (an
    edge cell of a plain axis holds those beyond the grid too), less round-off."""
    below, above = lo + cell * width, lo + (cell + 1) * width
    if period > 0.0:
        u = (q - lo - cell * width) % period  # q ahead of the cell's lower border
        if u <= width:
            return 0.0
        gap = min(u - width, period - u)
    elif q < below and cell > 0:
        gap = below - q
    elif q > above and cell < cells - 1:
        gap = q - above
    else:
        return 0.0
    return max(gap - 1e-9 * (r + width), 0.0)


@njit("Tuple((int64, int64))(float64[:], float64, boolean[::1], float64[:, ::1], int64, "
      "float64[::1], int64[::1], float64[:, ::1], int64[::1], float64[::1], float64[::1], "
      "int64[::1], float64[:, ::1], int64[::1])", cache=True)
def _ball(q: np.ndarray, r: float, keep: np.ndarray, coords: np.ndarray, n: int,
          periods: np.ndarray, order: np.ndarray, grid_coords: np.ndarray,
          start: np.ndarray, lo: np.ndarray, width: np.ndarray, cells: np.ndarray,
          work: np.ndarray, pos: np.ndarray) -> tuple[int, int]:
    """The members within r of q that `keep` admits, as candidates (`_collect`):
    returns how many, and how many members lie within r in all. The grid's cells that
    the ball's bounding box touches are scanned, in runs of cells along the last axis
    (contiguous), then the tail (the members from len(order) on). A run's cells lie
    apart from q by at least a gap across the axes before the run axis: a run whose gap
    is beyond r is skipped, and the others are cut to the ball's chord along the run
    axis."""
    d = q.shape[0]
    found = inside = 0
    if order.shape[0] > 0:
        first = np.empty(d, dtype=np.int64)  # per axis: first cell of the box, its span
        span = np.empty(d, dtype=np.int64)
        for j in range(d):
            first[j], span[j] = _cell_span(q[j], r, lo[j], width[j], cells[j], periods[j])
        # a run: along the run axis, with every cell of the axes after it (all in the box)
        axis, inner = d - 1, 1
        while axis > 0 and span[axis] == cells[axis]:
            inner *= cells[axis]
            axis -= 1
        r_square = r * r
        offset = np.zeros(d, dtype=np.int64)
        while True:
            flat = 0  # the first cell of the run, less the run axis
            gap = 0.0  # (squared)
            for j in range(axis):
                i = first[j] + offset[j]
                if i >= cells[j]:  # (around a circular axis)
                    i -= cells[j]
                flat = flat * cells[j] + i
                gap += _cell_gap(q[j], lo[j], width[j], i, cells[j], periods[j], r) ** 2
            if gap <= r_square:
                a, length = _cell_span(q[axis], math.sqrt(r_square - gap), lo[axis],
                                       width[axis], cells[axis], periods[axis])
                b = a + length - 1
                flat *= cells[axis]
                b_here = min(b, cells[axis] - 1)
                s0, s1 = start[(flat + a) * inner], start[(flat + b_here + 1) * inner]
                if s1 > s0:
                    found, inside = _collect(grid_coords, s0, s1, order, True, q, r, keep,
                                             periods, work, pos, found, inside)
                if b > b_here:  # the run wraps around the run axis
                    s0 = start[flat * inner]
                    s1 = start[(flat + b - cells[axis] + 1) * inner]
                    if s1 > s0:
                        found, inside = _collect(grid_coords, s0, s1, order, True, q, r,
                                                 keep, periods, work, pos, found, inside)
            j = axis - 1  # the next run of the box, odometer-wise
            while j >= 0:
                offset[j] += 1
                if offset[j] < span[j]:
                    break
                offset[j] = 0
                j -= 1
            if j < 0:
                break
    return _collect(coords, order.shape[0], n, order, False, q, r, keep, periods, work,
                    pos, found, inside)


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
    grid (empty `order`) it is `limit` at once."""
    if limit == np.inf:
        few = _few_admitted(keep, n, k, pos)
        if few >= 0:
            return few
    slot = _slot(k, keep)
    if order.shape[0] == 0:
        r = limit
    elif r <= 0.0:
        r = min(limit, guess[slot] * BALL_SLACK if guess[slot] > 0.0 else width.min())
    while True:
        found, inside = _ball(q, r, keep, coords, n, periods, order, grid_coords, start, lo,
                              width, cells, work, pos)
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
