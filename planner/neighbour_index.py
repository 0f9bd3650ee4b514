"""The members of one image space, with a grid over their weighted coordinates so that
Nearest and Near stay cheap on large trees.

A query answers exactly, in one compiled call: the k nearest members within a range
(ties at the k-th taken in insertion order), or every member within a radius, in
insertion order, with their distances in the space's metric (`weighted_row_distance`,
to the last bit). So neighbours, and plans, are the same as a brute-force scan's.

The grid's cells hold a few members each (circular coordinates wrap around); its
members are stored cell by cell, so that a ball query scans the cells the ball's box
touches, contiguously. The newest members, not yet in the grid, are scanned whole; below
MIN_INDEXED members there is no grid and every member is. The grid is rebuilt, in
linear time, whenever the tail outgrows a fixed share of it.
A query with k nearest guesses its ball from the last k-th distance and widens it until
it holds k members (or reaches the range), inside the same compiled call.
A filter of candidates (`admit`, a function of the members' states) is asked once per
query, about every member, since it is plain numpy.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

from planner.image_space import weighted_row_distance
from planner.state import STATE_SIZE

#: below this many members a brute-force scan is as fast as any query
MIN_INDEXED = 2048
#: the unindexed tail may grow to this share of the indexed members before a rebuild
TAIL_SHARE = 1 / 16
#: members per grid cell, on average
OCCUPANCY = 8.0
#: a ball that holds too few members is widened by this factor
WIDEN = 1.5
#: the first guess of a k-nearest ball is the last k-th distance times this
BALL_SLACK = 1.1
#: beyond every member's position
NO_POSITION = 2**62

Admit = Callable[[np.ndarray], np.ndarray]


class NeighbourIndex:
    """`periods`: per coordinate, the period of a circular (weighted) coordinate, 0 for
    a plain one; distances are the image space's (`weighted_row_distance`). Each member
    keeps its full state (`state_size` values) beside its coordinates, so that a filter
    of candidates reads the members' states as they lie, not gathered from the tree."""

    def __init__(self, dimension: int, periods: np.ndarray, capacity: int = 1024,
                 state_size: int = STATE_SIZE):
        self.ids = np.zeros(capacity, dtype=np.int64)
        self.coords = np.zeros((capacity, dimension))
        self.states = np.zeros((capacity, state_size))
        self.n = 0
        self._periods = np.asarray(periods, dtype=np.float64)
        #: the last k-th distance, by (k = 1, filtered)
        self._guess: dict[tuple[bool, bool], float] = {}
        self._grid = _Grid(self.coords[:0], self._periods)
        self._everyone = np.zeros(0, dtype=np.bool_)  # (no filter)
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

    def within(self, coord: np.ndarray, radius: float, admit: Admit | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """Ids of every member within `radius` of `coord`, in insertion order, and their
        distances in the space's metric; `admit(states)` -> bool mask of the members'
        full states, if given, keeps only the members it admits."""
        return self._query(coord, self.n, radius, radius, admit)[:2]

    def nearest(self, coord: np.ndarray, k: int, radius: float = np.inf,
                admit: Admit | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Ids, in insertion order, of the k members nearest to `coord` among those within
        `radius` (fewer if fewer are; ties at the k-th broken by insertion order: a
        stable sort's first k), among those `admit(states)` admits if given; and their
        distances in the space's metric."""
        kind = (k == 1, admit is not None)
        guess = self._guess.get(kind, -1.0) * BALL_SLACK  # (none, or 0: one grid cell)
        ids, dist, kth = self._query(coord, k, min(radius, guess), radius, admit)
        if kth >= 0:
            self._guess[kind] = kth
        return ids, dist

    def _query(self, coord: np.ndarray, k: int, r: float, limit: float,
               admit: Admit | None) -> tuple[np.ndarray, np.ndarray, float]:
        """`_nearest` over the members: (ids, distances, the k-th distance or -1)."""
        self._refresh()
        if self._scratch[0].shape[0] < self.n:
            size = self.ids.shape[0]
            self._scratch = (np.empty(size, dtype=np.int64), np.empty(size))
        keep = self._everyone if admit is None \
            else np.asarray(admit(self.states[: self.n]), dtype=np.bool_)
        g = self._grid
        return _nearest(np.asarray(coord, dtype=np.float64), k, float(r), float(limit),
                        self.ids, self.coords, self.n, keep, self._periods, g.order,
                        g.sorted_coords, g.start, g.lo, g.width, g.cells, *self._scratch)

    def _refresh(self) -> None:
        """No grid below MIN_INDEXED members; above, rebuild it once the tail outgrows
        its share."""
        g = self._grid
        if self.n < MIN_INDEXED or self.n - g.size <= TAIL_SHARE * g.size:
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


@njit("Tuple((int64, int64))(float64[:], float64, float64[:, :], int64, boolean[:], "
      "float64[:], int64[:], float64[:, :], int64[:], float64[:], float64[:], int64[:], "
      "int64[:], float64[:])", cache=True)
def _ball(q: np.ndarray, r: float, coords: np.ndarray, n: int, keep: np.ndarray,
          periods: np.ndarray, order: np.ndarray, sorted_coords: np.ndarray,
          start: np.ndarray, lo: np.ndarray, width: np.ndarray, cells: np.ndarray,
          pos: np.ndarray, dist: np.ndarray) -> tuple[int, int]:
    """The members within r of q that `keep` admits (an empty `keep`: all): their
    positions and distances go to the front of `pos` and `dist` (buffers of at least n
    entries), unordered; returns how many, and how many members lie within r in all.
    The grid's cells that the ball's bounding box touches are scanned, then the tail
    (the members from len(order) on)."""
    d = q.shape[0]
    found = inside = 0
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
            at = weighted_row_distance(sorted_coords[s], q, periods)
            if at <= r:
                inside += 1
                if keep.shape[0] == 0 or keep[order[s]]:
                    pos[found] = order[s]
                    dist[found] = at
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
        at = weighted_row_distance(coords[s], q, periods)
        if at <= r:
            inside += 1
            if keep.shape[0] == 0 or keep[s]:
                pos[found] = s
                dist[found] = at
                found += 1
    return found, inside


@njit("Tuple((int64[:], float64[:], float64))(int64[:], int64[:], float64[:], int64, int64)",
      cache=True)
def _first_k_in_order(ids: np.ndarray, pos: np.ndarray, dist: np.ndarray, found: int,
                      k: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Of the `found` members at positions `pos` (distinct; ascending unless they come
    from the grid's cells) and distances `dist`: the ids and distances of the k nearest,
    ties at the k-th taken in position order (a stable sort's first k), in position
    order; and the k-th distance (-1 if fewer than k)."""
    kth = -1.0
    if k <= 0:
        found = 0
    elif k == 1 and found:  # (Nearest: one pass)
        best = 0
        for i in range(1, found):
            if dist[i] < dist[best] or (dist[i] == dist[best] and pos[i] < pos[best]):
                best = i
        kth = dist[best]
        pos[0], dist[0] = pos[best], kth
        found = 1
    elif found >= k:
        kth = np.partition(dist[:found], k - 1)[k - 1]
        less = ties = 0
        for i in range(found):
            if dist[i] < kth:
                less += 1
            elif dist[i] == kth:
                ties += 1
        last_tie = NO_POSITION  # the last tie taken (all, unless more tie than are taken)
        if ties > k - less:
            tie_pos = np.sort(pos[:found][dist[:found] == kth])
            last_tie = tie_pos[k - less - 1]
        m = 0
        for i in range(found):
            if dist[i] < kth or (dist[i] == kth and pos[i] <= last_tie):
                pos[m] = pos[i]
                dist[m] = dist[i]
                m += 1
        found = m
    ascending = True
    for i in range(1, found):
        if pos[i] < pos[i - 1]:
            ascending = False
            break
    by_position = np.arange(found) if ascending else np.argsort(pos[:found])
    out_ids, out_dist = np.empty(found, dtype=np.int64), np.empty(found)
    for i in range(found):
        out_ids[i] = ids[pos[by_position[i]]]
        out_dist[i] = dist[by_position[i]]
    return out_ids, out_dist, kth


@njit("Tuple((int64[:], float64[:], float64))(float64[:], int64, float64, float64, "
      "int64[:], float64[:, :], int64, boolean[:], float64[:], int64[:], float64[:, :], "
      "int64[:], float64[:], float64[:], int64[:], int64[:], float64[:])", cache=True)
def _nearest(q: np.ndarray, k: int, r: float, limit: float, ids: np.ndarray,
             coords: np.ndarray, n: int, keep: np.ndarray, periods: np.ndarray,
             order: np.ndarray, sorted_coords: np.ndarray, start: np.ndarray,
             lo: np.ndarray, width: np.ndarray, cells: np.ndarray, pos: np.ndarray,
             dist: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The query of `NeighbourIndex`: the k nearest members to q within `limit` that
    `keep` admits, by `_first_k_in_order`. The ball starts at radius r and widens
    until it holds k of them, reaches `limit` or holds every member (r <= 0: one grid
    cell); with no grid (empty `order`) it is `limit` at once."""
    if order.shape[0] == 0:
        r = limit
    elif r <= 0.0:
        r = min(limit, width.min())
    while True:
        found, inside = _ball(q, r, coords, n, keep, periods, order, sorted_coords, start,
                              lo, width, cells, pos, dist)
        if found >= k or r >= limit or inside == n:
            break
        # wider by what the missing members need if spread evenly (at least WIDEN)
        grow = (k / found) ** (1 / q.shape[0]) * BALL_SLACK if found else WIDEN ** 2
        r = min(limit, r * min(max(grow, WIDEN), WIDEN ** 4))
    return _first_k_in_order(ids, pos, dist, found, k)
