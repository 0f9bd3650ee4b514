"""The members of one image space, with a grid over their weighted coordinates so that
Nearest and Near stay cheap on large trees.

The index only narrows the search: it returns every member that can be in the answer
(a superset, with a margin for round-off), in insertion order, and the caller picks the
neighbours from that subset with the space's own metric, exactly as it would from all
members. So neighbours, and plans, are the same as a brute-force scan's.

The grid's cells hold a few members each (circular coordinates wrap around); its
members are stored cell by cell, so that a ball query scans the cells the ball's box
touches, contiguously. The newest members, not yet in the grid, are scanned whole. The
grid is rebuilt, in linear time, whenever they outgrow a fixed share of it.
A query with k nearest guesses its ball from the last k-th distance and widens it until
it holds k members (or reaches the range): one compiled scan, however large k is.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

from planner.state import STATE_SIZE

#: below this many members a brute-force scan is as fast as any query
MIN_INDEXED = 2048
#: the unindexed tail may grow to this share of the indexed members before a rebuild
TAIL_SHARE = 1 / 16
#: members per grid cell, on average
OCCUPANCY = 8.0
MARGIN = 1e-9
#: a ball that holds too few members is widened by this factor
WIDEN = 1.5
#: the first guess of a k-nearest ball is the last k-th distance times this
BALL_SLACK = 1.1


class NeighbourIndex:
    """`periods`: per coordinate, the period of a circular (weighted) coordinate, 0 for
    a plain one; `distance(coords (N, d), coord (d,))`: the space's metric. Each member
    keeps its full state (`state_size` values) beside its coordinates, so that a filter
    of candidates reads the members' states as they lie, not gathered from the tree."""

    def __init__(self, dimension: int, periods: np.ndarray,
                 distance: Callable[[np.ndarray, np.ndarray], np.ndarray],
                 capacity: int = 1024, state_size: int = STATE_SIZE):
        self.ids = np.zeros(capacity, dtype=np.int64)
        self.coords = np.zeros((capacity, dimension))
        self.states = np.zeros((capacity, state_size))
        self.n = 0
        self._periods = np.asarray(periods, dtype=float)
        self._distance = distance
        #: the last k-th distance, by (k = 1, filtered)
        self._guess: dict[tuple[bool, bool], float] = {}
        self._grid: _Grid | None = None
        self._scratch = (np.zeros(0, dtype=np.int64), np.zeros(0))  # the query's buffers

    def add(self, node: int, coord: np.ndarray, state: np.ndarray) -> None:
        if self.n == self.ids.shape[0]:
            self.ids = np.concatenate([self.ids, np.zeros_like(self.ids)])
            self.coords = np.concatenate([self.coords, np.zeros_like(self.coords)])
            self.states = np.concatenate([self.states, np.zeros_like(self.states)])
        self.ids[self.n] = node
        self.coords[self.n] = coord
        self.states[self.n] = state
        self.n += 1

    def members(self) -> tuple[np.ndarray, np.ndarray]:
        return self.ids[: self.n], self.coords[: self.n]

    def within(self, coord: np.ndarray, radius: float,
               admit: Callable[[np.ndarray], np.ndarray] | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """Ids of every member within `radius` of `coord` (and perhaps a few just beyond
        it), in insertion order, and their distances in the space's metric;
        `admit(states)` -> bool mask of the members' full states, if given, keeps only
        the members it admits."""
        if self.n < MIN_INDEXED:
            return self._all(coord, admit)
        pos, _, _ = self._ball(coord, radius * (1 + MARGIN) + MARGIN, 0)
        return self._measured(self._admitted(pos, admit), coord)

    def nearest(self, coord: np.ndarray, k: int, radius: float = np.inf,
                admit: Callable[[np.ndarray], np.ndarray] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        """Ids, in insertion order, of a few members among which lie the k nearest to
        `coord` that are within `radius` (ties at the k-th included), among those
        `admit(states)` admits if given; and their distances in the space's metric."""
        limit = radius * (1 + MARGIN) + MARGIN
        if self.n < MIN_INDEXED:
            return self._all(coord, admit)
        kind = (k == 1, admit is not None)
        guess = self._guess.get(kind, 0.0)  # (0: a query on a member, which cannot widen)
        r = min(limit, guess * BALL_SLACK if guess > 0.0 else self._grid_width())
        while True:
            pos, n_inside, kth = self._ball(coord, r, 0 if admit is not None else k)
            pos = self._admitted(pos, admit)
            if pos.size >= k or r >= limit or n_inside == self.n:
                break
            # wider by what the missing members need if spread evenly (at least WIDEN)
            grow = (k / pos.size) ** (1 / self.coords.shape[1]) * BALL_SLACK if pos.size \
                else WIDEN ** 2
            r = min(limit, r * min(max(grow, WIDEN), WIDEN ** 4))
        ids, dist = self._measured(pos, coord)
        if admit is not None and ids.size >= k:
            kth = float(np.partition(dist, k - 1)[k - 1])
        if kth >= 0:
            self._guess[kind] = kth
        return ids, dist

    def _all(self, coord: np.ndarray, admit: Callable[[np.ndarray], np.ndarray] | None
             ) -> tuple[np.ndarray, np.ndarray]:
        """Every member (that `admit` admits), measured: below MIN_INDEXED a scan of
        them all is the cheapest query."""
        ids, dist = self.ids[: self.n], self._distance(self.coords[: self.n], coord)
        if admit is None:
            return ids, dist
        keep = admit(self.states[: self.n])
        return ids[keep], dist[keep]

    def _admitted(self, pos: np.ndarray, admit: Callable[[np.ndarray], np.ndarray] | None
                  ) -> np.ndarray:
        return pos[admit(self.states[pos])] if admit is not None else pos

    def _measured(self, pos: np.ndarray, coord: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ids of the members at positions `pos` and their distances to coord."""
        return self.ids[pos], self._distance(self.coords[pos], coord)

    def _ball(self, coord: np.ndarray, r: float, k: int) -> tuple[np.ndarray, int, float]:
        """Positions of the members within r of coord (k > 0: only those as near as the
        k-th nearest of them, with a margin), sorted; how many lie within r; the k-th
        distance (-1 if k = 0 or fewer lie within r)."""
        self._refresh()
        g = self._grid
        if self._scratch[0].shape[0] < self.n:
            size = self.ids.shape[0]
            self._scratch = (np.empty(size, dtype=np.int64), np.empty(size))
        found = _query(np.asarray(coord, dtype=np.float64), float(r), self.coords, self.n,
                       g.order, g.sorted_coords, g.start, g.lo, g.width, g.cells,
                       self._periods, *self._scratch)
        pos, dist2 = self._scratch[0][:found], self._scratch[1][:found]
        kth = -1.0
        if 0 < k <= found:
            kth2 = np.partition(dist2, k - 1)[k - 1]
            kth = float(np.sqrt(kth2))
            bar = kth * (1 + 4 * MARGIN) + 4 * MARGIN
            pos = pos[dist2 <= bar * bar]
        return np.sort(pos), found, kth

    def _grid_width(self) -> float:
        self._refresh()
        return float(self._grid.width.min())

    def _refresh(self) -> None:
        """Rebuild the grid once the tail outgrows its share."""
        g = self._grid
        if g is not None and self.n - g.size <= TAIL_SHARE * g.size:
            return
        self._grid = _Grid(self.coords[: self.n], self._periods)


class _Grid:
    """Members 0 .. size-1 bucketed into cells of about OCCUPANCY members: `order` lists
    their positions cell by cell (in insertion order within a cell), `start[c]` where
    cell c begins, `sorted_coords` their coordinates in that order."""

    def __init__(self, coords: np.ndarray, periods: np.ndarray):
        self.size = n = coords.shape[0]
        circular = periods > 0
        lo = np.where(circular, -periods / 2, coords.min(axis=0) if n else 0.0)
        extent = np.where(circular, periods, coords.max(axis=0) - lo if n else 1.0)
        extent = np.maximum(extent, 1e-12)
        self.cells = _cells_per_axis(extent, max(1.0, n / OCCUPANCY))
        self.lo = lo.astype(np.float64)
        self.width = (extent / self.cells).astype(np.float64)
        self.order, self.start = _bucket(np.ascontiguousarray(coords, dtype=np.float64),
                                         self.lo, self.width, self.cells, periods)
        self.sorted_coords = np.ascontiguousarray(coords[self.order])


def _cells_per_axis(extent: np.ndarray, target: float) -> np.ndarray:
    """Cells along each axis, of one common width, about `target` cells in all."""
    lo, hi = 1e-12, float(extent.max())
    for _ in range(60):  # bisect the width: fewer cells the wider
        mid = np.sqrt(lo * hi)
        if np.prod(np.maximum(1.0, np.floor(extent / mid))) > target:
            lo = mid
        else:
            hi = mid
    return np.maximum(1, np.floor(extent / hi)).astype(np.int64)


@njit("int64(float64[:], float64[:], float64[:], int64[:], float64[:])", cache=True)
def _cell_of(c: np.ndarray, lo: np.ndarray, width: np.ndarray, cells: np.ndarray,
             periods: np.ndarray) -> int:
    """The flat grid cell of coordinates c (outside the grid: the nearest edge cell)."""
    flat = 0
    for j in range(c.shape[0]):
        u = c[j] - lo[j]
        if periods[j] > 0.0:
            u = u % periods[j]
        i = int(np.floor(u / width[j]))
        i = min(max(i, 0), cells[j] - 1)
        flat = flat * cells[j] + i
    return flat


@njit("Tuple((int64[:], int64[:]))(float64[:, :], float64[:], float64[:], int64[:], "
      "float64[:])", cache=True)
def _bucket(coords: np.ndarray, lo: np.ndarray, width: np.ndarray, cells: np.ndarray,
            periods: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Counting sort of the members by cell: (positions in cell order, cell starts)."""
    n = coords.shape[0]
    total = 1
    for j in range(cells.shape[0]):
        total *= cells[j]
    cell = np.empty(n, dtype=np.int64)
    start = np.zeros(total + 1, dtype=np.int64)
    for i in range(n):
        cell[i] = _cell_of(coords[i], lo, width, cells, periods)
        start[cell[i] + 1] += 1
    for c in range(total):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return order, start


@njit("float64(float64[:], float64[:], float64[:])", cache=True)
def _squared_distance(a: np.ndarray, q: np.ndarray, periods: np.ndarray) -> float:
    """Squared distance between weighted coordinates a and q, the shorter way round on
    axes with a period (> 0)."""
    acc = 0.0
    for j in range(q.shape[0]):
        diff = a[j] - q[j]
        if periods[j] > 0.0:
            diff = (diff + periods[j] / 2) % periods[j] - periods[j] / 2
        acc += diff * diff
    return acc


@njit("int64(float64[:], float64, float64[:, :], int64, int64[:], float64[:, :], int64[:], "
      "float64[:], float64[:], int64[:], float64[:], int64[:], float64[:])", cache=True)
def _query(q: np.ndarray, r: float, coords: np.ndarray, n: int, order: np.ndarray,
           sorted_coords: np.ndarray, start: np.ndarray, lo: np.ndarray, width: np.ndarray,
           cells: np.ndarray, periods: np.ndarray, pos: np.ndarray, dist2: np.ndarray) -> int:
    """How many members lie within r of q; their positions and squared distances go to
    the front of `pos` and `dist2` (buffers of at least n entries), unordered. The
    grid's cells that the ball's bounding box touches are scanned, then the tail (the
    members from len(order) on)."""
    d = q.shape[0]
    r2 = r * r
    found = 0
    first = np.empty(d, dtype=np.int64)  # per axis: first cell of the box, its span
    span = np.empty(d, dtype=np.int64)
    for j in range(d):
        if r >= width[j] * cells[j]:  # (an infinite r included)
            a, b = 0, cells[j] - 1
        else:
            pad = 1e-9 * (r + width[j])  # round-off at cell borders
            a = int(np.floor((q[j] - r - pad - lo[j]) / width[j]))
            b = int(np.floor((q[j] + r + pad - lo[j]) / width[j]))
        if periods[j] > 0.0:
            if b - a + 1 >= cells[j]:
                a, b = 0, cells[j] - 1
        else:
            a = min(max(a, 0), cells[j] - 1)
            b = min(max(b, 0), cells[j] - 1)
        first[j] = a
        span[j] = b - a + 1
    offset = np.zeros(d, dtype=np.int64)
    while True:
        flat = 0
        for j in range(d):
            i = first[j] + offset[j]
            if periods[j] > 0.0:
                i = i % cells[j]
            flat = flat * cells[j] + i
        for s in range(start[flat], start[flat + 1]):
            acc = _squared_distance(sorted_coords[s], q, periods)
            if acc <= r2:
                pos[found] = order[s]
                dist2[found] = acc
                found += 1
        j = d - 1  # the next cell of the box, odometer-wise
        while j >= 0:
            offset[j] += 1
            if offset[j] < span[j]:
                break
            offset[j] = 0
            j -= 1
        if j < 0:
            break
    for s in range(order.shape[0], n):
        acc = _squared_distance(coords[s], q, periods)
        if acc <= r2:
            pos[found] = s
            dist2[found] = acc
            found += 1
    return found
