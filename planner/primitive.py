"""The motion primitive pi(q, chi, sigma, T, xi, C) of P-Search*, as an abstract class.

- q: the primitive's parameters (limits, robot data) live on the concrete instance;
- chi: `space`, the image space it drives (with free space and clearance);
- sigma: `steer` (toward a sample, may stop short) and `connect` (exactly onto a state,
  for ChooseParent and Rewire);
- T: every edge knows its `duration`;
- xi: `trigger`, where in the full state space the primitive may start;
- C: every edge knows its `cost` (time for the robots, path length for the benchmark).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from planner.image_space import ImageSpace
from planner.planar import wrap_angle
from planner.state import STATE_SIZE, TAU, THETA

#: how much cheaper a new route must be to replace the one a node has (ChooseParent,
#: Rewire): ties and round-off never move a node
EPS = 1e-9
#: how closely a rewiring edge must reproduce a node's state: 1e-6 in the base's
#: dimensions, 1e-9 in tau (whose thresholds, like engage_tau, are exact)
SAME_STATE_TOLERANCE = np.full(STATE_SIZE, 1e-6)
SAME_STATE_TOLERANCE[TAU] = 1e-9


@dataclass
class Edge:
    """One steered motion, from `start` to `end` (full states) in `duration` seconds."""

    primitive: str
    start: np.ndarray
    end: np.ndarray
    cost: float
    duration: float

    def geometry(self) -> tuple[np.ndarray, float]:
        """The base's planar path as chord vertices (M, 2), and how far the true path may
        deviate from those chords (0 when exact). Computed only for edges worth
        checking, which is few of those steered."""
        raise NotImplementedError

    def sample(self, times: np.ndarray) -> np.ndarray:
        """Full states (N, STATE_SIZE) at edge-local times in [0, duration]."""
        raise NotImplementedError

    def controls(self, times: np.ndarray) -> np.ndarray:
        """(N, 2) base controls (v, omega) at edge-local times, for tracking checks."""
        raise NotImplementedError


class Primitive(ABC):
    """A motion primitive. Subclasses fill in the image space, sampling, steering and
    trigger; everything else in the search is primitive-agnostic."""

    name: str
    space: ImageSpace
    #: True when `cost_many` is the exact edge cost (so ChooseParent can sort by it and
    #: stop at the first collision-free candidate), False when it is only a lower bound.
    exact_cost_bound: bool = False
    #: True when `candidate_mask` restricts Nearest/Near beyond image-space membership.
    filters_candidates: bool = False
    #: True when candidate_mask and end_mask agree, so Near can serve both directions.
    symmetric_candidates: bool = True
    #: Share of the rounds in which this primitive is sampled (a small image space
    #: saturates long before a large one).
    sampling_share: float = 1.0

    @abstractmethod
    def members(self, states: np.ndarray, origin: np.ndarray) -> np.ndarray:
        """(N,) mask of nodes that lie in this primitive's image space: nodes it made
        (origin == its index) and nodes of other primitives where its trigger holds."""

    @abstractmethod
    def trigger(self, states: np.ndarray) -> np.ndarray:
        """xi: (N,) mask of full states from which this primitive may start."""

    @abstractmethod
    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A full state whose image-space dimensions are drawn from chi."""

    @abstractmethod
    def steer(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        """sigma toward a sample; may stop short of it (steering range)."""

    @abstractmethod
    def connect(self, z_from: np.ndarray, z_to: np.ndarray) -> Edge | None:
        """sigma exactly onto z_to's image-space coordinates, or None if impossible."""

    def steer_options(self, z_from: np.ndarray, z_to: np.ndarray) -> Iterator[Edge]:
        """Steered edges, best first: the search takes the first that is valid, so a
        primitive with several ways to go (e.g. Dubins words) offers them here."""
        edge = self.steer(z_from, z_to)
        if edge is not None:
            yield edge

    def connect_options(self, z_from: np.ndarray, z_to: np.ndarray,
                        budget: float = math.inf) -> Iterator[Edge]:
        """Exact connections cheaper than `budget`, cheapest first (see steer_options).
        A primitive that knows an option's cost before building it skips the rest."""
        edge = self.connect(z_from, z_to)
        if edge is not None and edge.cost < budget:
            yield edge

    def first_valid_steer(self, z_from: np.ndarray, z_to: np.ndarray,
                          parent_primitive: str | None) -> Edge | None:
        """Steer, Unfeasible and ObstacleFree: the first of `steer_options` that is
        `valid` after a node made by `parent_primitive`, or None. A primitive that can
        sweep all its options at once (compiled) overrides this."""
        return next((e for e in self.steer_options(z_from, z_to)
                     if self.valid(e, parent_primitive)), None)

    @abstractmethod
    def cost_many(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Costs (or lower bounds, see `exact_cost_bound`) of edges from starts to ends,
        (N, STATE_SIZE) against one state (1, STATE_SIZE) or N, either way round."""

    def completion_target(self, z: np.ndarray) -> np.ndarray | None:
        """A state worth connecting a fresh node z to directly, or None: e.g. the end of
        a manipulation carried straight on at the trim speed. RRT* alone would need
        many lucky samples to chain such a motion, and a chain it cannot rewire
        (rewiring must reproduce each node's full state) never improves."""
        return None

    def connect_costs(self, starts: np.ndarray, ends: np.ndarray,
                      budgets: np.ndarray | None = None) -> np.ndarray:
        """Lower bounds on the cost of every exact connection from starts to ends, as
        tight as the primitive can afford for a whole Near set at once (inf: none
        exists). ChooseParent and Rewire steer only candidates whose bound can win:
        where a pair's bound reaches its `budget`, any value >= the budget may return."""
        return self.cost_many(starts, ends)

    def unfeasible(self, edge: Edge, parent_primitive: str | None) -> bool:
        """Dynamic checks of an edge following a node made by `parent_primitive`
        (None for the start): speed while manipulating, reach, ZMP..."""
        return False

    def valid(self, edge: Edge, parent_primitive: str | None) -> bool:
        """Unfeasible and ObstacleFree: the dynamic checks, then the swept disc."""
        if self.unfeasible(edge, parent_primitive):
            return False
        return self.space.world.polyline_free(*edge.geometry())

    def choose_parent(self, z_to: np.ndarray, states: np.ndarray, costs: np.ndarray,
                      candidates: np.ndarray, after: Callable[[np.ndarray], np.ndarray],
                      bar: float) -> tuple[int, Edge] | None:
        """ChooseParent over a whole Near set: of the `candidates` (node ids: rows of
        the tree's `states` and costs-to-come `costs`), the position k of the one whose
        valid exact connection onto z_to gives the least cost-to-come below `bar` by
        EPS, and that edge; None if none beats the bar (`after(ids)`: the primitives
        that made those nodes). Candidates go in the order of their cost bounds; each
        one found valid raises the bar for the rest. A primitive that can judge the
        whole set at once (compiled) overrides this."""
        starts, costs = states.take(candidates, axis=0), costs[candidates]
        bound = costs + self.connect_costs(starts, z_to[None, :], bar - costs)
        order = np.flatnonzero(bound < bar - EPS)  # (the rest cannot win)
        order = order[np.argsort(bound[order], kind="stable")]
        best = None
        while order.size:
            found = self.first_valid_connection(starts[order], z_to, bar - costs[order] - EPS,
                                                after(candidates[order]))
            if found is None:
                break
            k, edge = found
            best, bar = (int(order[k]), edge), costs[order[k]] + edge.cost
            if self.exact_cost_bound:
                break  # candidates are sorted by their exact cost: the first valid one wins
            order = order[k + 1:]
            order = order[bound[order] < bar - EPS]
        return best

    def rewiring(self, z_from: np.ndarray, cost_from: float, states: np.ndarray,
                 costs: np.ndarray, candidates: np.ndarray, after: str | None
                 ) -> tuple[np.ndarray, list[Edge | None]]:
        """Rewire over a whole Near set: the positions of the `candidates` (node ids:
        rows of `states` and `costs`) whose cost bound through z_from (cost-to-come
        `cost_from`) wins by EPS, and per such node the first valid exact connection
        that does (`valid_connections`), or None. A primitive that can judge the whole
        set at once (compiled) overrides this."""
        ends, costs = states.take(candidates, axis=0), costs[candidates]
        bound = cost_from + self.connect_costs(z_from[None, :], ends, costs - cost_from)
        improving = np.flatnonzero(bound < costs - EPS)
        if improving.size == 0:
            return improving, []
        return improving, self.valid_connections(z_from, ends[improving],
                                                 costs[improving] - cost_from - EPS, after)

    def first_valid_connection(self, starts: np.ndarray, z_to: np.ndarray,
                               budgets: np.ndarray, after: Sequence[str | None]
                               ) -> tuple[int, Edge] | None:
        """ChooseParent's candidates in the caller's order: the first k with a valid
        exact connection from starts[k] onto z_to cheaper than budgets[k], and that edge
        (`after[k]`: the primitive that made starts[k]). Per start the options are tried
        as `connect_options` offers them, and none after one that is not cheaper."""
        for k, options in self.connection_options_each(starts, z_to[None], budgets):
            edge = self._first_valid(options, budgets[k], after[k])
            if edge is not None:
                return k, edge
        return None

    def valid_connections(self, z_from: np.ndarray, ends: np.ndarray, budgets: np.ndarray,
                          after: str | None) -> list[Edge | None]:
        """Rewire's candidates: per end, the first valid exact connection from z_from
        cheaper than its budget that reproduces the end's full state (`same_state`), or
        None (`after`: the primitive that made z_from)."""
        out: list[Edge | None] = [None] * len(ends)
        for j, options in self.connection_options_each(z_from[None], ends, budgets):
            out[j] = self._first_valid(options, budgets[j], after, target=ends[j])
        return out

    def connection_options_each(self, starts: np.ndarray, ends: np.ndarray,
                                budgets: np.ndarray) -> Iterator[tuple[int, Iterator[Edge]]]:
        """Per pair k of starts and ends (N or 1, STATE_SIZE each, broadcast), in order:
        k and `connect_options` of the pair under budgets[k]. Pairs that surely offer
        nothing cheaper may be left out: a primitive that can tell for all at once
        (compiled) saves building and asking each."""
        last_start, last_end = len(starts) - 1, len(ends) - 1
        for k in range(len(budgets)):
            yield k, self.connect_options(starts[min(k, last_start)], ends[min(k, last_end)],
                                          budgets[k])

    def _first_valid(self, options: Iterator[Edge], budget: float, after: str | None,
                     target: np.ndarray | None = None) -> Edge | None:
        for edge in options:
            if edge.cost >= budget:
                return None
            if target is not None and not self.same_state(edge.end, target):
                continue
            if self.valid(edge, after):
                return edge
        return None

    def candidate_mask(self, states: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Among members, which may start an edge to z (e.g. locomotion keeps tau)."""
        return np.ones(len(states), dtype=bool)

    def end_mask(self, states: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Among members, which an edge from z may end at (the Rewire direction)."""
        return self.candidate_mask(states, z)

    def same_state(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether an edge ending in `a` reproduces node `b` closely enough to rewire it
        without invalidating b's children (every dimension, not only the image space)."""
        d = np.abs(a - b)
        d[THETA] = abs(wrap_angle(a[THETA] - b[THETA]))
        return bool(np.all(d <= SAME_STATE_TOLERANCE))

