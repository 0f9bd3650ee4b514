"""P-Search* (Algorithm 1) and LocalRRT*: RRT* grown on the union of the primitives'
image spaces.

Each round samples every primitive whose trigger holds somewhere in the tree, and runs
LocalRRT* in that primitive's image space: Nearest (same image space only), Steer,
Unfeasible (the primitive's dynamic checks, which see the parent's primitive),
ObstacleFree (swept disc with the clearance delta), Near (Karaman-Frazzoli radius with
the largest dimension over the primitives, or its k-nearest form), ChooseParent over
every candidate that can reach the new node, and Rewire through every primitive that
can start at the new node. Costs are cached and propagated after each rewire. The loop
is anytime: it keeps improving after the first solution and records cost over time;
from then on an informed search (planner/informed.py) samples only where a cheaper plan
could pass, prunes what cannot lead to one, and stops goal biasing; and no node is added
that is too dear already to lie on one (its cost plus the bound on its time to the goal).

Two shortcuts serve what RRT* would otherwise find only through many lucky samples:
bias samples that must be reached exactly (manipulation entries, placed so the task can
succeed from them) are joined by ChooseParent over their Near set, and a new node tries
the goal and each primitive's completion (a whole manipulation) directly.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from planner.graph import PrimitiveGraph
from planner.informed import InformedSearch
from planner.informed_bounds import time_bounds
from planner.primitive import EPS, Edge, Primitive
from planner.search_problem import BiasSampler, PlanningError, Problem, SearchSettings
from planner.search_result import SearchResult
from planner.state import XY
from planner.tree import Tree

#: the planner's entry point: what the search is asked and what it answers
__all__ = ["BiasSampler", "PlanningError", "Problem", "PSearch", "SearchResult",
           "SearchSettings"]


class PSearch:
    def __init__(self, problem: Problem, settings: SearchSettings = SearchSettings()):
        self.problem = problem
        self.settings = settings
        self.prims = problem.primitives
        self.graph = PrimitiveGraph(self.prims)
        self.rng = np.random.default_rng(settings.seed)
        self.dim = max(p.space.dimension for p in self.prims)
        d = self.dim
        unit_ball = math.pi ** (d / 2) / math.gamma(d / 2 + 1)
        self._gamma = [
            settings.rewire_factor * (2 * (1 + 1 / d) * p.space.measure() / unit_ball) ** (1 / d)
            for p in self.prims
        ]
        #: the primitive that made a node, by its origin (the start's, -1, is None)
        self._names = np.array([p.name for p in self.prims] + [None], dtype=object)
        # OMPL's k-nearest constant: k_rrt = s 2^(d+1) e (1 + 1/d)
        self._k_rrt = settings.rewire_factor * 2 ** (d + 1) * math.e * (1 + 1 / d)
        self._k_of = (-1, 0)  # the last tree size `_k` was asked at, and its answer
        bounds = time_bounds(problem.start, self.prims, problem.goal) \
            if settings.informed else None
        self.informed = InformedSearch(bounds, self.prims, self.rng) \
            if bounds is not None else None
        self.best_cost = math.inf

    # -- Algorithm 1 --------------------------------------------------------------------
    def solve(self) -> SearchResult:
        self.graph.check_connected()
        start = np.asarray(self.problem.start, dtype=float)
        self.tree = tree = Tree(start, len(self.prims), metrics=[p.space for p in self.prims])
        self._index_new(0)
        if not any(p.space.world.points_free(start[None, XY])[0] for p in self.prims):
            raise PlanningError("the start lies inside an (inflated) obstacle or out of bounds")
        if not any(tree.count(i) for i in range(len(self.prims))):
            raise PlanningError("the start lies in no primitive's image space")
        goal, s = self.problem.goal, self.settings
        self.goal_nodes: list[int] = []
        self._set_plan([])
        if goal.reached(start):
            self.goal_nodes.append(0)
        history: list[tuple[float, int, float]] = []
        best, first_time, first_it = math.inf, math.nan, math.inf
        t0 = time.perf_counter()
        stopped_by, it = "iterations", 0
        after = math.inf if s.iterations_after_solution is None else s.iterations_after_solution
        for it in range(1, s.max_iterations + 1):
            if time.perf_counter() - t0 > s.time_limit:
                stopped_by, it = "time_limit", it - 1
                break
            if it - 1 - first_it >= after:
                stopped_by, it = "after_solution", it - 1
                break
            for pi, p in enumerate(self.prims):
                if tree.count(pi) == 0:
                    continue  # xi holds nowhere in the tree yet
                if p.sampling_share < 1.0 and self.rng.random() >= p.sampling_share:
                    continue
                drawn = self._sample(pi, p)
                if drawn is not None:  # (None: no informed sample was found)
                    self._local_rrt_star(pi, *drawn)
            if self.goal_nodes:
                c = self._goal_cost()
                if c < best - EPS:
                    elapsed = time.perf_counter() - t0
                    if not history:
                        first_time, first_it = elapsed, it
                    best = self.best_cost = c
                    history.append((elapsed, it, c))
                    tree = self._prune()
                    self._set_plan(tree.path_to(self._best_goal_node()))
        elapsed = time.perf_counter() - t0
        best_node = self._best_goal_node() if self.goal_nodes else None
        if best_node is not None:
            history.append((elapsed, it, float(tree.cost[best_node])))
        return SearchResult(tree, self.prims, best_node, it, elapsed, first_time, history,
                            stopped_by)

    def _sample(self, pi: int, p: Primitive) -> tuple[np.ndarray, bool] | None:
        """A sample for primitive pi, and whether to reach it exactly; once a plan
        exists, an informed search draws only where a cheaper one could pass (None if
        its tries found no such sample)."""
        goal, rng = self.problem.goal, self.rng
        informed = self.informed is not None and bool(self.goal_nodes)
        if pi == goal.primitive and len(self.goal_nodes) < goal.max_goal_samples \
                and not informed and rng.random() < self.settings.goal_bias:
            return goal.sample(rng), False
        if informed:
            return self.informed.sample(pi, lambda: self._draw(pi, p), self.best_cost)
        return self._draw(pi, p)

    def _draw(self, pi: int, p: Primitive) -> tuple[np.ndarray, bool]:
        """A bias sample (with its probability) or a uniform one of primitive pi."""
        rng = self.rng
        for bias in self.problem.bias:
            if bias.primitive == pi and rng.random() < bias.probability:
                return bias.sample(rng), bias.reach_exactly
        return p.sample(rng), False

    def _prune(self) -> Tree:
        """After an improvement, drop the nodes that cannot lead to a cheaper plan
        (informed search only) and register the rest anew; returns the tree."""
        if self.informed is None:
            return self.tree
        pruned = self.informed.prune(self.tree, self.goal_nodes, self._best_goal_node())
        if pruned is not None:
            self.tree, self.goal_nodes = pruned
            tree, n = self.tree, len(self.tree)
            states = tree.states[:n]
            # each primitive's members at once, as `_index_new` registers them node by node
            for qi, p in enumerate(self.prims):
                nodes = np.flatnonzero(p.members(states, tree.origin[:n]))
                tree.index_many(qi, nodes, p.space.weighted_rows(states[nodes]))
        return self.tree

    def _set_plan(self, nodes: list[int]) -> None:
        """Keep the best plan's nodes (Near candidates of exact samples,
        `_with_plan_nodes`), and which of them lie in each image space: a node's
        membership never changes, since rewiring keeps its state and its origin."""
        tree = self.tree
        #: the best plan's nodes, root first
        self.plan_nodes = plan = np.array(nodes, dtype=np.int64)
        #: per image space, the plan's nodes that are its members
        self._plan_members = [plan[p.members(tree.states[plan], tree.origin[plan])]
                              for p in self.prims]

    def _goal_cost(self) -> float:
        """The best goal node's cost (asked often: Python's min of a few is the cheaper)."""
        return min(map(self.tree.cost.item, self.goal_nodes))

    def _best_goal_node(self) -> int:
        ids = np.asarray(self.goal_nodes)
        return int(ids[np.argmin(self.tree.cost[ids])])

    # -- LocalRRT* ----------------------------------------------------------------------
    def _local_rrt_star(self, pi: int, z_rand: np.ndarray, exact: bool = False) -> None:
        """One extension in primitive pi's image space. `exact`: z_rand must be reached
        as it is, by the best of its Near set, or not at all."""
        tree, p = self.tree, self.prims[pi]
        i_near = self._nearest(pi, z_rand)                                   # Nearest
        if i_near is None:
            return
        if exact:
            edge, z_new = None, z_rand
        else:
            edge = p.first_valid_steer(tree.states[i_near], z_rand,        # Steer,
                                       self._origin_names(i_near))         # Unfeasible,
            if edge is None or edge.duration <= EPS:                       # ObstacleFree
                return  # (a zero-length edge would only duplicate its parent)
            z_new = edge.end
        cap = self._cost_cap(z_new)
        if cap == -math.inf:
            return  # (no way into z_new can lie on a cheaper plan)
        near = self._near_set(pi, z_new, p.candidate_mask)                   # Near
        if exact and self.plan_nodes.size:
            near = self._with_plan_nodes(pi, near, z_new)
        parent, best_edge = self._choose_parent(p, near, i_near, edge, z_new, cap)
        if best_edge is None or best_edge.duration <= EPS:
            return
        new = tree.add(best_edge.end, parent, pi, best_edge, best_edge.cost)
        coords = self._index_new(new)
        self._rewire(new, coords, pi, near)
        self._connect_directly(new, coords)

    def _connect_directly(self, node: int, coords: list[np.ndarray | None]) -> None:
        """Shortcuts from a new node that RRT* would otherwise find only through many
        lucky samples: the goal (reaching it needs v = 0 exactly), and the completion of
        a primitive that may run from here (a moving manipulation cannot be rewired
        once chained, so it had better be whole); the goal only from a node cheaper than
        the best plan (no edge costs less than nothing), a completion only where it could
        lie on a cheaper plan (`_cost_cap`). `coords`: by `_index_new`."""
        tree, goal = self.tree, self.problem.goal
        z, best = tree.states[node], self._goal_cost() if self.goal_nodes else math.inf
        if goal.reached(z):
            self.goal_nodes.append(node)
            return
        if coords[goal.primitive] is not None and tree.cost[node] < best:
            end = self._try_edge(node, goal.primitive, goal.connection_target(z), best)
            if end is not None:
                self._index_new(end)
                self.goal_nodes.append(end)
        for qi, q in enumerate(self.prims):
            if coords[qi] is not None and qi != goal.primitive:
                target = q.completion_target(z)
                cap = -math.inf if target is None else self._cost_cap(target)
                end = None if cap == -math.inf else self._try_edge(node, qi, target, cap)
                if end is not None:
                    self._connect_directly(end, self._index_new(end))

    def _try_edge(self, node: int, qi: int, target: np.ndarray | None,
                  best: float = math.inf) -> int | None:
        """Connect `node` to `target` with primitive qi, only by an edge that makes the
        target cheaper than `best` (none dearer built or checked: +EPS, one left out
        loses even with round-off); the new node, or None."""
        tree, q = self.tree, self.prims[qi]
        if target is None:
            return None
        edge = q.connect(tree.states[node], target) if best == math.inf else \
            next(q.connect_options(tree.states[node], target, best - tree.cost[node] + EPS), None)
        if edge is None or tree.cost[node] + edge.cost >= best:
            return None
        if not q.valid(edge, self._origin_names(node)):
            return None
        return tree.add(edge.end, node, qi, edge, edge.cost)

    def _nearest(self, pi: int, z: np.ndarray) -> int | None:
        """The member of image space pi nearest to z (among those that may start an edge
        to z), or None."""
        p = self.prims[pi]
        index = self.tree.neighbour_index(pi)
        if index is None:
            return None
        return index.closest(p.space.weighted(z),
                             self._admit(p.filters_candidates, p.candidate_mask, z))

    def _near_set(self, qi: int, z: np.ndarray,
                  mask: Callable[[np.ndarray, np.ndarray], np.ndarray],
                  w: np.ndarray | None = None) -> np.ndarray:
        """Near in image space qi around z, among the members `mask` admits (if the
        primitive filters its candidates): the k nearest within the range, or those
        within the radius (at most max_neighbours, the nearest), in the candidates'
        order; ties at the k-th broken by it, as a scan of them all would. `w`: z's
        weighted coordinates in qi, where the caller has them."""
        q, s = self.prims[qi], self.settings
        index = self.tree.neighbour_index(qi)
        if index is None:
            return np.zeros(0, dtype=np.int64)
        admit = self._admit(q.filters_candidates, mask, z)
        if w is None:
            w = q.space.weighted(z)
        if s.neighbours == "k_nearest":
            return index.nearest(w, self._k(), s.neighbour_range, admit)
        return index.within(w, self._radius(qi), admit, s.max_neighbours)

    def _with_plan_nodes(self, pi: int, near: np.ndarray, z: np.ndarray) -> np.ndarray:
        """The Near set of an exact sample of primitive pi with the best plan's nodes
        that pi's candidates admit added (after it): such a sample (a manipulation entry,
        a plan's joint moved a little, planner/informed.py) is drawn to reshape that
        plan, and a dense tree's k nearest often leave out the plan's own nodes before
        and after it, which its ChooseParent and Rewire need."""
        tree, p, plan = self.tree, self.prims[pi], self._plan_members[pi]
        if p.filters_candidates:
            plan = plan[p.candidate_mask(tree.states[plan], z)]
        outside = np.ones(len(tree), dtype=bool)  # (a mask: np.isin is slow on few ids)
        outside[near] = False
        extra = plan[outside[plan]]
        return np.concatenate([near, extra]) if extra.size else near

    def _admit(self, filters: bool, mask: Callable[[np.ndarray, np.ndarray], np.ndarray],
               z: np.ndarray) -> Callable[[np.ndarray], np.ndarray] | None:
        """Which of some members (by their states) `mask` admits as candidates around z
        (None: all)."""
        return (lambda states: mask(states, z)) if filters else None

    def _k(self) -> int:
        """How many nearest members Near takes (k-nearest form)."""
        n = self.tree.n
        if self._k_of[0] != n:  # (asked several times per node)
            k = int(math.ceil(self._k_rrt * math.log(n + 1)))
            self._k_of = (n, min(k, self.settings.max_neighbours))
        return self._k_of[1]

    def _radius(self, pi: int) -> float:
        """The Karaman-Frazzoli radius of Near in image space pi."""
        n = self.tree.n
        return self._gamma[pi] * (math.log(n + 1) / (n + 1)) ** (1 / self.dim)

    def _choose_parent(self, p: Primitive, near: np.ndarray, i_near: int, edge: Edge | None,
                       z_new: np.ndarray, cap: float) -> tuple[int, Edge | None]:
        """The cheapest valid way into z_new: from i_near by `edge`, or from a Near node
        (with no `edge`, i_near too is only a candidate); none (edge None) if no way
        costs less than `cap` (`_cost_cap`)."""
        tree = self.tree
        if edge is not None and tree.cost[i_near] + edge.cost < cap:
            near, bar = near[near != i_near], tree.cost[i_near] + edge.cost
        else:
            edge, bar = None, cap
        if near.size == 0:
            return i_near, edge
        found = p.choose_parent(z_new, tree.states, tree.cost, near, self._origin_names, bar)
        if found is None:
            return i_near, edge
        k, best_edge = found
        return int(near[k]), best_edge

    def _cost_cap(self, z: np.ndarray) -> float:
        """What reaching z may cost at most for a plan through it to beat the best one:
        the best plan's cost less the admissible bound on the time from z to the goal
        (inf before a plan, or without informed search; -inf where the bound on the time
        from the start to z already reaches that: no way into z can). A node dearer than
        that could lead to a cheaper plan only after some rewire made it cheaper, and
        the informed search samples where such nodes would lie anyway; rejecting it
        spares its ChooseParent most candidates and the tree the node."""
        if self.informed is None or not math.isfinite(self.best_cost):
            return math.inf
        come, go = self.informed.bounds.bounds_of(z)
        cap = self.best_cost - go
        return cap if come < cap else -math.inf

    def _rewire(self, new: int, coords: list[np.ndarray | None], pi: int,
                near_pi: np.ndarray) -> None:
        """Re-route nodes made by a primitive q through `new`, for every q that may start
        at `new` (so rewiring crosses primitives), keeping each node's full state.
        `coords`: the new node's, by `_index_new`; `near_pi` is the Near set already
        found in its own image space."""
        tree = self.tree
        z_new, c_new = tree.states[new], tree.cost[new]
        after, ancestors = self._origin_names(new), None
        for qi, q in enumerate(self.prims):
            if coords[qi] is None:
                continue
            near = near_pi if qi == pi and q.symmetric_candidates \
                else self._near_set(qi, z_new, q.end_mask, coords[qi])
            near = near[tree.origin[near] == qi]
            if near.size == 0:
                continue
            improving, edges = q.rewiring(z_new, c_new, tree.states, tree.cost, near, after)
            if edges.count(None) == len(edges):
                continue  # (no valid connection wins)
            if ancestors is None:  # (rewiring one of them would loop; rewiring others
                ancestors = set(tree.path_to(new))  # leaves new's path as it is)
            nodes = near[improving]
            for j, cost, e in zip(nodes.tolist(), tree.cost[nodes].tolist(), edges, strict=True):
                if tree.cost[j] != cost:  # an earlier rewire made j cheaper
                    e = q.valid_connections(z_new, tree.states[j:j + 1],
                                            np.array([tree.cost[j] - c_new - EPS]), after)[0]
                if e is not None and j not in ancestors:
                    tree.rewire(j, new, e, e.cost)

    def _origin_names(self, nodes: int | np.ndarray) -> str | None | np.ndarray:
        """The names of the primitives that made `nodes`, a node or an array of them
        (None for the start)."""
        return self._names[self.tree.origin[nodes]]

    def _index_new(self, node: int) -> list[np.ndarray | None]:
        """Register the node in every image space it lies in; returns, per image space,
        its weighted coordinates there (None where it is no member), which its Rewire's
        Near sets reuse."""
        tree = self.tree
        state = tree.states[node]
        origin = tree.origin[node:node + 1]
        coords = [p.space.weighted(state) if p.members(state, origin)[0] else None
                  for p in self.prims]
        for qi, coord in enumerate(coords):
            if coord is not None:
                tree.index(qi, node, coord)
        return coords
