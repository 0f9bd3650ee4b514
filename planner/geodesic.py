"""Shortest planar distances around obstacles, from below: a lower bound on how far the
robot's centre must travel between two points of a DiscWorld.

The centre may not enter a box inflated by the disc's radius (a rounded rectangle). A
convex polygon inscribed in each rounded rectangle (its corners' arcs replaced by
chords) lies inside the forbidden region, so every free path avoids the polygons too:
the shortest path around the polygons (a visibility-graph shortest path, exact for
polygons) is never longer than the shortest free path. Admissible, and far tighter than
the straight line where an obstacle stands between the points: it is what makes the
informed set of a search exclude the far side of a pillar.

The distances from one fixed source point (the start or the goal) to every polygon
vertex are found once (Dijkstra over the visibility graph); a query point then costs
a visibility test per vertex nearer than the nearest in sight, compiled. `PathLengths`
stacks several sources, so that a kernel judges a point against all of them at once.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numba import njit

from planner.collision import DiscWorld

#: chords per quarter-circle corner of an inflated box
CORNER_CHORDS = 3
#: a segment must go this far inside a polygon to be blocked (touching is not)
INSIDE = 1e-9
#: the numba type of `PathLengths.bank`: sources (K, 2), polygon_start (K + 1,),
#: vertices (V, 2), to_vertex (V,), normals (P, M, 2), offsets (P, M)
BANK = ("Tuple((float64[:, :], int64[:], float64[:, :], float64[:], float64[:, :, :],"
        " float64[:, :]))")


def inscribed_polygons(world: DiscWorld, chords: int = CORNER_CHORDS) -> np.ndarray:
    """(K, M, 2) counter-clockwise vertices of a convex polygon inscribed in each box of
    `world` inflated by its radius (M = 4 (chords + 1))."""
    r = world.radius
    out = []
    for x0, y0, x1, y1 in world.boxes:
        ring = []
        for cx, cy, a0 in ((x1, y0, -0.5 * math.pi), (x1, y1, 0.0), (x0, y1, 0.5 * math.pi),
                           (x0, y0, math.pi)):
            for j in range(chords + 1):
                a = a0 + 0.5 * math.pi * j / chords
                ring.append((cx + r * math.cos(a), cy + r * math.sin(a)))
        out.append(ring)
    return np.array(out, dtype=float).reshape(len(out), 4 * (chords + 1), 2)


class GeodesicDistance:
    """Lower bounds on the free path length from a fixed `source` to query points."""

    def __init__(self, world: DiscWorld, source: tuple[float, float]):
        self.polygons = inscribed_polygons(world)
        self.normals, self.offsets = _half_planes(self.polygons)
        self.vertices = np.ascontiguousarray(self.polygons.reshape(-1, 2))
        self.source = np.array(source, dtype=float)
        self.to_vertex = self._dijkstra()
        self._one = PathLengths([(self.source, self)])

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) points -> (N,) lower bounds on the free path length to the source
        (the straight-line distance for a point inside a polygon, where no free path
        starts)."""
        return self._one(points)[0]

    def _dijkstra(self) -> np.ndarray:
        """Shortest visibility-graph distance from the source to every vertex."""
        v, n = self.vertices, len(self.vertices)
        nodes = np.vstack([v, self.source])
        seen = np.full(n + 1, math.inf)
        seen[n] = 0.0
        heap = [(0.0, n)]
        done = np.zeros(n + 1, dtype=bool)
        while heap:
            d, i = heapq.heappop(heap)
            if done[i]:
                continue
            done[i] = True
            a = np.repeat(nodes[i][None, :], n, axis=0)
            free = _segments_clear(a, v, self.normals, self.offsets)
            step = d + np.hypot(*(v - nodes[i]).T)
            for j in np.flatnonzero(free & (step < seen[:n]) & ~done[:n]).tolist():
                seen[j] = step[j]
                heapq.heappush(heap, (float(step[j]), j))
        return seen[:n].copy()


class PathLengths:
    """Lower bounds on the free path lengths from points to several sources at once, in
    one compiled call: each source with its `GeodesicDistance` (from it) or None (the
    straight line). Their polygons stand one after another in `bank`, which kernels that judge
    a point by its path lengths pass on to `source_length`."""

    def __init__(self, sources: list[tuple[np.ndarray, GeodesicDistance | None]]):
        geodesics = [g for _, g in sources if g is not None]
        counts = [0 if g is None else len(g.polygons) for _, g in sources]
        corners = 4 * (CORNER_CHORDS + 1)

        def stacked(parts: list[np.ndarray], empty: tuple[int, ...]) -> np.ndarray:
            return np.ascontiguousarray(np.concatenate(parts) if parts else np.zeros(empty))

        self.bank = (
            np.array([s if g is None else g.source for s, g in sources],
                     dtype=float).reshape(len(sources), 2),
            np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
            stacked([g.vertices for g in geodesics], (0, 2)),
            stacked([g.to_vertex for g in geodesics], (0,)),
            stacked([g.normals for g in geodesics], (0, corners, 2)),
            stacked([g.offsets for g in geodesics], (0, corners)))

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) points -> (K, N) lower bounds on the free path length to each source."""
        p = np.atleast_2d(np.asarray(points, dtype=float))[:, :2]
        return path_lengths(p, self.bank)


def _half_planes(polygons: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals (K, M, 2) and offsets (K, M) of the polygons' edges:
    a point p is strictly inside polygon k iff normals[k] @ p < offsets[k] for all."""
    a = polygons
    b = np.roll(polygons, -1, axis=1)
    e = b - a
    n = np.stack([e[..., 1], -e[..., 0]], axis=-1)  # right of a CCW edge: outward
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.ascontiguousarray(n), np.ascontiguousarray((n * a).sum(axis=-1))


@njit("boolean(float64, float64, float64, float64, float64[:, :, :], float64[:, :])",
      cache=True)
def _blocked(ax: float, ay: float, bx: float, by: float, normals: np.ndarray,
             offsets: np.ndarray) -> bool:
    """Whether segment a-b passes through the interior of any polygon (Cyrus-Beck
    clipping against each polygon's half-planes)."""
    dx, dy = bx - ax, by - ay
    for k in range(normals.shape[0]):
        lo, hi = 0.0, 1.0
        for i in range(normals.shape[1]):
            nx, ny = normals[k, i, 0], normals[k, i, 1]
            num = nx * ax + ny * ay - offsets[k, i] + INSIDE  # inside: num + t den < 0
            den = nx * dx + ny * dy
            if den == 0.0:
                if num >= 0.0:
                    lo, hi = 1.0, 0.0
                    break
            elif den < 0.0:
                lo = max(lo, -num / den)
            else:
                hi = min(hi, -num / den)
            if lo >= hi:
                break
        if lo < hi:
            return True
    return False


@njit("boolean[:](float64[:, :], float64[:, :], float64[:, :, :], float64[:, :])", cache=True)
def _segments_clear(a: np.ndarray, b: np.ndarray, normals: np.ndarray,
                    offsets: np.ndarray) -> np.ndarray:
    out = np.empty(a.shape[0], dtype=np.bool_)
    for i in range(a.shape[0]):
        out[i] = not _blocked(a[i, 0], a[i, 1], b[i, 0], b[i, 1], normals, offsets)
    return out


@njit("float64(float64, float64, float64, float64, float64[:, :], float64[:],"
      " float64[:, :, :], float64[:, :])", cache=True)
def path_length(px: float, py: float, sx: float, sy: float, vertices: np.ndarray,
                to_vertex: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> float:
    """`GeodesicDistance` from (px, py) to its source (sx, sy): straight where the source
    is in sight, else via the vertex (`to_vertex` from the source) that makes the
    shortest path among those in sight; straight too where no vertex is."""
    direct = math.hypot(px - sx, py - sy)
    if not _blocked(px, py, sx, sy, normals, offsets):
        return direct
    # judged in order of the path's length, the first vertex in sight is it: the
    # shortest left is picked each time (the first one or two most often are in sight)
    via = np.empty(vertices.shape[0])
    for j in range(vertices.shape[0]):
        via[j] = math.hypot(px - vertices[j, 0], py - vertices[j, 1]) + to_vertex[j]
    while True:
        j = np.argmin(via)
        if via[j] == math.inf:  # (tried, or no path from the source)
            return direct
        if not _blocked(px, py, vertices[j, 0], vertices[j, 1], normals, offsets):
            return via[j]
        via[j] = math.inf


@njit(f"float64(int64, float64, float64, {BANK})", cache=True)
def source_length(k: int, px: float, py: float, bank: tuple) -> float:
    """`path_length` from (px, py) to source k of a `PathLengths.bank`: around its
    polygons polygon_start[k] up to polygon_start[k + 1], whose vertices follow on."""
    sources, polygon_start, vertices, to_vertex, normals, offsets = bank
    first, last = polygon_start[k], polygon_start[k + 1]
    corners = normals.shape[1]
    return path_length(px, py, sources[k, 0], sources[k, 1],
                       vertices[first * corners:last * corners],
                       to_vertex[first * corners:last * corners],
                       normals[first:last], offsets[first:last])


@njit(f"float64[:, :](float64[:, :], {BANK})", cache=True)
def path_lengths(points: np.ndarray, bank: tuple) -> np.ndarray:
    """(K, N) `source_length` of each point to each source of `bank`."""
    out = np.empty((bank[0].shape[0], points.shape[0]))
    for k in range(out.shape[0]):
        for i in range(points.shape[0]):
            out[k, i] = source_length(k, points[i, 0], points[i, 1], bank)
    return out
