"""The neighbour index answers Nearest and Near exactly as a brute-force scan would."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import planner.neighbour_index as neighbour_index
from planner.image_space import ImageSpace
from planner.neighbour_grid import cells_per_axis, collect
from planner.neighbour_index import NeighbourIndex, _scan_admitted
from planner.psearch import PSearch, SearchSettings

#: per weighted coordinate: x, y plain; an angle (weight 0.4); a plain speed
PERIODS = np.array([0.0, 0.0, 2 * math.pi * 0.4, 0.0])


def plain_distances(coords: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The image space's metric in plain numpy: angles the shorter way round, the
    squares of the even and the odd coordinates summed apart."""
    diff = coords - q
    wraps = PERIODS > 0
    diff[:, wraps] = (diff[:, wraps] + PERIODS[wraps] / 2) % PERIODS[wraps] - PERIODS[wraps] / 2
    return np.sqrt((diff[:, ::2] ** 2).sum(axis=1) + (diff[:, 1::2] ** 2).sum(axis=1))


def grown(rng: np.random.Generator, n: int, lattice: bool) -> NeighbourIndex:
    """n members in [-1, 1]^2 x angles x [0, 1]; on a coarse lattice (many equal
    distances: ties) or not. Member i has id 3 i + 7 and state [coords, i]."""
    index = NeighbourIndex(4, PERIODS, capacity=4)
    for i in range(n):
        c = rng.uniform([-1, -1, -PERIODS[2] / 2, 0], [1, 1, PERIODS[2] / 2, 1])
        if lattice:
            c = np.round(c * 4) / 4
        index.add(3 * i + 7, c, np.r_[c, i])
    return index


@given(st.integers(0, 2**32 - 1), st.integers(0, 700), st.sampled_from([1, 50, 10**9]),
       st.booleans(), st.integers(1, 800), st.sampled_from([0.0, 0.1, 0.4, math.inf]),
       st.sampled_from([None, 0, 2, 5]), st.sampled_from([None, 1, 7, 100]))
@settings(max_examples=60, deadline=None)
def test_queries_equal_a_brute_force_scan(seed, n, min_indexed, lattice, k, radius, every,
                                          at_most):
    """Over random trees, on and off the grid (MIN_INDEXED 1, 50 or never), with ties,
    k beyond the members, a range cut or none, and a filter (ids of every `every`-th
    member; 0: none admitted): Nearest holds the k nearest within the range, ties at
    the k-th taken in insertion order, in insertion order; closest the first nearest;
    Near (within) every member within the radius (or the `at_most` nearest of them)."""
    rng = np.random.default_rng(seed)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(neighbour_index, "MIN_INDEXED", min_indexed)
        index = grown(rng, n, lattice)
    ids, coords = index.members()
    positions = np.arange(n)
    keep = np.ones(n, dtype=bool) if every is None else \
        (positions % every == 0 if every else np.zeros(n, dtype=bool))
    admit = None if every is None else (lambda states: states[:, -1] % max(every, 1) == 0
                                        if every else np.zeros(len(states), dtype=bool))
    for _ in range(4):
        q = coords[rng.integers(n)] if n and rng.random() < 0.3 \
            else rng.uniform([-1.3, -1.3, -2, -0.2], [1.3, 1.3, 2, 1.2])
        d = plain_distances(coords, q)
        by_distance = np.flatnonzero(keep)[np.argsort(d[keep], kind="stable")]
        order = by_distance[:k]
        np.testing.assert_array_equal(index.nearest(q, k, radius, admit),
                                      ids[np.sort(order[d[order] <= radius])])
        closest = index.closest(q, admit)
        assert closest == (ids[by_distance[0]] if by_distance.size else None)
        within = by_distance[d[by_distance] <= radius][:at_most]
        np.testing.assert_array_equal(index.within(q, radius, admit, at_most),
                                      ids[np.sort(within)])


@given(st.integers(0, 2**32 - 1), st.lists(st.integers(0, 300), max_size=5),
       st.sampled_from([1, 50, 10**9]))
@settings(max_examples=30, deadline=None)
def test_members_added_at_once_are_found_as_if_added_one_by_one(seed, batches, min_indexed):
    """`extend` (batches of members, some empty, across the grid's threshold and
    beyond the capacity) stores the members `add` would, in the same order, and
    queries answer the same."""
    rng = np.random.default_rng(seed)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(neighbour_index, "MIN_INDEXED", min_indexed)
        one_by_one = grown(rng, sum(batches), lattice=bool(seed % 2))
        ids, coords = one_by_one.members()
        at_once, start = NeighbourIndex(4, PERIODS, capacity=4), 0
        for size in batches:
            part = slice(start, start + size)
            at_once.extend(ids[part], coords[part], one_by_one.states[part])
            start += size
    got_ids, got_coords = at_once.members()
    np.testing.assert_array_equal(got_ids, ids)
    np.testing.assert_array_equal(got_coords, coords)
    np.testing.assert_array_equal(at_once.states[:at_once.n],
                                  one_by_one.states[:one_by_one.n])

    def admit(states: np.ndarray) -> np.ndarray:
        return states[:, -1] % 3 == 0

    for _ in range(4):
        q = rng.uniform([-1.3, -1.3, -2, -0.2], [1.3, 1.3, 2, 1.2])
        assert at_once.closest(q, admit) == one_by_one.closest(q, admit)
        np.testing.assert_array_equal(at_once.nearest(q, 9), one_by_one.nearest(q, 9))
        np.testing.assert_array_equal(at_once.within(q, 0.4, admit),
                                      one_by_one.within(q, 0.4, admit))


def plain_cells_per_axis(extent: np.ndarray, target: float) -> np.ndarray:
    """The grid's cells per axis in plain numpy: the width bisected, fewer cells the
    wider, until about `target` cells of one width cover the extents."""
    lo, hi = 1e-12, float(extent.max())
    for _ in range(60):
        mid = np.sqrt(lo * hi)
        if np.prod(np.maximum(1.0, np.floor(extent / mid))) > target:
            lo = mid
        else:
            hi = mid
    return np.maximum(1, np.floor(extent / hi)).astype(np.int64)


@given(st.lists(st.floats(1e-12, 1e3), min_size=1, max_size=5), st.floats(1.0, 1e5))
@settings(max_examples=200, deadline=None)
def test_the_grids_cells_per_axis_are_the_plain_bisections(extent, target):
    extent = np.array(extent)
    np.testing.assert_array_equal(cells_per_axis(extent, target),
                                  plain_cells_per_axis(extent, target))


def test_an_empty_index_answers_nothing():
    index = NeighbourIndex(4, PERIODS)
    for got in (index.nearest(np.zeros(4), 3), index.within(np.zeros(4), 1.0)):
        assert got.size == 0 and got.dtype == np.int64
    assert index.closest(np.zeros(4)) is None


def test_far_queries_wrap_around_and_the_grid_grows_with_the_tree(monkeypatch):
    """Queries beyond the grid's edges or across the angle's wrap, and members added
    after the grid was built (the tail, then a rebuild), are found as by a scan."""
    monkeypatch.setattr(neighbour_index, "MIN_INDEXED", 64)
    rng = np.random.default_rng(5)
    index = grown(rng, 64, lattice=False)
    for n in range(64, 1500):
        c = rng.uniform([-1, -1, -PERIODS[2] / 2, 0], [1, 1, PERIODS[2] / 2, 1]) * 1.2
        index.add(3 * n + 7, c, np.r_[c, n])
        if n % 97:
            continue
        ids, coords = index.members()
        for q in ([5.0, -7.0, 1.25, 0.5], [0.0, 0.0, -1.2566, 0.0], [0.3, 0.2, 3.6, 9.0],
                  [-9.0, 9.0, 0.0, -3.0]):
            q = np.array(q)
            d = plain_distances(coords, q)
            for k in (1, 9, 200):
                want = np.sort(np.argsort(d, kind="stable")[:k])
                np.testing.assert_array_equal(index.nearest(q, k), ids[want])
            assert index.closest(q) == ids[np.argmin(d)]


def test_the_planner_metric_is_the_plain_formula(open_world):
    """The image space's distances (what the index's kernel measures with) are the
    plain formula's, to the last bit."""
    space = ImageSpace("x y theta v", (0, 1, 2, 3), np.array([[-2, 2], [-2, 2],
                                                              [-np.pi, np.pi], [0, 1]]),
                       open_world, weights=np.array([1.0, 1.0, 0.4, 1.0]))
    rng = np.random.default_rng(1)
    coords, q = rng.uniform(-3, 3, (200, 4)), rng.uniform(-3, 3, 4)
    np.testing.assert_array_equal(space.weighted_distance(coords, q),
                                  plain_distances(coords, q))
    # angles many turns apart, at half a turn, on the wrap and off the numbers
    period = PERIODS[2]
    angles = np.r_[rng.uniform(-40, 40, 50), q[2] + period * np.array([-1, -0.5, 0, 0.5, 1]),
                   q[2] - period / 2 + np.array([-1e-17, 0.0, 1e-17]), -0.0, np.inf, np.nan]
    far = np.repeat(coords[:1], angles.size, axis=0)
    far[:, 2] = angles
    with np.errstate(invalid="ignore"):  # (an infinite angle has no remainder)
        for coords in (far[:54], far):
            np.testing.assert_array_equal(space.weighted_distance(coords, q),
                                          plain_distances(coords, q))


def test_a_query_on_a_member_leaves_the_next_query_a_ball_that_can_widen(monkeypatch):
    """A Nearest query exactly on a member has a k-th distance of 0; the next query's
    first ball, guessed from it, must still widen (a ball of radius 0 never did)."""
    monkeypatch.setattr(neighbour_index, "MIN_INDEXED", 1)
    index = grown(np.random.default_rng(7), 500, lattice=False)
    ids, coords = index.members()
    assert index.closest(coords[42]) == ids[42]
    q = np.array([0.5, -0.5, 0.4, 0.3])
    assert index.closest(q) == ids[np.argmin(plain_distances(coords, q))]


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
        trees.append(plan_scenario(scenario, seed=1, max_iterations=800, time_limit=1e9)[1].tree)
    brute, indexed = trees
    assert len(brute) == len(indexed) > 300
    n = len(brute)
    np.testing.assert_array_equal(brute.states[:n], indexed.states[:n])
    np.testing.assert_array_equal(brute.parent[:n], indexed.parent[:n])
    np.testing.assert_array_equal(brute.cost[:n], indexed.cost[:n])


def test_balls_cut_to_their_chords_miss_no_member():
    """On a fine grid (6000 members), balls of every size, around the angle's wrap,
    on cell borders and beyond the grid's edges (where its edge cells reach), hold the
    members a scan finds: a run of cells is skipped or cut only where it lies beyond."""
    rng = np.random.default_rng(11)
    index = grown(rng, 6000, lattice=False)
    ids, coords = index.members()
    half = PERIODS[2] / 2
    grid = index._grid
    border = grid.lo + 3 * grid.width  # (a cell border on every axis)
    for q in [*coords[rng.integers(0, 6000, 20)], [0.0, 0.0, half, 0.5], [0.1, -0.2, -half, 0.0],
              border, [1.4, -1.3, half - 1e-13, 1.2], [-3.0, 0.5, 2.0, -1.0]]:
        q = np.array(q, dtype=float)
        d = plain_distances(coords, q)
        for k, radius in ((1, np.inf), (40, np.inf), (600, 0.7), (5000, 0.3)):
            want = np.sort(np.argsort(d, kind="stable")[:k])
            want = want[d[want] <= radius]
            np.testing.assert_array_equal(index.nearest(q, k, radius), ids[want])
        for radius in (0.05, 0.25, 1.0):
            np.testing.assert_array_equal(index.within(q, radius), ids[d <= radius])


@given(st.integers(0, 2**32 - 1), st.integers(1, 300), st.floats(0.0, 1.0),
       st.sampled_from([0.3, math.inf]))
@settings(max_examples=60, deadline=None)
def test_the_admitted_alone_are_the_candidates_a_filtered_scan_collects(seed, n, share,
                                                                        radius):
    """With no grid, a filter's members measured alone (gathered first) are the
    candidates, positions and squares, that a scan of every member keeps."""
    rng = np.random.default_rng(seed)
    coords = np.ascontiguousarray(rng.uniform(-1, 1, (4, n)) * [[1], [1], [3], [1]])
    keep, q = rng.random(n) < share, rng.uniform(-1, 1, 4)
    work, pos = np.empty((8, n)), np.empty(n, dtype=np.int64)
    found = collect(coords, 0, n, pos, False, q, radius, keep, PERIODS, work, pos, 0, 0)[0]
    want_pos, want_squares = pos[:found].copy(), work[3, :found].copy()
    work, pos = np.full((8, n), np.nan), np.full(n, -1)
    assert _scan_admitted(q, radius, keep, coords, n, PERIODS, work, pos) == found
    np.testing.assert_array_equal(pos[:found], want_pos)
    np.testing.assert_array_equal(work[3, :found], want_squares)
