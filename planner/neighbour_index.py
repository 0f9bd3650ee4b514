"""The members of one image space, with a KD-tree over their weighted coordinates so that
Nearest and Near stay cheap on large trees.

The index only narrows the search: it returns every member that can be in the answer
(a superset, with a margin for round-off), in insertion order, and the caller picks the
neighbours from that subset with the space's own metric, exactly as it would from all
members. So neighbours, and plans, are the same as a brute-force scan's.

The KD-tree (scipy's cKDTree, periodic along the circular dimensions) covers the oldest
members and is rebuilt whenever the newest ones, scanned by brute force, outgrow a fixed
share of it: rebuilds cost O(log n) amortised per member.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

#: below this many members a brute-force scan is faster than any query
MIN_INDEXED = 2048
#: the unindexed tail may grow to this share of the indexed members before a rebuild
TAIL_SHARE = 1 / 16
MARGIN = 1e-9
#: the ball of Near is guessed this much wider than the last k-th nearest distance
BALL_SLACK = 1.1


class NeighbourIndex:
    """`periods`: per coordinate, the period of a circular (weighted) coordinate, 0 for
    a plain one; `distance(coords (N, d), coord (d,))`: the space's metric."""

    def __init__(self, dimension: int, periods: np.ndarray,
                 distance: Callable[[np.ndarray, np.ndarray], np.ndarray],
                 capacity: int = 1024):
        self.ids = np.zeros(capacity, dtype=np.int64)
        self.coords = np.zeros((capacity, dimension))
        self.n = 0
        self._periods = np.asarray(periods, dtype=float)
        self._circular = self._periods > 0
        self._distance = distance
        self._kth_guess = 0.0
        self._kd: cKDTree | None = None
        self._n_kd = 0

    def add(self, node: int, coord: np.ndarray) -> None:
        if self.n == self.ids.shape[0]:
            self.ids = np.concatenate([self.ids, np.zeros_like(self.ids)])
            self.coords = np.concatenate([self.coords, np.zeros_like(self.coords)])
        self.ids[self.n] = node
        self.coords[self.n] = coord
        self.n += 1

    def members(self) -> tuple[np.ndarray, np.ndarray]:
        return self.ids[: self.n], self.coords[: self.n]

    @property
    def active(self) -> bool:
        """Whether queries narrow the search (else the caller scans every member)."""
        return self.n >= MIN_INDEXED

    def within(self, coord: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Ids and coordinates of every member within `radius` of `coord` (and perhaps a
        few just beyond it), in insertion order."""
        self._refresh()
        r = radius * (1 + MARGIN) + MARGIN
        inside = np.asarray(self._kd.query_ball_point(self._wrap(coord), r, return_sorted=True),
                            dtype=np.int64)
        tail = self._n_kd + np.flatnonzero(self._distance(self.coords[self._n_kd:self.n],
                                                          coord) <= r)
        pos = np.concatenate([inside, tail])
        return self.ids[pos], self.coords[pos]

    def nearest(self, coord: np.ndarray, k: int,
                radius: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
        """Ids and coordinates, in insertion order, of a few members among which lie the
        k nearest to `coord` that are within `radius` (ties at the k-th included)."""
        self._refresh()
        if k >= self._n_kd:
            return self.within(coord, radius)
        if k > 1:
            return self._ball_around(coord, k, radius)
        r = radius * (1 + MARGIN) + MARGIN
        d, pos = self._kd.query(self._wrap(coord), k=k + 1, distance_upper_bound=r)
        if np.isfinite(d[k]) and d[k] <= d[k - 1] * (1 + 4 * MARGIN) + 4 * MARGIN:
            return self.within(coord, min(radius, d[k - 1]))  # a tie at the k-th: all of it
        pos = np.sort(pos[:k][np.isfinite(d[:k])])
        tail = self._n_kd + np.flatnonzero(
            self._distance(self.coords[self._n_kd:self.n], coord) <= r)
        pos = np.concatenate([pos, tail])
        return self.ids[pos], self.coords[pos]

    def _ball_around(self, coord: np.ndarray, k: int,
                     radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Many nearest at once: a ball query (far cheaper than a k-nearest query for
        large k) with a radius guessed from the last k-th distance, widened until it
        holds k members or reaches `radius`."""
        guess = min(radius, self._kth_guess * BALL_SLACK) if self._kth_guess else radius
        while True:
            ids, coords = self.within(coord, guess)
            d = self._distance(coords, coord)
            if guess >= radius or np.count_nonzero(d <= guess) >= k:
                break
            guess = min(radius, guess * BALL_SLACK ** 2)
        if d.size >= k:
            self._kth_guess = float(np.partition(d, k - 1)[k - 1])
        return ids, coords

    def _refresh(self) -> None:
        if self._kd is not None and self.n - self._n_kd <= TAIL_SHARE * self._n_kd:
            return
        self._n_kd = self.n
        data = self._wrap(self.coords[: self.n])
        boxsize = np.where(self._circular, self._periods, 0.0)
        self._kd = cKDTree(data, boxsize=boxsize if self._circular.any() else None,
                           balanced_tree=False, compact_nodes=False)

    def _wrap(self, coords: np.ndarray) -> np.ndarray:
        """Circular coordinates shifted into [0, period), as the periodic tree wants."""
        if not self._circular.any():
            return coords
        out = np.array(coords, dtype=float)
        p = self._periods[self._circular]
        out[..., self._circular] = np.mod(out[..., self._circular] + p / 2, p)
        out[..., self._circular] = np.where(out[..., self._circular] >= p, 0.0,
                                            out[..., self._circular])
        return out

