"""The neighbour index narrows Nearest and Near without changing their answers."""

import numpy as np
import pytest

import planner.neighbour_index as neighbour_index
from planner.image_space import ImageSpace
from planner.neighbour_index import NeighbourIndex
from planner.psearch import PSearch, SearchSettings


@pytest.fixture
def angled_space(open_world) -> ImageSpace:
    return ImageSpace("xyt", (0, 1, 2), np.array([[-2, 2], [-2, 2], [-np.pi, np.pi]]),
                      open_world, weights=np.array([1.0, 1.0, 0.4]))


def test_within_holds_every_member_in_the_ball_in_insertion_order(angled_space, monkeypatch):
    monkeypatch.setattr(neighbour_index, "MIN_INDEXED", 1)
    rng = np.random.default_rng(3)
    index = NeighbourIndex(3, angled_space.periods, angled_space.weighted_distance)
    for node in range(3000):
        z = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi), 0.0, 0.0]
        if node % 7 == 6:  # exact duplicates make ties at the k-th nearest
            z = np.r_[index.members()[1][node // 2] / angled_space.weights, 0.0, 0.0]
        index.add(node, angled_space.weighted(z))
        if node % 250 != 249:
            continue
        ids, coords = index.members()
        for _ in range(5):
            q = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi), 0.0, 0.0]
            d = angled_space.distance(coords, q)
            w = angled_space.weighted(q)
            r = rng.uniform(0.05, 1.0)
            got, _ = index.within(w, r)
            assert np.all(np.diff(got) > 0)
            assert set(ids[d <= r]) <= set(got)
            assert np.all(d[got] <= r * (1 + 1e-6) + 1e-6)
            k = int(rng.integers(1, 60))
            got, _ = index.nearest(w, k, r)
            assert np.all(np.diff(got) > 0)
            order = np.argsort(d, kind="stable")[:k]
            assert set(order[d[order] <= r]) <= set(got)


def test_indexed_search_grows_the_same_tree_as_brute_force(monkeypatch):
    """The reference RRT* problem, k-nearest Near with a range, as benchmarked against
    OMPL: with the index answering from 64 members on, every node, parent and cost
    equals the brute-force run's."""
    from test_benchmark_problem import load_benchmark

    bench = load_benchmark()
    settings = SearchSettings(seed=2, time_limit=1e9, max_iterations=1500,
                              neighbours="k_nearest", goal_bias=bench.GOAL_BIAS,
                              rewire_factor=bench.REWIRE_FACTOR, max_neighbours=10**9,
                              neighbour_range=0.05 * bench.max_extent())
    trees = []
    for threshold in (10**9, 64):
        monkeypatch.setattr(neighbour_index, "MIN_INDEXED", threshold)
        trees.append(PSearch(bench.reference_problem(), settings).solve().tree)
    brute, indexed = trees
    assert len(brute) == len(indexed) > 500
    n = len(brute)
    np.testing.assert_array_equal(brute.states[:n], indexed.states[:n])
    np.testing.assert_array_equal(brute.parent[:n], indexed.parent[:n])
    np.testing.assert_array_equal(brute.cost[:n], indexed.cost[:n])
