"""A straight line in [x y theta v] with path-length cost: exactly what OMPL's RRTstar
sees on a RealVectorStateSpace(4), so the two planners can be compared like for like.
It ignores the robot's dynamics and exists for benchmarking only.

ChooseParent and Rewire judge a whole Near set in one compiled call each: the lines'
lengths, the order of the costs through them and the swept-disc checks, so that the
search's time per iteration is not made of numpy calls on a few hundred candidates. In a
large tree (k ~ 1,400 at 100k nodes) the time per candidate is what counts: a candidate's
state is read only where its cost-to-come leaves room for a cheaper line, and the length
is inlined into each kernel (a call per candidate cost more than the formula).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit

from planner.collision import polyline_free
from planner.image_space import ImageSpace, dims_index
from planner.primitive import EPS, Edge, Primitive
from planner.state import XY, X, Y, states


class LineEdge(Edge):
    def geometry(self) -> tuple[np.ndarray, float]:
        return np.array([self.start[XY], self.end[XY]]), 0.0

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
        self._dim_ids = np.asarray(space.dims, dtype=np.int64)  # as the kernels take them
        self._pool: list[np.ndarray] = []  # samples drawn in blocks: one RNG call per 256
        self._pool_rng: np.random.Generator | None = None

    def members(self, states: np.ndarray, origin: np.ndarray) -> np.ndarray:
        return self.trigger(states)

    def trigger(self, states: np.ndarray) -> np.ndarray:
        return np.ones(1 if states.ndim == 1 else len(states), dtype=bool)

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
        return segment_lengths(_rows(starts), _rows(ends), self._dim_ids)

    def steer(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        length = segment_length(z_from, z_to, self._dim_ids)
        if length > self.max_distance:
            z_to = z_from + (z_to - z_from) * (self.max_distance / length)
            length = self.max_distance
        return self._edge(z_from, z_to, length)

    def connect(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        return self._edge(z_from, z_to, segment_length(z_from, z_to, self._dim_ids))

    def first_valid_steer(self, z_from: np.ndarray, z_to: np.ndarray,
                          parent_primitive: str | None) -> Edge | None:
        """A line is the one option steer has."""
        edge = self.steer(z_from, z_to)
        return edge if self.valid(edge, parent_primitive) else None

    def valid(self, edge: Edge, parent_primitive: str | None) -> bool:
        """ObstacleFree alone (a line has no dynamics to check), in one compiled call."""
        return line_free(edge.start, edge.end, *self.space.world.arrays())

    def choose_parent(self, z_to: np.ndarray, states: np.ndarray, costs: np.ndarray,
                      candidates: np.ndarray, after: Callable[[np.ndarray], np.ndarray],
                      bar: float) -> tuple[int, Edge] | None:
        """Exact costs, straight segments: the first free line in the order of the
        costs through them wins (one compiled call)."""
        k = cheapest_free_line(z_to, states, costs, candidates, bar, self._dim_ids,
                               *self.space.world.arrays())
        return (k, self.connect(states[candidates[k]], z_to)) if k >= 0 else None

    def rewiring(self, z_from: np.ndarray, cost_from: float, states: np.ndarray,
                 costs: np.ndarray, candidates: np.ndarray, after: str | None
                 ) -> tuple[np.ndarray, list[Edge | None]]:
        """Every candidate that a free line from z_from makes cheaper (one compiled call)."""
        improving = improving_free_lines(z_from, cost_from, states, costs, candidates,
                                         self._dim_ids, *self.space.world.arrays())
        return improving, [self.connect(z_from, states[candidates[k]])
                           for k in improving.tolist()]

    def same_state(self, a: np.ndarray, b: np.ndarray) -> bool:
        return True  # connect ends exactly on the target by construction

    def _edge(self, a: np.ndarray, b: np.ndarray, length: float) -> Edge:
        return LineEdge(self.name, a, b.copy(), length, length)


def _rows(z: np.ndarray) -> np.ndarray:
    """(N, STATE_SIZE) float64 rows as the kernels take them."""
    return np.asarray(np.atleast_2d(z), dtype=float)


@njit("float64(float64[:], float64[:], int64[:])", cache=True, inline="always")
def segment_length(a: np.ndarray, b: np.ndarray, dims: np.ndarray) -> float:
    """The cost of the line from a to b: its Euclidean length over the image space's
    dimensions `dims`. Inlined into the kernels below: a call per candidate would cost
    them more than the formula."""
    total = 0.0
    for d in dims:
        total += (b[d] - a[d]) * (b[d] - a[d])
    return math.sqrt(total)


@njit("float64[:](float64[:, :], float64[:, :], int64[:])", cache=True)
def segment_lengths(starts: np.ndarray, ends: np.ndarray, dims: np.ndarray) -> np.ndarray:
    """`segment_length` per pair of starts and ends (N or 1 rows each, broadcast)."""
    n = max(starts.shape[0], ends.shape[0])
    last_start, last_end = starts.shape[0] - 1, ends.shape[0] - 1
    out = np.empty(n)
    for k in range(n):
        out[k] = segment_length(starts[min(k, last_start)], ends[min(k, last_end)], dims)
    return out


@njit("boolean(float64[:], float64[:], float64[:], float64[:, :], float64)", cache=True)
def line_free(a: np.ndarray, b: np.ndarray, bounds: np.ndarray, boxes: np.ndarray,
              radius: float) -> bool:
    """The disc swept along the line from a to b (full states) is free: `polyline_free`
    of its two ends."""
    pair = np.empty((2, 2))
    pair[0, 0], pair[0, 1], pair[1, 0], pair[1, 1] = a[X], a[Y], b[X], b[Y]
    return polyline_free(pair, bounds, boxes, radius, 0.0)


@njit("int64(int64[:], float64[:], float64[:, :], int64[:], float64[:], float64[:, :], "
      "float64)", cache=True)
def first_free_line(order: np.ndarray, z_to: np.ndarray, states: np.ndarray,
                    candidates: np.ndarray, bounds: np.ndarray, boxes: np.ndarray,
                    radius: float) -> int:
    """The first position in `order` whose candidate's line to z_to sweeps a free disc;
    -1 for none."""
    for k in order:
        if line_free(states[candidates[k]], z_to, bounds, boxes, radius):
            return k
    return -1


@njit("int64(float64[:], float64[:, :], float64[:], int64[:], float64, int64[:], float64[:], "
      "float64[:, :], float64)", cache=True)
def cheapest_free_line(z_to: np.ndarray, states: np.ndarray, costs: np.ndarray,
                       candidates: np.ndarray, bar: float, dims: np.ndarray, bounds: np.ndarray,
                       boxes: np.ndarray, radius: float) -> int:
    """`Primitive.choose_parent` for straight lines: of the candidates (rows of states
    and costs) whose cost through them, the cost-to-come + the line's length, is below
    `bar` by EPS, in the order of that cost (ties in position order), the position of
    the first whose swept disc is free, if its line is also cheaper than bar - its
    cost-to-come by EPS; -1 for none.
    A candidate whose cost-to-come alone reaches the bar is passed over before its
    state is read, and the cheapest is tried on its own first (one scan, no sort): in
    a dense tree it is most often free."""
    limit = bar - EPS
    total = np.full(candidates.shape[0], np.inf)
    for k in range(candidates.shape[0]):
        cost = costs[candidates[k]]
        if cost < limit:  # (else cost + length >= limit: a length only adds)
            total[k] = cost + segment_length(states[candidates[k]], z_to, dims)
    if total.size == 0:
        return -1
    cheapest = np.argmin(total)  # (the first of equal ones, as the stable sort below)
    if not total[cheapest] < limit:
        return -1
    k = first_free_line(np.array([cheapest]), z_to, states, candidates, bounds, boxes, radius)
    if k < 0:
        total[cheapest] = np.inf
        below = np.flatnonzero(total < limit)
        k = first_free_line(below[np.argsort(total[below], kind="mergesort")], z_to, states,
                            candidates, bounds, boxes, radius)
    if k < 0:
        return -1
    length = segment_length(states[candidates[k]], z_to, dims)
    return k if length < bar - costs[candidates[k]] - EPS else -1


@njit("int64[:](float64[:], float64, float64[:, :], float64[:], int64[:], int64[:], float64[:], "
      "float64[:, :], float64)", cache=True)
def improving_free_lines(z_from: np.ndarray, cost_from: float, states: np.ndarray,
                         costs: np.ndarray, candidates: np.ndarray, dims: np.ndarray,
                         bounds: np.ndarray, boxes: np.ndarray, radius: float) -> np.ndarray:
    """`Primitive.rewiring` for straight lines: the positions of the candidates (rows
    of states and costs-to-come) that a line from z_from (cost-to-come `cost_from`)
    makes cheaper by EPS and whose swept disc is free. A candidate no dearer than
    cost_from + EPS is passed over before its state is read: a length only adds."""
    out = np.empty(candidates.shape[0], dtype=np.int64)
    found = 0
    for k in range(candidates.shape[0]):
        cost = costs[candidates[k]]
        if cost - EPS <= cost_from:
            continue
        end = states[candidates[k]]
        length = segment_length(z_from, end, dims)
        if not (cost_from + length < cost - EPS and length < cost - cost_from - EPS):
            continue
        if line_free(z_from, end, bounds, boxes, radius):
            out[found] = k
            found += 1
    return out[:found]
