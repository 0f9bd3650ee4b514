"""Image-space metric: weighted Euclidean distance, angles the shorter way round."""

import math

import numpy as np
import pytest

from planner.collision import DiscWorld
from planner.image_space import ImageSpace, dims_index


def test_weighted_distance_wraps_angles_the_shorter_way():
    world = DiscWorld((-5.0, 5.0, -5.0, 5.0), np.zeros((0, 4)), 0.1)
    space = ImageSpace("x y theta v", (0, 1, 2, 3), np.array([(-5, 5), (-5, 5), (-3.2, 3.2),
                                                              (0, 1)]), world,
                       weights=np.array([1.0, 1.0, 0.4, 2.0]))
    rng = np.random.default_rng(2)
    coords = rng.uniform(-6.0, 6.0, (50, 4))
    coord = rng.uniform(-6.0, 6.0, 4)
    got = space.weighted_distance(coords, coord)
    period = 2 * math.pi * 0.4
    for row, d in zip(coords, got, strict=True):
        diff = row - coord
        turn = math.remainder(diff[2], period)  # the shorter way round
        expected = math.sqrt(diff[0] ** 2 + diff[1] ** 2 + turn ** 2 + diff[3] ** 2)
        assert d == pytest.approx(expected, rel=1e-12, abs=1e-12)
    # a full turn apart is no distance at all
    z = np.array([1.0, 2.0, 0.3, 0.5, 0.0])
    w = space.weighted(z)
    assert space.weighted_distance((w + np.array([0.0, 0.0, period, 0.0]))[None], w)[0] < 1e-12



@pytest.mark.parametrize("dims", [(0, 1, 2, 3), (0, 1, 4)])
@pytest.mark.parametrize("weighted", [True, False])
def test_weighted_rows_are_each_states_weighted_coordinates(dims, weighted):
    """Row by row or at once, with weights or (plain dims as they are) none."""
    world = DiscWorld((-5.0, 5.0, -5.0, 5.0), np.zeros((0, 4)), 0.1)
    bounds = np.array([(-5, 5), (-2.5, 4), (-3.2, 3.2), (0, 1), (0, 1)])[list(dims)]
    weights = np.linspace(0.3, 2.0, len(dims)) if weighted else None
    space = ImageSpace("space", dims, bounds, world, weights=weights)
    states = np.random.default_rng(3).uniform(-6.0, 6.0, (40, 5))
    np.testing.assert_array_equal(space.weighted_rows(states),
                                  np.array([space.weighted(z) for z in states]))
    np.testing.assert_array_equal(space.weighted_rows(states),
                                  states[:, list(dims)] * space.weights)
    assert space.weighted_rows(states[:0]).shape == (0, len(dims))


def test_dims_index_picks_the_same_values_as_the_dims_listed():
    """A slice where the dimensions run on one by one, an array of them elsewhere."""
    z = np.arange(5.0) * 1.5
    for dims in ((0, 1, 2, 3), (2, 3), (0, 1, 3), (4,), (3, 1)):
        index = dims_index(dims)
        runs_on = list(dims) == list(range(dims[0], dims[0] + len(dims)))
        assert isinstance(index, slice) == runs_on
        np.testing.assert_array_equal(z[index], z[list(dims)])


@pytest.mark.parametrize("dims", [(0, 1, 2, 3), (0, 1, 4)])
def test_uniform_samples_are_numpys_uniform_draws_bit_for_bit(dims):
    world = DiscWorld((-5.0, 5.0, -5.0, 5.0), np.zeros((0, 4)), 0.1)
    bounds = np.array([(-5, 5), (-2.5, 4), (-3.2, 3.2), (0, 1), (0, 1)])[list(dims)]
    space = ImageSpace("space", dims, bounds, world)
    ours, numpys = np.random.default_rng(4), np.random.default_rng(4)
    for _ in range(2000):
        z = space.sample_uniform(ours, np.full(5, np.nan))
        assert np.array_equal(z[list(dims)], numpys.uniform(bounds[:, 0], bounds[:, 1]))
    assert ours.bit_generator.state == numpys.bit_generator.state
