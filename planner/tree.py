"""The search tree in flat numpy arrays, with one neighbour index per image space.

Costs-to-come are cached per node and pushed down to the descendants after a rewire,
instead of being recomputed by a graph search (what the authors' code did).
"""

from __future__ import annotations

import numpy as np

from planner.image_space import ImageSpace
from planner.neighbour_index import NeighbourIndex
from planner.primitive import Edge
from planner.state import states

ROOT = -1


class Tree:
    def __init__(self, root: np.ndarray, n_spaces: int, capacity: int = 1024,
                 metrics: list[ImageSpace] | None = None):
        """`metrics`: the image spaces, whose metric (circular angles) Near uses; plain
        Euclidean without."""
        self.states = states(capacity)
        self.cost = np.zeros(capacity)
        self.edge_cost = np.zeros(capacity)
        self.parent = np.full(capacity, ROOT, dtype=np.int64)
        self.origin = np.full(capacity, ROOT, dtype=np.int64)  # primitive that made the node
        self.edges: list[Edge | None] = []
        self.children: list[list[int]] = []
        self.n = 0
        self._metrics = metrics
        self._spaces: list[NeighbourIndex | None] = [None] * n_spaces
        self.add(root, ROOT, ROOT, None, 0.0)

    def __len__(self) -> int:
        return self.n

    def add(self, state: np.ndarray, parent: int, origin: int, edge: Edge | None,
            edge_cost: float) -> int:
        i = self.n
        if i == self.states.shape[0]:
            self._grow()
        self.states[i] = state
        self.parent[i] = parent
        self.origin[i] = origin
        self.edge_cost[i] = edge_cost
        self.cost[i] = (self.cost[parent] if parent != ROOT else 0.0) + edge_cost
        self.edges.append(edge)
        self.children.append([])
        if parent != ROOT:
            self.children[parent].append(i)
        self.n += 1
        return i

    def index(self, space: int, node: int, coord: np.ndarray) -> None:
        """Register `node` as a member of image space `space`, at its weighted
        coordinates in that space."""
        self._index_of(space, coord.shape[0]).add(node, coord, self.states[node])

    def index_many(self, space: int, nodes: np.ndarray, coords: np.ndarray) -> None:
        """`index` each of `nodes` in turn (coordinates one row per node), at once."""
        if len(nodes):
            self._index_of(space, coords.shape[1]).extend(nodes, coords, self.states[nodes])

    def _index_of(self, space: int, dimension: int) -> NeighbourIndex:
        """The neighbour index of image space `space`, made on its first member."""
        index = self._spaces[space]
        if index is None:
            metric = self._metrics[space] if self._metrics is not None else None
            periods = metric.periods if metric is not None else np.zeros(dimension)
            index = self._spaces[space] = NeighbourIndex(dimension, periods)
        return index

    def members(self, space: int) -> tuple[np.ndarray, np.ndarray | None]:
        """Node ids and weighted coordinates of the members of image space `space`."""
        index = self._spaces[space]
        return index.members() if index is not None else (np.zeros(0, dtype=np.int64), None)

    def neighbour_index(self, space: int) -> NeighbourIndex | None:
        """The neighbour index of image space `space` (None while it has no members)."""
        return self._spaces[space]

    def count(self, space: int) -> int:
        index = self._spaces[space]
        return index.n if index is not None else 0

    def rewire(self, node: int, new_parent: int, edge: Edge, edge_cost: float) -> None:
        """Give `node` a new parent and propagate the cost change to its descendants."""
        old = int(self.parent[node])
        if old != ROOT:
            self.children[old].remove(node)
        self.children[new_parent].append(node)
        self.parent[node] = new_parent
        self.edges[node] = edge
        self.edge_cost[node] = edge_cost
        delta = self.cost[new_parent] + edge_cost - self.cost[node]
        stack = [node]
        while stack:
            k = stack.pop()
            self.cost[k] += delta
            stack.extend(self.children[k])

    def is_ancestor(self, a: int, b: int) -> bool:
        """True when `a` lies on the path from the root to `b` (b included)."""
        while b != ROOT:
            if b == a:
                return True
            b = int(self.parent[b])
        return False

    def path_to(self, node: int) -> list[int]:
        path = []
        while node != ROOT:
            path.append(node)
            node = int(self.parent[node])
        return path[::-1]

    def check_invariants(self, atol: float = 1e-9) -> None:
        """Each node's cost equals its parent's plus its edge cost; parents form a tree."""
        n = self.n
        for i in range(1, n):
            p = int(self.parent[i])
            if not 0 <= p < n:
                raise AssertionError(f"node {i} has no valid parent ({p})")
            if abs(self.cost[i] - (self.cost[p] + self.edge_cost[i])) > atol:
                raise AssertionError(f"node {i}: cost {self.cost[i]} != parent "
                                     f"{self.cost[p]} + edge {self.edge_cost[i]}")
            if i not in self.children[p]:
                raise AssertionError(f"node {i} missing from its parent's children")
        seen = np.zeros(n, dtype=bool)
        stack = [0]
        while stack:
            k = stack.pop()
            if seen[k]:
                raise AssertionError(f"node {k} reached twice: the parents form a cycle")
            seen[k] = True
            stack.extend(self.children[k])
        if not seen.all():
            raise AssertionError("some nodes are not reachable from the root")

    def _grow(self) -> None:
        cap = self.states.shape[0] * 2
        self.states = np.concatenate([self.states, np.zeros_like(self.states)])
        for name in ("cost", "edge_cost", "parent", "origin"):
            old = getattr(self, name)
            new = np.full(cap, ROOT if old.dtype == np.int64 else 0.0, dtype=old.dtype)
            new[: old.shape[0]] = old
            setattr(self, name, new)
