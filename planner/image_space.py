"""One primitive's image space chi: which state dimensions it drives, their bounds and
metric, and the free space (obstacles inflated by the footprint plus the clearance delta).

Every node of the search tree holds the full state z = [x, y, theta, v, tau]; an image
space looks only at its own dimensions, so Nearest and Near compare like with like.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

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
        object.__setattr__(self, "_dim_list", list(self.dims))
        object.__setattr__(self, "_circular_cols",
                           [k for k, wraps in enumerate(self.circular) if wraps])
        if self.bounds.shape != (n, 2) or w.shape != (n,):
            raise ValueError(f"image space {self.name}: bounds and weights must match dims")

    @property
    def dimension(self) -> int:
        return len(self.dims)

    def weighted(self, z: np.ndarray) -> np.ndarray:
        """z's coordinates in this space, scaled by the metric's weights."""
        return z[self._dim_list] * self.weights

    def distance(self, coords: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Distances from weighted coordinates `coords` (N, d) to the full state z (5,)."""
        return self.weighted_distance(coords, self.weighted(z))

    @property
    def periods(self) -> np.ndarray:
        """Per weighted coordinate, its period if it wraps around (an angle), else 0."""
        return np.array([2 * np.pi * self.weights[k] if wraps else 0.0
                         for k, wraps in enumerate(self.circular)])

    def weighted_distance(self, coords: np.ndarray, coord: np.ndarray) -> np.ndarray:
        """Distances from weighted coordinates `coords` (N, d) to weighted `coord` (d,)."""
        diff = coords - coord
        for k in self._circular_cols:
            period = 2 * np.pi * self.weights[k]
            diff[:, k] = (diff[:, k] + period / 2) % period - period / 2
        return np.sqrt(np.einsum("ij,ij->i", diff, diff))

    def sample_uniform(self, rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
        """Fill this space's dimensions of `out` (a full state) uniformly within the bounds."""
        out[list(self.dims)] = rng.uniform(self.bounds[:, 0], self.bounds[:, 1])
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
