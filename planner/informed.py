"""Informed search after the first solution (Informed RRT*, Gammell et al. 2014), for
time-cost plans over the locomotion and manipulation image spaces.

Once a plan of cost c_best exists, only states through which a cheaper plan could pass
are worth sampling or keeping: those with g_lb(z) + h_lb(z) < c_best, where g_lb bounds
the time from the start to z and h_lb the time from z to the goal from below. Both are
admissible (never above the true time): planner/informed_bounds.py builds them from
what every plan must do.

The informed sampler draws the primitive's ordinary samples (bias samples included)
and keeps the first that lies in the informed set, a bounded number of tries, from the
search's seeded generator (so the search stays deterministic). Pruning drops nodes
outside the informed set which lead to no node inside it, never the best plan's: no
cheaper plan can pass through them, whatever rewiring follows. It rebuilds the tree
from the rest so that every invariant (cost = parent's cost + edge cost, children
lists, image-space indices) holds anew.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.image_space import ImageSpace, dims_index
from planner.informed_bounds import TimeBounds, first_admitted
from planner.planar import wrap_angle
from planner.primitive import EPS, Edge, Primitive
from planner.primitives.manipulation import Manipulation
from planner.state import TAU, THETA, V, X, Y
from planner.tree import ROOT, Tree

#: draws per informed sample before the round gives up (the set may be tiny), and
#: how many are judged at once: one, then batches
SAMPLE_TRIES = 16
SAMPLE_BATCHES = (1, 5, 5, 5)
#: the tree is rebuilt only when at least this share of its nodes can go
PRUNE_SHARE = 0.05
#: share of informed rounds that first try a state near the best plan, the standard
#: deviations of its step per state dimension (x, y, theta, v, tau), and how densely
#: the plan's states are taken (s)
PATH_BIAS = 0.5
PATH_STEP = np.array([0.1, 0.1, 0.3, 0.1, 0.05])
PATH_DT = 0.1
#: share of those that refine the plan's manipulation entry instead, the standard
#: deviation of its speed step (m/s), of the pass's radius step (m), of its angle step
#: about the object and of the heading's step beyond that turn (rad) and curvature step
#: (1/m), and how many candidates one round places
ENTRY_SHARE = 0.2
ENTRY_SPEED_STEP = 0.05
ENTRY_STEP = 0.02
ENTRY_ANGLE_STEP = 0.1
ENTRY_HEADING_STEP = 0.03
ENTRY_CURVATURE_STEP = 0.3
ENTRY_TRIES = 16
#: share of those that move one of the plan's locomotion joints instead (a node where
#: an edge of the plan hands over to the next of the same primitive), the share of
#: these that make a new joint (from a state along the plan's locomotion), and the
#: standard deviations of that small step per state dimension (x, y, theta, v, tau)
JOINT_SHARE = 0.3
NEW_JOINT_SHARE = 0.5
JOINT_STEP = np.array([0.03, 0.03, 0.1, 0.03, 0.0])


@dataclass(frozen=True)
class NearStep:
    """`InformedSearch.near_best`'s step in one image space: its dimensions' index into
    a state, the step's deviations there (PATH_STEP), the space's bounds, and whether
    theta (which wraps) is among them."""

    index: slice | list[int]
    deviations: np.ndarray
    low: np.ndarray
    high: np.ndarray
    wraps: bool

    @classmethod
    def of(cls, space: ImageSpace) -> NearStep:
        return cls(dims_index(space.dims), PATH_STEP[list(space.dims)],
                   space.bounds[:, 0].copy(), space.bounds[:, 1].copy(), THETA in space.dims)

    @property
    def size(self) -> int:
        return self.deviations.size


class InformedSearch:
    """The informed sampler and the pruning rule of one search."""

    def __init__(self, bounds: TimeBounds, primitives: list[Primitive],
                 rng: np.random.Generator | None = None):
        self.bounds = bounds
        self.prims = primitives
        #: tau values a sample with tau left open (NaN) may take: the locomotion sheets
        self._sheets = np.array(sorted({0.0, bounds.goal_tau}))
        #: whether a primitive's samples leave the speed open (its image space lacks it)
        self._speed_open = [V not in p.space.dims for p in primitives]
        #: the search's generator, for samples near the best plan (None: none drawn)
        self.rng = rng
        #: states along the best plan so far, per primitive: those it ran (prune sets it)
        self._along: list[np.ndarray] = [np.zeros((0, len(bounds.start)))
                                         for _ in primitives]
        self._entries = list(self._along)
        self._joints = list(self._along)
        self._steps = [NearStep.of(p.space) for p in primitives]
        self._joint_steps = [JOINT_STEP[list(p.space.dims)] for p in primitives]
        self._manipulation = next((p for p in primitives if isinstance(p, Manipulation)),
                                  None)
        #: the last best plan's edges, by id, and their states every PATH_DT seconds
        self._sampled: dict[int, tuple[Edge, np.ndarray]] = {}
        #: `_through` of the nodes of a tree so far (the last one pruned or rebuilt)
        self._known_tree: Tree | None = None
        self._known = np.zeros(0)

    # -- the informed sampler ------------------------------------------------------------
    def sample(self, pi: int, draw: Callable[[], tuple[np.ndarray, bool]],
               best: float) -> tuple[np.ndarray, bool] | None:
        """The first of up to SAMPLE_TRIES draws through which a plan cheaper than
        `best` could pass (a sample with tau open pinned to the only sheet where it
        can, if only one), or None. Draws are judged one, then a batch at a time: most
        are admitted while the set is large, and the bounds cost one call per batch
        once it is small. A share PATH_BIAS of rounds first tries a state near the best
        plan (see `near_best`)."""
        if self.rng is not None and self.rng.random() < PATH_BIAS:
            drawn = self.near_best(pi, self.rng)
            if drawn is not None:
                admitted = self.admit(pi, [drawn], best)
                if admitted is not None:
                    return admitted
        tried = 0
        for size in SAMPLE_BATCHES:
            size = min(size, SAMPLE_TRIES - tried)
            batch = [draw() for _ in range(size)]
            tried += size
            admitted = self.admit(pi, batch, best)
            if admitted is not None:
                return admitted
        return None

    def admit(self, pi: int, batch: list[tuple[np.ndarray, bool]],
              best: float) -> tuple[np.ndarray, bool] | None:
        """The first sample of `batch` (state, reach exactly) through which a plan
        cheaper than `best` could pass, with tau pinned where only one sheet can; None if
        none. The speed, where the primitive's image space lacks it, is left open unless
        the sample is to be reached exactly (a full state). One compiled call judges the
        batch (`first_admitted`)."""
        probes = np.array([z for z, _ in batch])
        if self._speed_open[pi]:
            for k, (_, exact) in enumerate(batch):
                if not exact:
                    probes[k, V] = np.nan
        k, sheet = first_admitted(probes, self._sheets, best - EPS, *self._admit_constants)
        if k < 0:
            return None
        z, exact = batch[k]
        if sheet >= 0:
            z = z.copy()
            z[TAU] = self._sheets[sheet]
        return z, exact

    @functools.cached_property
    def _admit_constants(self) -> tuple:
        """What `first_admitted` takes after the states, the sheets and the bar (the
        bounds' path lengths are built when first asked for)."""
        b = self.bounds
        return b.lengths.bank, b.task is not None, b.terms

    def near_best(self, pi: int, rng: np.random.Generator) -> tuple[np.ndarray, bool] | None:
        """A state of primitive pi near the best plan, and whether to reach it exactly;
        None before a plan exists. Mostly one of the plan's own states where pi ran it,
        moved by a Gaussian step (PATH_STEP per state dimension) and clipped into pi's
        image space. A share ENTRY_SHARE of them is instead an entry for a faster
        grasp like the plan's (`_faster_entry`, from the plan's manipulation entries pi
        ran to), to be reached exactly: the grasp on the move gets faster, which the
        moving entry's construction rarely offers twice. Uniform informed samples keep
        the rest of the set covered: these only make the search refine the plan it
        has. A share JOINT_SHARE is one of the plan's locomotion joints moved by a
        small step (JOINT_STEP), to be reached exactly: the plan's time varies smoothly
        with where its joints lie, so a small move of one often shortens both edges
        through it, while a sample near the plan rarely lands that close to a better
        joint (seeds whose first joints were poor stayed several percent above the
        best). A share NEW_JOINT_SHARE of those moves a state along the plan's
        locomotion instead: a new joint, where one edge of the plan is too stiff to
        bend into the best path (a Dubins word and one speed profile)."""
        joints = self._joints[pi]
        if len(joints) and rng.random() < JOINT_SHARE:
            rows = self._along[pi] if rng.random() < NEW_JOINT_SHARE else joints
            z = rows[rng.integers(len(rows))].copy()
            return self._moved(pi, z, self._joint_steps[pi], rng), True
        entries = self._entries[pi]
        if len(entries) and rng.random() < ENTRY_SHARE:
            z = self._faster_entry(entries[rng.integers(len(entries))], rng)
            return None if z is None else (z, True)
        along = self._along[pi]
        if len(along) == 0:
            return None
        z = along[rng.integers(len(along))].copy()
        return self._moved(pi, z, self._steps[pi].deviations, rng), False

    def _moved(self, pi: int, z: np.ndarray, deviations: np.ndarray,
               rng: np.random.Generator) -> np.ndarray:
        """z moved (in place) by a Gaussian step, `deviations` per dimension of
        primitive pi's image space, and clipped into that space."""
        step = self._steps[pi]
        # numpy's normal(0, deviations) as numpy draws it, less its per-call checks
        moved = z[step.index] + (0.0 + deviations * rng.standard_normal(step.size))
        z[step.index] = np.minimum(np.maximum(moved, step.low), step.high)
        if step.wraps:
            z[THETA] = wrap_angle(z[THETA])
        return z

    def _faster_entry(self, entry: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
        """An entry for a grasp like the best plan's but faster, or None: candidates placed
        as `EntryPlacement.candidates` places them (back along the pass from where the yaw
        axis is in the engaged window's middle) at a speed a half-Gaussian step above the
        entry's, up to the trim speed, around the best plan's own pass: the yaw axis'
        angle and distance from the object in the window's middle, the heading and the
        curvature there, each moved by a small step; the heading turns with the angle
        (and a smaller step of its own), so the pass stays tangent to its circle about
        the object where the task needs it nearest (moved apart, most candidates swept
        into the table or lost the object, and seeds stuck at a slow, poorly shaped
        grasp stayed up to 6% above the best). The first of ENTRY_TRIES whose whole
        task completes (free and in reach): the set of entries that complete is thin,
        and a step from the best entry alone almost always misses it. Where the task
        is done standing (sequential), a stop nearby."""
        m = self._manipulation
        task, trim = m.task, self.bounds.task.trim_speed
        if trim <= 0.0:
            return _stop_nearby(entry, rng)
        mid, k = self._best_pass()
        (ox, oy, _), (mx, my) = m.object_in_base(mid[None])[0], task.arm.mount_xy
        r = math.hypot(ox - mx, oy - my)
        a = mid[THETA] + math.atan2(my - oy, mx - ox)  # the yaw axis seen from the object
        n = ENTRY_TRIES
        # the steps, numpy's normal(0, deviation) as numpy draws them one call each (the
        # speed's, n curvatures', the radius', n angles', n headings'), in one call
        g = rng.standard_normal(3 * n + 2)
        v = min(entry[V] + abs(0.0 + ENTRY_SPEED_STEP * g[0]), trim)
        curvature = k + (0.0 + ENTRY_CURVATURE_STEP * g[1:n + 1])
        # the pass as near as the plan's, no farther than each arc keeps the object in reach
        widest = np.maximum(m.entries.widest_pass(v, curvature)[1], EPS)
        near = max(r + (0.0 + ENTRY_STEP * g[n + 1]), 0.0)
        angles = 0.0 + ENTRY_ANGLE_STEP * g[n + 2:n + 2 + n]
        # the heading keeps its angle to the yaw axis' bearing from the object: the pass
        # stays tangent to its circle about the object in the window's middle
        headings = mid[THETA] + angles + (0.0 + ENTRY_HEADING_STEP * g[n + 2 + n:])
        z, ok = m.entries.candidates(v, 0.0, a + angles, headings, curvature,
                                     np.minimum(near / widest, 1.0) ** 2)
        survivors = z[ok]
        passing = m.entries.first_completing(survivors)
        return None if passing is None else survivors[passing]

    def _best_pass(self) -> tuple[np.ndarray, float]:
        """The best plan's manipulation state in the engaged window's middle and its
        curvature there (heading change per metre; 0 standing still)."""
        along = self._along[self.prims.index(self._manipulation)]
        middle = (1.0 + self._manipulation.task.engage_tau) / 2.0
        i = int(np.argmin(np.abs(along[:, TAU] - middle)))
        a, b = along[max(i - 1, 0)], along[min(i + 1, len(along) - 1)]
        run = math.hypot(b[X] - a[X], b[Y] - a[Y])
        return along[i], wrap_angle(b[THETA] - a[THETA]) / run if run > EPS else 0.0

    def _record_best(self, tree: Tree, best_node: int) -> None:
        """The best plan's states every PATH_DT seconds along each edge, by the
        primitive that made the edge; and its manipulation entries, by the primitive
        that reached them; and its locomotion joints, by their primitive."""
        along: list[list[np.ndarray]] = [[] for _ in self.prims]
        entries: list[list[np.ndarray]] = [[] for _ in self.prims]
        joints: list[list[np.ndarray]] = [[] for _ in self.prims]
        sampled: dict[int, tuple[Edge, np.ndarray]] = {}
        for k in tree.path_to(best_node)[1:]:
            edge = tree.edges[k]
            if edge is None or edge.duration <= EPS:
                continue
            along[int(tree.origin[k])].append(self._states_along(edge, sampled))
            parent = int(tree.parent[k])
            if self.prims[int(tree.origin[k])] is self._manipulation and parent != 0 \
                    and self.prims[int(tree.origin[parent])] is not self._manipulation:
                entries[int(tree.origin[parent])].append(tree.states[parent].copy())
            if self.prims[int(tree.origin[k])] is not self._manipulation and parent != 0 \
                    and tree.origin[parent] == tree.origin[k]:
                joints[int(tree.origin[k])].append(tree.states[parent].copy())
        self._sampled = sampled
        empty = np.zeros((0, tree.states.shape[1]))
        self._along = [np.concatenate(a) if a else empty for a in along]
        self._entries = [np.array(e) if e else empty for e in entries]
        self._joints = [np.array(j) if j else empty for j in joints]

    def _states_along(self, edge: Edge, sampled: dict[int, tuple[Edge, np.ndarray]]
                      ) -> np.ndarray:
        """The edge's states every PATH_DT seconds, end to end, recorded in `sampled`; as
        the last best plan's were where it is one of its edges (most of a better plan's
        edges are the last one's, and an edge never changes)."""
        known = self._sampled.get(id(edge))
        if known is not None and known[0] is edge:
            along = known[1]
        else:
            n = max(1, int(math.ceil(edge.duration / PATH_DT)))
            along = edge.sample(np.linspace(0, edge.duration, n + 1))
        sampled[id(edge)] = edge, along
        return along

    # -- pruning ---------------------------------------------------------------------
    def prunable(self, tree: Tree, best_node: int) -> np.ndarray:
        """(n,) mask of nodes outside the informed set (g_lb + h_lb cannot beat the best
        plan) that lead to no node inside it; never the best plan's nodes. Judged by
        the bound on the cost-to-come rather than the node's cost: a node that a later
        rewire could bring cheaply is kept (its state may be hard to find again, e.g.
        a moving manipulation entry)."""
        best = float(tree.cost[best_node])
        hopeless = self._through(tree) >= best - EPS
        keep = ~hopeless
        keep[0] = True
        keep[tree.path_to(best_node)] = True
        # a kept node keeps its ancestors: from the kept nodes up, a generation at a
        # time, keeping the parents not kept yet, until none is left
        parent = tree.parent
        frontier = np.flatnonzero(keep)
        while frontier.size:
            up = parent[frontier]
            up = up[up != ROOT]
            frontier = up[~keep[up]]
            keep[frontier] = True
        return ~keep

    def _through(self, tree: Tree) -> np.ndarray:
        """The bound on the cost of any plan through each node of `tree`
        (`TimeBounds.through`), bounded anew only for the nodes added since the last
        prune: a node's state never changes, nor therefore its bound."""
        n = len(tree)
        known = self._known if self._known_tree is tree else np.zeros(0)
        if known.size < n:
            known = np.concatenate([known, self.bounds.through(tree.states[known.size:n])])
        self._known_tree, self._known = tree, known
        return known[:n]

    def prune(self, tree: Tree, goal_nodes: list[int],
              best_node: int) -> tuple[Tree, list[int]] | None:
        """The tree without its prunable nodes, and the goal nodes renumbered; None when
        fewer than PRUNE_SHARE of the nodes could go. The new tree's image-space indices
        are empty: the search registers its nodes. Records the best plan's states for
        `near_best`."""
        self._record_best(tree, best_node)
        drop = self.prunable(tree, best_node)
        if np.count_nonzero(drop) < PRUNE_SHARE * len(tree):
            return None
        rebuilt, renumber = rebuild(tree, ~drop, [p.space for p in self.prims])
        kept = renumber >= 0
        known = np.empty(len(rebuilt))
        known[renumber[kept]] = self._through(tree)[kept]
        self._known_tree, self._known = rebuilt, known
        return rebuilt, [int(renumber[g]) for g in goal_nodes if not drop[g]]


def rebuild(tree: Tree, keep: np.ndarray, spaces: list) -> tuple[Tree, np.ndarray]:
    """A new tree of the kept nodes (a kept node's parent must be kept), parents before
    children, each cost recomputed as its parent's plus its edge cost; and the map from
    old node ids to new ones (-1 for a dropped node). Image-space indices start empty."""
    new = Tree(tree.states[0].copy(), len(spaces), metrics=spaces)
    n = len(tree)
    # the per-node numbers as Python lists: the walk reads them one node at a time
    kept, origin, edge_cost = keep.tolist(), tree.origin[:n].tolist(), tree.edge_cost[:n].tolist()
    states, edges, children = tree.states, tree.edges, tree.children
    renumber = [-1] * n
    renumber[0] = 0
    queue = [0]
    for k in queue:  # breadth first: the queue grows as it is walked
        for c in children[k]:
            if kept[c]:  # (`add` copies the state into the new tree)
                renumber[c] = new.add(states[c], renumber[k], origin[c], edges[c],
                                      edge_cost[c])
                queue.append(c)
    return new, np.array(renumber, dtype=np.int64)


def _stop_nearby(entry: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A standing entry moved by a small step (ENTRY_STEP) in position and heading."""
    z = entry.copy()
    z[V] = 0.0
    z[X:Y + 1] += rng.normal(0.0, ENTRY_STEP, 2)
    z[THETA] = wrap_angle(z[THETA] + rng.normal(0.0, ENTRY_STEP))
    return z
