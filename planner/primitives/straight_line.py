"""A straight line in [x y theta v] with path-length cost: exactly what OMPL's RRTstar
sees on a RealVectorStateSpace(4), so the two planners can be compared like for like.
It ignores the robot's dynamics and exists for benchmarking only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.image_space import ImageSpace, dims_index
from planner.primitive import Edge, Primitive
from planner.state import states


class LineEdge(Edge):
    def geometry(self) -> tuple[np.ndarray, float]:
        return np.array([[self.start[0], self.start[1]], [self.end[0], self.end[1]]]), 0.0

    def sample(self, times: np.ndarray) -> np.ndarray:
        s = np.clip(np.asarray(times, dtype=float) / max(self.duration, 1e-12), 0.0, 1.0)
        return self.start + s[:, None] * (self.end - self.start)


class StraightLine(Primitive):
    exact_cost_bound = True

    def __init__(self, space: ImageSpace, max_distance: float, name: str = "line"):
        self.name = name
        self.space = space
        self.max_distance = max_distance
        self._dims = dims_index(space.dims)
        self._pool: list[np.ndarray] = []  # samples drawn in blocks: one RNG call per 256
        self._pool_rng: np.random.Generator | None = None

    def members(self, states: np.ndarray, origin: np.ndarray) -> np.ndarray:
        return np.ones(len(np.atleast_2d(states)), dtype=bool)

    def trigger(self, states: np.ndarray) -> np.ndarray:
        return np.ones(len(np.atleast_2d(states)), dtype=bool)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        if rng is not self._pool_rng:
            self._pool, self._pool_rng = [], rng
        if not self._pool:
            lo, hi = self.space.bounds[:, 0], self.space.bounds[:, 1]
            block = states(256)
            block[:, self._dims] = rng.uniform(lo, hi, size=(256, len(self.space.dims)))
            self._pool = list(block[::-1])
        return self._pool.pop()

    def cost_many(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        diff = ends[:, self._dims] - starts[:, self._dims]
        return np.sqrt(np.einsum("ij,ij->i", diff, diff))

    def steer(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        diff = z_to - z_from
        length = float(np.sqrt(diff[self._dims] @ diff[self._dims]))
        if length > self.max_distance:
            z_to = z_from + diff * (self.max_distance / length)
            length = self.max_distance
        return self._edge(z_from, z_to, length)

    def connect(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        diff = z_to[self._dims] - z_from[self._dims]
        return self._edge(z_from, z_to, float(np.sqrt(diff @ diff)))

    def first_valid_connection(self, starts: np.ndarray, z_to: np.ndarray,
                               budgets: np.ndarray, after: Sequence[str | None]
                               ) -> tuple[int, Edge] | None:
        """Exact costs, straight segments: the candidates (sorted by cost) are swept in
        growing batches, the first few being usually free, and the first free one wins
        if it beats its budget."""
        world, first = self.space.world, 0
        for size in (4, 32, len(starts)):
            xy = starts[first:first + size, :2]
            free = np.flatnonzero(world.segments_free(xy, _repeated(z_to[:2], len(xy))))
            if free.size:
                k = first + int(free[0])
                edge = self.connect(starts[k], z_to)
                return (k, edge) if edge.cost < budgets[k] else None
            first += size
            if first >= len(starts):
                break
        return None

    def valid_connections(self, z_from: np.ndarray, ends: np.ndarray, budgets: np.ndarray,
                          after: str | None) -> list[Edge | None]:
        """One vectorised sweep checks every straight segment at once."""
        xy = ends[:, :2]
        free = self.space.world.segments_free(_repeated(z_from[:2], len(xy)), xy)
        out: list[Edge | None] = [None] * len(ends)
        for k in np.flatnonzero(free).tolist():
            edge = self.connect(z_from, ends[k])
            if edge.cost < budgets[k]:
                out[k] = edge
        return out

    def same_state(self, a: np.ndarray, b: np.ndarray) -> bool:
        return True  # connect ends exactly on the target by construction

    def _edge(self, a: np.ndarray, b: np.ndarray, length: float) -> Edge:
        return LineEdge(self.name, a, b.copy(), length, length)


def _repeated(point: np.ndarray, n: int) -> np.ndarray:
    """n rows of `point`, as the compiled segment checks take them (writable)."""
    return np.repeat(point[None, :], n, axis=0)
