"""The straight-line primitive's compiled ChooseParent and Rewire against the readable
defaults of planner/primitive.py (built on one connection per candidate) and against a
brute-force scan: the same parent, the same rewired set, the same edges."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.primitive import EPS, Primitive
from planner.primitives.straight_line import StraightLine, segment_lengths
from planner.psearch import PSearch, SearchSettings
from planner.state import XY
from tests.planner.test_benchmark_problem import load_benchmark


@pytest.fixture(scope="module")
def bench():
    return load_benchmark()


@pytest.fixture(scope="module")
def line(bench):
    return bench.reference_problem().primitives[0]


def near_set(line, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n states around the room (some inside boxes' inflations) and their costs-to-come,
    a few of them equal (ties)."""
    starts = np.array([line.sample(rng) for _ in range(n)])
    costs = rng.uniform(0.0, 6.0, n)
    if n > 3:
        costs[rng.integers(0, n, 2)] = costs[0]
    return starts, costs


def free(line, a: np.ndarray, b: np.ndarray) -> bool:
    return bool(line.space.world.segments_free(a[None, XY], b[None, XY])[0])


def test_segment_lengths_are_the_4d_euclidean_length(line):
    rng = np.random.default_rng(0)
    a, b = near_set(line, rng, 50)[0], near_set(line, rng, 50)[0]
    reference = np.linalg.norm(b[:, :4] - a[:, :4], axis=1)
    np.testing.assert_allclose(line.cost_many(a, b), reference, rtol=1e-15)
    np.testing.assert_allclose(line.cost_many(a[:1], b),  # one start against many ends
                               np.linalg.norm(b[:, :4] - a[0, :4], axis=1), rtol=1e-15)
    np.testing.assert_array_equal(segment_lengths(a, b, line._dim_ids),
                                  [line.connect(p, q).cost for p, q in zip(a, b, strict=True)])


def some_of(rng: np.random.Generator, n: int) -> np.ndarray:
    """A Near set's node ids among n nodes: some of them, in no particular order."""
    return rng.permutation(n)[: int(rng.integers(1, n + 1))]


@pytest.mark.parametrize("seed", range(40))
def test_choose_parent_matches_the_default_and_a_brute_force_scan(line, seed):
    rng = np.random.default_rng(seed)
    states, costs = near_set(line, rng, int(rng.integers(1, 300)))
    candidates = some_of(rng, len(states))
    z_to = line.sample(rng)

    def after(ids):
        return np.full(len(ids), "line", dtype=object)

    for bar in (math.inf, float(rng.uniform(2.0, 10.0))):
        fast = line.choose_parent(z_to, states, costs, candidates, after, bar)
        slow = Primitive.choose_parent(line, z_to, states, costs, candidates, after, bar)
        total = [costs[i] + line.connect(states[i], z_to).cost
                 if free(line, states[i], z_to) else math.inf for i in candidates]
        best = int(np.argmin(total))  # (argmin: ties in position order, as the sort)
        if total[best] < bar - EPS:
            assert fast is not None and fast[0] == best
        else:
            assert fast is None
        assert (fast is None) == (slow is None)
        if fast is not None:
            assert fast[0] == slow[0] and fast[1].cost == slow[1].cost
            np.testing.assert_array_equal(fast[1].start, states[candidates[best]])
            np.testing.assert_array_equal(fast[1].end, z_to)


@pytest.mark.parametrize("seed", range(20))
def test_default_choose_parent_finds_the_cheapest_under_loose_cost_bounds(line, seed):
    """With bounds below the exact costs, the default goes round after round (each
    valid candidate raising the bar) and still ends at the cheapest valid one."""
    class LooseLine(StraightLine):
        exact_cost_bound = False

        def connect_costs(self, starts, ends, budgets=None):
            return 0.5 * self.cost_many(starts, ends)

    loose = LooseLine(line.space, line.max_distance)
    rng = np.random.default_rng(seed)
    states, costs = near_set(line, rng, int(rng.integers(1, 300)))
    candidates = some_of(rng, len(states))
    z_to = line.sample(rng)
    found = Primitive.choose_parent(loose, z_to, states, costs, candidates,
                                    lambda ids: np.full(len(ids), "line", dtype=object), math.inf)
    total = [costs[i] + line.connect(states[i], z_to).cost
             if free(line, states[i], z_to) else math.inf for i in candidates]
    if math.isfinite(min(total)):
        assert found is not None and total[found[0]] == min(total)
    else:
        assert found is None


@pytest.mark.parametrize("seed", range(40))
def test_rewiring_matches_the_default_and_a_brute_force_scan(line, seed):
    rng = np.random.default_rng(seed)
    states, costs = near_set(line, rng, int(rng.integers(1, 300)))
    candidates = some_of(rng, len(states))
    z_from, cost_from = line.sample(rng), float(rng.uniform(0.0, 3.0))
    fast, fast_edges = line.rewiring(z_from, cost_from, states, costs, candidates, "line")
    slow, slow_edges = Primitive.rewiring(line, z_from, cost_from, states, costs, candidates,
                                          "line")
    kept = [int(k) for k, e in zip(slow, slow_edges, strict=True) if e is not None]
    assert fast.tolist() == kept
    assert [e.cost for e in fast_edges] == [e.cost for e in slow_edges if e is not None]
    for k, edge in zip(fast.tolist(), fast_edges, strict=True):
        np.testing.assert_array_equal(edge.end, states[candidates[k]])
    scan = [k for k, i in enumerate(candidates)
            if cost_from + line.connect(z_from, states[i]).cost < costs[i] - EPS
            and free(line, z_from, states[i])]
    assert fast.tolist() == scan


def test_search_grows_the_same_tree_as_with_the_default_choose_parent_and_rewire(
        bench, monkeypatch):
    """The whole search on the reference problem, once with the compiled Near-set
    judgements and once with the per-candidate defaults: the same tree, node by node,
    and every tree invariant holds after its rewiring."""
    def grow():
        settings = SearchSettings(seed=4, time_limit=1e9, max_iterations=700,
                                  neighbours="k_nearest", goal_bias=bench.GOAL_BIAS,
                                  rewire_factor=bench.REWIRE_FACTOR, max_neighbours=10**9,
                                  neighbour_range=bench.RANGE_SHARE * bench.max_extent())
        return PSearch(bench.reference_problem(), settings).solve()

    fast = grow()
    line_class = type(bench.reference_problem().primitives[0])
    monkeypatch.setattr(line_class, "choose_parent", Primitive.choose_parent)
    monkeypatch.setattr(line_class, "rewiring", Primitive.rewiring)
    slow = grow()
    n = len(fast.tree)
    assert fast.found and n == len(slow.tree)
    np.testing.assert_array_equal(fast.tree.parent[:n], slow.tree.parent[:n])
    np.testing.assert_array_equal(fast.tree.cost[:n], slow.tree.cost[:n])
    fast.tree.check_invariants()


@pytest.mark.parametrize("seed", range(10))
def test_valid_and_first_valid_steer_match_the_defaults(line, seed):
    """The compiled swept-disc check of a line against the geometry-based default."""
    rng = np.random.default_rng(seed)
    starts, ends = near_set(line, rng, 50)[0], near_set(line, rng, 50)[0]
    for a, b in zip(starts, ends, strict=True):
        edge = line.connect(a, b)
        assert line.valid(edge, "line") == Primitive.valid(line, edge, "line") == free(line, a, b)
        fast = line.first_valid_steer(a, b, None)
        slow = Primitive.first_valid_steer(line, a, b, None)
        assert (fast is None) == (slow is None)
        if fast is not None:
            np.testing.assert_array_equal(fast.end, slow.end)
            assert fast.cost == slow.cost


def test_choose_parent_passes_a_blocked_cheapest_line_for_the_next_free_one(line):
    """Three candidates for a point beside the first box: the cheapest crosses the box,
    the next is free, the last is cheap by length but its cost-to-come alone is over the
    bar."""
    z_to = np.array([2.4, 1.0, 0.0, 0.0, 0.0])
    states = np.array([[1.1, 1.0, 0.0, 0.0, 0.0],    # through the box (1.5-2.0 in x)
                       [2.4, 2.0, 0.0, 0.0, 0.0],    # above, in the free corridor
                       [2.4, 1.1, 0.0, 0.0, 0.0]])   # close, but dear to reach
    costs = np.array([0.0, 0.5, 9.0])
    assert not free(line, states[0], z_to) and free(line, states[1], z_to)
    found = line.choose_parent(z_to, states, costs, np.arange(3), None, 5.0)
    assert found is not None and found[0] == 1
    assert found[1].cost == line.connect(states[1], z_to).cost
    assert line.choose_parent(z_to, states, costs, np.arange(3), None, 1.5) is None
