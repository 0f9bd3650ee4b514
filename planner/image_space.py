"""One primitive's image space chi: which state dimensions it drives, their bounds and
metric, and the free space (obstacles inflated by the footprint plus the clearance delta).

Every node of the search tree holds the full state z = [x, y, theta, v, tau]; an image
space looks only at its own dimensions, so Nearest and Near compare like with like.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from planner.collision import DiscWorld
from planner.state import TAU, THETA, X, Y  # noqa: F401 (TAU, re-exported: manipulation)


@dataclass(frozen=True)
class ImageSpace:
    """dims: indices into the full state; bounds: (len(dims), 2); weights scale the metric;
    circular: which of the dims wrap around at +-pi (angles)."""

    name: str
    dims: tuple[int, ...]
    bounds: np.ndarray
    world: DiscWorld
    weights: np.ndarray = field(default=None)  # type: ignore[assignment]
    circular: tuple[bool, ...] = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        object.__setattr__(self, "bounds", np.asarray(self.bounds, dtype=float))
        n = len(self.dims)
        w = np.ones(n) if self.weights is None else np.asarray(self.weights, dtype=float)
        object.__setattr__(self, "weights", w)
        if self.circular is None:
            object.__setattr__(self, "circular", tuple(d == THETA for d in self.dims))
        object.__setattr__(self, "_dim_list", dims_index(self.dims))
        object.__setattr__(self, "_as_is", isinstance(self._dim_list, slice)
                           and bool(np.all(w == 1.0)))
        object.__setattr__(self, "_circular_cols",
                           [k for k, wraps in enumerate(self.circular) if wraps])
        object.__setattr__(self, "_low", self.bounds[:, 0].copy())
        object.__setattr__(self, "_high", self.bounds[:, 1].copy())
        object.__setattr__(self, "_span", self._high - self._low)
        object.__setattr__(self, "_periods", np.array(
            [2 * np.pi * w[k] if wraps else 0.0 for k, wraps in enumerate(self.circular)]))
        if self.bounds.shape != (n, 2) or w.shape != (n,):
            raise ValueError(f"image space {self.name}: bounds and weights must match dims")

    @property
    def dimension(self) -> int:
        return len(self.dims)

    def weighted(self, z: np.ndarray) -> np.ndarray:
        """z's coordinates in this space, scaled by the metric's weights (where they are
        all 1 and the dims run on, a view of z: the search only reads them)."""
        if self._as_is:
            return z[self._dim_list]
        return z[self._dim_list] * self.weights

    def weighted_rows(self, states: np.ndarray) -> np.ndarray:
        """`weighted` of each of some states (N, STATE_SIZE), at once: (N, dimension)."""
        return states[:, self._dim_list] * self.weights

    @property
    def periods(self) -> np.ndarray:
        """Per weighted coordinate, its period if it wraps around (an angle), else 0."""
        return self._periods.copy()

    def weighted_distance(self, coords: np.ndarray, coord: np.ndarray) -> np.ndarray:
        """Distances from weighted coordinates `coords` (N, d) to weighted `coord` (d,)."""
        return weighted_distances(coords, coord, self._periods)

    def sample_uniform(self, rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
        """Fill this space's dimensions of `out` (a full state) uniformly within the bounds:
        numpy's uniform(low, high) as numpy draws it, less its per-call checks."""
        out[self._dim_list] = self._low + self._span * rng.random(len(self.dims))
        return out

    def measure(self) -> float:
        """mu(X_free) in the weighted metric: free planar area times the other extents."""
        m = self.world.free_area
        for k, d in enumerate(self.dims):
            if d in (X, Y):
                m *= self.weights[k]
            else:
                m *= (self.bounds[k, 1] - self.bounds[k, 0]) * self.weights[k]
        return float(m)


def dims_index(dims: tuple[int, ...]) -> slice | np.ndarray:
    """An index that picks `dims` out of a state's last axis: a slice where they run
    on one by one (a view, cheaper than a gather), else an array of them (a list would
    be converted to one at every gather)."""
    dims = list(dims)
    if dims and dims == list(range(dims[0], dims[0] + len(dims))):
        return slice(dims[0], dims[0] + len(dims))
    return np.array(dims, dtype=np.intp)


@njit("void(float64[::1], int64, int64, float64, float64, float64[::1])", cache=True)
def _wrapped_differences(column: np.ndarray, first: int, stop: int, qk: float,
                         period: float, out: np.ndarray) -> None:
    """out[i] = (column[i] - qk + period / 2) % period - period / 2 for i in first..stop-1:
    the difference the shorter way round, within +-period / 2, to the last bit of
    Python's %. Where the sum lies in [-period, 2 period) (coordinates within a turn of
    each other), % is one subtraction or addition of the period, which the loop does
    without a division; else (far or NaN coordinates) % itself."""
    half = period / 2
    near = True
    values, wrapped = column[first:stop], out[first:stop]  # (indices from 0: vectorised)
    for i in range(values.shape[0]):
        y = values[i] - qk + half
        near &= (-period <= y) & (y < period + period)
        y = y - period if y >= period else y
        wrapped[i] = (y + period if y < 0.0 else y) - half
    if not near:
        for i in range(values.shape[0]):
            wrapped[i] = (values[i] - qk + half) % period - half


@njit("void(float64[::1], int64, int64, float64, float64[::1], boolean)", cache=True)
def _add_squares(values: np.ndarray, first: int, stop: int, offset: float,
                 total: np.ndarray, first_term: bool) -> None:
    """total[i] += (values[i] - offset)^2 for i in first..stop-1 (first term: =), over
    slices indexed from 0, which the compiler vectorises (several times faster)."""
    values, total = values[first:stop], total[first:stop]
    for i in range(values.shape[0]):
        d = values[i] - offset
        total[i] = d * d if first_term else total[i] + d * d


@njit("void(float64[:, ::1], int64, int64, float64[:], float64[:], float64[:, ::1])",
      cache=True)
def squared_distances(columns: np.ndarray, first: int, stop: int, q: np.ndarray,
                      periods: np.ndarray, work: np.ndarray) -> None:
    """The metric of `ImageSpace.weighted_distance` squared (the distance is its square
    root), from the points first..stop-1 of `columns` (one row per weighted coordinate)
    to q, into work[0, first:stop] (work[1] and work[2]: scratch): each coordinate with
    a period (> 0) wrapped to the shorter way round; the squares of the even and the odd
    coordinates summed apart, then together (numpy's order for short rows). Column by
    column, so that each pass is one simple loop the compiler vectorises: Nearest and
    Near measure hundreds of members thousands of times (and take the root of few)."""
    even, odd, wrapped = work[0], work[1], work[2]
    for k in range(q.shape[0]):
        total = even if k % 2 == 0 else odd
        if periods[k] > 0.0:
            _wrapped_differences(columns[k], first, stop, q[k], periods[k], wrapped)
            _add_squares(wrapped, first, stop, 0.0, total, k < 2)
        else:
            _add_squares(columns[k], first, stop, q[k], total, k < 2)
    if q.shape[0] > 1:
        sums, odd_sums = even[first:stop], odd[first:stop]
        for i in range(sums.shape[0]):
            sums[i] += odd_sums[i]


@njit("float64[::1](float64[:, :], float64[:], float64[:])", cache=True)
def weighted_distances(coords: np.ndarray, coord: np.ndarray, periods: np.ndarray
                       ) -> np.ndarray:
    """`ImageSpace.weighted_distance`: the roots of `squared_distances` of the rows."""
    n = coords.shape[0]
    work = np.empty((3, n))
    squared_distances(np.ascontiguousarray(coords.T), 0, n, coord, periods, work)
    return np.sqrt(work[0])
