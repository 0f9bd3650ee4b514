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
        z = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi), 0.0, node]
        if node % 7 == 6:  # exact duplicates make ties at the k-th nearest
            z = np.r_[index.members()[1][node // 2] / angled_space.weights, 0.0, node]
        index.add(node, angled_space.weighted(z), z)  # (the state's last entry: its id)
        if node % 250 != 249:
            continue
        ids, coords = index.members()
        for _ in range(5):
            q = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi), 0.0, 0.0]
            w = angled_space.weighted(q)
            d = angled_space.weighted_distance(coords, w)
            r = rng.uniform(0.05, 1.0)
            got, dist = index.within(w, r)
            assert np.all(np.diff(got) > 0)
            np.testing.assert_array_equal(dist, d[got])  # the space's own metric
            assert set(ids[d <= r]) <= set(got)
            assert np.all(d[got] <= r * (1 + 1e-6) + 1e-6)
            k = int(rng.integers(1, 60))
            got, dist = index.nearest(w, k, r)
            assert np.all(np.diff(got) > 0)
            np.testing.assert_array_equal(dist, d[got])
            order = np.argsort(d, kind="stable")[:k]
            assert set(order[d[order] <= r]) <= set(got)
            odd = ids % 2 == 1  # a filter (of the members' states): only odd ids

            def admit(states: np.ndarray) -> np.ndarray:
                return states[:, -1] % 2 == 1

            got, _ = index.within(w, r, admit=admit)
            assert np.all(np.diff(got) > 0) and np.all(got % 2 == 1)
            assert set(ids[odd & (d <= r)]) <= set(got)
            got, _ = index.nearest(w, k, admit=admit)
            assert np.all(np.diff(got) > 0) and np.all(got % 2 == 1)
            order = np.flatnonzero(odd)[np.argsort(d[odd], kind="stable")[:k]]
            assert set(order) <= set(got)


def test_far_queries_wrap_around_and_small_sets_are_found_whole(angled_space, monkeypatch):
    """A query beyond the grid's edges, or across the angle's wrap, still finds its
    nearest; a filter that admits fewer than k members gets all of them."""
    monkeypatch.setattr(neighbour_index, "MIN_INDEXED", 1)
    rng = np.random.default_rng(5)
    index = NeighbourIndex(3, angled_space.periods, angled_space.weighted_distance)
    for node in range(600):
        z = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi), 0.0, node]
        index.add(node, angled_space.weighted(z), z)  # (the state's last entry: its id)
    ids, coords = index.members()
    for q in ([5.0, -7.0, 3.1], [0.0, 0.0, -3.14159], [0.3, 0.2, 9.0], [-9.0, 9.0, 0.0]):
        w = angled_space.weighted(np.r_[q, 0.0, 0.0])
        d = angled_space.weighted_distance(coords, w)
        got, _ = index.nearest(w, 1)
        assert ids[np.argmin(d)] in got
        got, _ = index.nearest(w, 50, admit=lambda states: states[:, -1] < 20)
        np.testing.assert_array_equal(got, np.arange(20))


def test_a_query_on_a_member_leaves_the_next_query_a_ball_that_can_widen(angled_space,
                                                                         monkeypatch):
    """A Nearest query exactly on a member has a k-th distance of 0; the next query's
    first ball, guessed from it, must still widen (a ball of radius 0 never did)."""
    monkeypatch.setattr(neighbour_index, "MIN_INDEXED", 1)
    rng = np.random.default_rng(7)
    index = NeighbourIndex(3, angled_space.periods, angled_space.weighted_distance)
    for node in range(500):
        z = np.r_[rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi), 0.0, node]
        index.add(node, angled_space.weighted(z), z)
    ids, coords = index.members()
    got, dist = index.nearest(coords[42], 1)
    assert 42 in got and dist.min() == 0.0
    w = angled_space.weighted(np.r_[0.5, -0.5, 1.0, 0.0, 0.0])
    got, _ = index.nearest(w, 1)
    assert ids[np.argmin(angled_space.weighted_distance(coords, w))] in got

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


def test_indexed_scenario_search_grows_the_same_tree_as_brute_force(monkeypatch):
    """Locomotion and manipulation filter their candidates (by tau): the index answers
    through the filter, and the tree is the same as the brute-force scan's."""
    from scenarios.problem import plan_scenario
    from scenarios.schema import load_scenario

    scenario = load_scenario("mm_table_grasp")
    trees = []
    for threshold in (10**9, 32):
        monkeypatch.setattr(neighbour_index, "MIN_INDEXED", threshold)
        trees.append(plan_scenario(scenario, seed=1, max_iterations=400, time_limit=1e9)[1].tree)
    brute, indexed = trees
    assert len(brute) == len(indexed) > 300
    n = len(brute)
    np.testing.assert_array_equal(brute.states[:n], indexed.states[:n])
    np.testing.assert_array_equal(brute.parent[:n], indexed.parent[:n])
    np.testing.assert_array_equal(brute.cost[:n], indexed.cost[:n])
