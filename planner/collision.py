"""Exact swept-disc collision checks of planar polylines against axis-aligned boxes.

The robot's footprint is a disc; a box inflated by the disc's radius is a rounded
rectangle, which a segment hits iff it crosses one of the two cross-shaped
rectangles or passes within the radius of a corner. Checking segments exactly (not
points sampled along them) means an edge can never cut an obstacle's corner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class DiscWorld:
    """Where a disc of `radius` may go: its centre inside `bounds`, off every box.

    bounds: (xmin, xmax, ymin, ymax) for the centre. boxes: (K, 4) rows of
    (xmin, ymin, xmax, ymax). radius already includes the clearance delta.
    """

    bounds: tuple[float, float, float, float]
    boxes: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "boxes", np.asarray(self.boxes, dtype=float).reshape(-1, 4))
        object.__setattr__(self, "_bounds", np.array(self.bounds, dtype=float))

    @property
    def free_area(self) -> float:
        """Lebesgue measure of the centre's free region (boxes' overlaps ignored)."""
        xmin, xmax, ymin, ymax = self.bounds
        total = (xmax - xmin) * (ymax - ymin)
        b, r = self.boxes, self.radius
        blocked = ((b[:, 2] - b[:, 0] + 2 * r) * (b[:, 3] - b[:, 1] + 2 * r)
                   - (4 - np.pi) * r * r).sum()
        return float(max(total - blocked, 1e-9 * total))

    def points_free(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(N, 2) centres -> (N,) True where the disc is in bounds and off every box."""
        return points_free(_float_rows(points), self._bounds, self.boxes, self.radius + margin,
                           margin)

    def segments_free(self, p0: np.ndarray, p1: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(N, 2) start and end centres -> (N,) True where the swept disc is free.

        `margin` inflates the disc further, e.g. by the sagitta of an arc's chords, which
        makes the chord test conservative for the arc itself.
        """
        return segments_free(_float_rows(p0), _float_rows(p1), self._bounds, self.boxes,
                             self.radius + margin, margin)

    def polyline_free(self, points: np.ndarray, margin: float = 0.0) -> bool:
        """True when the disc swept along the polyline `points` (M, 2) is free."""
        return polyline_free(np.ascontiguousarray(points, dtype=float), self._bounds,
                             self.boxes, self.radius + margin, margin)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(bounds (4,), boxes (K, 4), radius) as the compiled checks take them."""
        return self._bounds, self.boxes, self.radius


def _float_rows(points: np.ndarray) -> np.ndarray:
    """(N, 2) writable float64 rows as the compiled checks take them (a read-only view,
    e.g. a broadcast, would not match their signatures): the array itself if it is one."""
    if type(points) is np.ndarray and points.ndim == 2 and points.dtype == np.float64 \
            and points.flags.writeable:
        return points
    return np.array(np.atleast_2d(points), dtype=float)


@njit(cache=True)
def _point_box_d2(x: float, y: float, x0: float, y0: float, x1: float, y1: float) -> float:
    dx = max(x0 - x, 0.0, x - x1)
    dy = max(y0 - y, 0.0, y - y1)
    return dx * dx + dy * dy


@njit(cache=True)
def _segment_hits_box(ax: float, ay: float, bx: float, by: float, x0: float, y0: float,
                      x1: float, y1: float, r: float, r2: float) -> bool:
    """Whether segment a-b passes closer than r to the box (x0, y0, x1, y1). Two
    disjoint convex shapes are closest at a vertex of one of them, so the endpoints,
    the corners and a crossing test decide it exactly."""
    if (ax < x0 - r and bx < x0 - r) or (ax > x1 + r and bx > x1 + r) \
            or (ay < y0 - r and by < y0 - r) or (ay > y1 + r and by > y1 + r):
        return False
    if _point_box_d2(ax, ay, x0, y0, x1, y1) < r2 or _point_box_d2(bx, by, x0, y0, x1, y1) < r2:
        return True
    dx, dy = bx - ax, by - ay
    t0, t1 = 0.0, 1.0
    for d, p, lo, hi in ((dx, ax, x0, x1), (dy, ay, y0, y1)):
        if d == 0.0:
            if not lo < p < hi:
                t0, t1 = 1.0, 0.0
                break
        else:
            u, w = (lo - p) / d, (hi - p) / d
            if u > w:
                u, w = w, u
            t0, t1 = max(t0, u), min(t1, w)
    if t0 < t1:
        return True  # the segment crosses the box itself
    len2 = dx * dx + dy * dy
    if len2 == 0.0:
        return False
    for cx, cy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)):
        u = min(max(((cx - ax) * dx + (cy - ay) * dy) / len2, 0.0), 1.0)
        ex, ey = ax + u * dx - cx, ay + u * dy - cy
        if ex * ex + ey * ey < r2:
            return True
    return False


@njit(cache=True)
def point_in_bounds(x: float, y: float, bounds: np.ndarray, margin: float) -> bool:
    """Whether the centre (x, y) lies within the bounds shrunk by `margin`."""
    return (bounds[0] + margin <= x <= bounds[1] - margin
            and bounds[2] + margin <= y <= bounds[3] - margin)


@njit(cache=True)
def point_clear(x: float, y: float, boxes: np.ndarray, r2: float) -> bool:
    """Whether the centre (x, y) is no closer than sqrt(r2) to every box."""
    for k in range(boxes.shape[0]):
        if not _point_box_d2(x, y, boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3]) >= r2:
            return False
    return True


@njit(cache=True)
def segment_clear(ax: float, ay: float, bx: float, by: float, boxes: np.ndarray,
                  r: float) -> bool:
    """Whether segment a-b is farther than r from every box: `segments_clear`'s verdict
    on one of its segments, for a caller that suspects that one."""
    r2 = r * r
    for k in range(boxes.shape[0]):
        if _segment_hits_box(ax, ay, bx, by, boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3],
                             r, r2):
            return False
    return True


@njit(cache=True)
def segments_clear(points: np.ndarray, boxes: np.ndarray, r: float) -> bool:
    """Whether every segment of the polyline `points` (M >= 2, 2) is farther than r
    from every box. A box that the polyline's bounding box, grown by r, misses is
    missed by every segment (the first test of `_segment_hits_box`, for all at once)."""
    lo_x, hi_x, lo_y, hi_y = math.inf, -math.inf, math.inf, -math.inf
    for i in range(points.shape[0]):
        x, y = points[i, 0], points[i, 1]
        lo_x, hi_x, lo_y, hi_y = min(lo_x, x), max(hi_x, x), min(lo_y, y), max(hi_y, y)
    r2 = r * r
    for k in range(boxes.shape[0]):
        x0, y0, x1, y1 = boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3]
        if hi_x < x0 - r or lo_x > x1 + r or hi_y < y0 - r or lo_y > y1 + r:
            continue
        for i in range(points.shape[0] - 1):
            if _segment_hits_box(points[i, 0], points[i, 1], points[i + 1, 0],
                                 points[i + 1, 1], x0, y0, x1, y1, r, r2):
                return False
    return True


@njit("boolean(float64[:, :], float64[:], float64[:, :], float64, float64)", cache=True)
def polyline_free(points: np.ndarray, bounds: np.ndarray, boxes: np.ndarray, r: float,
                  margin: float) -> bool:
    """The swept-disc test of `DiscWorld.polyline_free` (compiled: edges have few
    vertices and obstacles are few, where numpy's per-call overhead would dominate):
    every vertex within the bounds shrunk by `margin`, every segment farther than r
    from every box (a lone vertex: itself)."""
    for i in range(points.shape[0]):
        if not point_in_bounds(points[i, 0], points[i, 1], bounds, margin):
            return False
    if points.shape[0] == 1:
        return point_clear(points[0, 0], points[0, 1], boxes, r * r)
    return segments_clear(points, boxes, r)


@njit("boolean[:](float64[:, :], float64[:], float64[:, :], float64, float64)", cache=True)
def points_free(points: np.ndarray, bounds: np.ndarray, boxes: np.ndarray, r: float,
                margin: float) -> np.ndarray:
    """`DiscWorld.points_free`: each centre within the bounds shrunk by `margin` and
    farther than r from every box."""
    out = np.empty(points.shape[0], dtype=np.bool_)
    r2 = r * r
    for i in range(points.shape[0]):
        x, y = points[i, 0], points[i, 1]
        out[i] = point_in_bounds(x, y, bounds, margin) and point_clear(x, y, boxes, r2)
    return out


@njit("boolean[:](float64[:, :], float64[:, :], float64[:], float64[:, :], float64, float64)",
      cache=True)
def segments_free(p0: np.ndarray, p1: np.ndarray, bounds: np.ndarray, boxes: np.ndarray,
                  r: float, margin: float) -> np.ndarray:
    """`polyline_free` of each segment p0[i]-p1[i] (a Near set's worth at once)."""
    out = np.empty(p0.shape[0], dtype=np.bool_)
    pair = np.empty((2, 2))
    for i in range(p0.shape[0]):
        pair[0, 0], pair[0, 1], pair[1, 0], pair[1, 1] = p0[i, 0], p0[i, 1], p1[i, 0], p1[i, 1]
        out[i] = polyline_free(pair, bounds, boxes, r, margin)
    return out
