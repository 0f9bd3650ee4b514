"""Tree invariants hold after any sequence of additions and rewires."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.tree import Tree


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 10**6), st.floats(0.01, 5.0), st.booleans()),
                min_size=1, max_size=60))
def test_costs_stay_consistent_after_rewiring(ops):
    tree = Tree(np.zeros(5), 1, capacity=4)
    for pick, cost, rewire in ops:
        if rewire and len(tree) > 2:
            node = 1 + pick % (len(tree) - 1)
            candidates = [j for j in range(len(tree)) if not tree.is_ancestor(node, j)]
            parent = candidates[pick % len(candidates)]
            tree.rewire(node, parent, None, cost)
        else:
            tree.add(np.full(5, float(len(tree))), pick % len(tree), 0, None, cost)
        tree.check_invariants()


def test_invariant_check_catches_a_broken_cost():
    tree = Tree(np.zeros(5), 1)
    tree.add(np.ones(5), 0, 0, None, 1.0)
    tree.cost[1] = 5.0
    with pytest.raises(AssertionError):
        tree.check_invariants()


def test_space_index_grows():
    tree = Tree(np.zeros(5), 2, capacity=2)
    for i in range(10):
        n = tree.add(np.full(5, i), 0, 0, None, 1.0)
        tree.index(1, n, np.array([float(i), 0.0]))
    ids, coords = tree.members(1)
    assert list(ids) == list(range(1, 11))
    assert coords[:, 0].tolist() == [float(i) for i in range(10)]
    assert tree.count(0) == 0


def test_nodes_indexed_at_once_are_indexed_as_one_by_one():
    tree = Tree(np.zeros(5), 2, capacity=2)
    for i in range(10):
        tree.add(np.full(5, i), 0, 0, None, 1.0)
    nodes = np.array([1, 4, 5, 9])
    coords = np.c_[nodes * 0.5, -nodes]
    tree.index_many(1, nodes, coords)
    tree.index_many(0, nodes[:0], coords[:0])
    ids, got = tree.members(1)
    assert ids.tolist() == nodes.tolist()
    np.testing.assert_array_equal(got, coords)
    np.testing.assert_array_equal(tree.neighbour_index(1).states[:4], tree.states[nodes])
    assert tree.neighbour_index(0) is None
