"""The grid over a neighbour index's members, and the ball query that scans it: cells
of about OCCUPANCY members each (circular coordinates wrap around), the members stored
cell by cell, so that a ball scans, in runs, the cells of its box that it reaches. Every
member is measured in the image space's metric (`squared_distances`, to the last bit):
the grid only decides which members are measured, never what they measure.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.image_space import squared_distances
from planner.neighbour_selection import square_bound

#: members per grid cell, on average
OCCUPANCY = 8.0


class Grid:
    """Members 0 .. size-1 bucketed into cells of about OCCUPANCY members: `order` lists
    their positions cell by cell (in insertion order within a cell), `start[c]` where
    cell c begins, `coords` their coordinates in that order (one row per axis)."""

    def __init__(self, coords: np.ndarray, periods: np.ndarray):
        self.size = n = coords.shape[1]
        circular = periods > 0
        lo = np.where(circular, -periods / 2, coords.min(axis=1) if n else 0.0)
        extent = np.where(circular, periods, coords.max(axis=1) - lo if n else 1.0)
        extent = np.maximum(extent, 1e-12)
        self.cells = cells_per_axis(extent, max(1.0, n / OCCUPANCY))
        self.lo = lo.astype(np.float64)
        self.width = (extent / self.cells).astype(np.float64)
        self.order, self.start = bucket(coords, self.lo, self.width, self.cells, periods)
        self.coords = np.ascontiguousarray(coords[:, self.order])
        #: what a query's kernel takes of the grid, in its order
        self.arrays = (self.order, self.coords, self.start, self.lo, self.width, self.cells)


@njit("int64[::1](float64[::1], float64)", cache=True)
def cells_per_axis(extent: np.ndarray, target: float) -> np.ndarray:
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
def bucket(coords: np.ndarray, lo: np.ndarray, width: np.ndarray, cells: np.ndarray,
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
def collect(columns: np.ndarray, first: int, stop: int, order: np.ndarray,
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
def cell_span(q: float, r: float, lo: float, width: float, cells: int, period: float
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
def cell_gap(q: float, lo: float, width: float, cell: int, cells: int, period: float,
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
def ball(q: np.ndarray, r: float, keep: np.ndarray, coords: np.ndarray, n: int,
          periods: np.ndarray, order: np.ndarray, grid_coords: np.ndarray,
          start: np.ndarray, lo: np.ndarray, width: np.ndarray, cells: np.ndarray,
          work: np.ndarray, pos: np.ndarray) -> tuple[int, int]:
    """The members within r of q that `keep` admits, as candidates (`collect`):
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
            first[j], span[j] = cell_span(q[j], r, lo[j], width[j], cells[j], periods[j])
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
                gap += cell_gap(q[j], lo[j], width[j], i, cells[j], periods[j], r) ** 2
            if gap <= r_square:
                a, length = cell_span(q[axis], math.sqrt(r_square - gap), lo[axis],
                                       width[axis], cells[axis], periods[axis])
                b = a + length - 1
                flat *= cells[axis]
                b_here = min(b, cells[axis] - 1)
                s0, s1 = start[(flat + a) * inner], start[(flat + b_here + 1) * inner]
                if s1 > s0:
                    found, inside = collect(grid_coords, s0, s1, order, True, q, r, keep,
                                             periods, work, pos, found, inside)
                if b > b_here:  # the run wraps around the run axis
                    s0 = start[flat * inner]
                    s1 = start[(flat + b - cells[axis] + 1) * inner]
                    if s1 > s0:
                        found, inside = collect(grid_coords, s0, s1, order, True, q, r,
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
    return collect(coords, order.shape[0], n, order, False, q, r, keep, periods, work,
                    pos, found, inside)
