"""The compiled arm model against plain numpy: forward kinematics (frames, centres of
mass, grip) on a random arm, and the reach grid's look-ups on random grids and points
(inside, outside, on cell edges, NaN)."""

import copy

import numpy as np
import pytest
from tests_support import (
    reference_centres_of_mass_and_grip,
    reference_frames,
    reference_grid_joints,
    rodrigues,
)

from planner.primitives.serial_arm import SerialArm, chain_points
from sim.robots.humanoid import humanoid_arms


def rigid(rng: np.random.Generator) -> np.ndarray:
    t = np.eye(4)
    axis = rng.normal(size=3)
    t[:3, :3] = rodrigues(axis / np.linalg.norm(axis), rng.uniform(-np.pi, np.pi))
    t[:3, 3] = rng.uniform(-0.3, 0.3, 3)
    return t


@pytest.fixture(scope="module")
def random_arm() -> SerialArm:
    rng = np.random.default_rng(7)
    n = 6
    axes = rng.normal(size=(n, 3))
    return SerialArm(mount=rigid(rng), origins=np.array([rigid(rng) for _ in range(n)]),
                     axes=axes / np.linalg.norm(axes, axis=1, keepdims=True),
                     limits=np.tile([-2.5, 2.5], (n, 1)), masses=rng.uniform(0.1, 1.0, n),
                     coms=rng.uniform(-0.1, 0.1, (n, 3)), hand=rng.uniform(-0.1, 0.1, 3),
                     hand_mass=0.3, hand_com=rng.uniform(-0.05, 0.05, 3), rest=np.zeros(n))


def test_kinematics_match_the_plain_chain(random_arm):
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (40, random_arm.dof))
    assert np.abs(random_arm.frames(q) - reference_frames(random_arm, q)).max() < 1e-12
    pts, masses, grip = random_arm.centres_of_mass_and_grip(q)
    ref_pts, ref_masses, ref_grip = reference_centres_of_mass_and_grip(random_arm, q)
    assert pts.shape == (40, random_arm.dof + 1, 3)
    assert np.abs(pts - ref_pts).max() < 1e-12 and np.abs(grip - ref_grip).max() < 1e-12
    assert np.array_equal(masses, ref_masses)
    assert np.abs(random_arm.forward(q[3]) - ref_grip[3]).max() < 1e-12  # one pose (n,)
    assert np.array_equal(random_arm.centres_of_mass(q)[0], pts)


def test_repeated_joints_get_the_points_of_their_own_pass(random_arm):
    """Rows equal to the one before reuse its points: the same bits as each row alone
    (and zeros of either sign, and NaNs, are not taken for repeats)."""
    q = np.random.default_rng(2).uniform(-np.pi, np.pi, (12, random_arm.dof))
    q[3:6] = q[2]
    q[8, 0], q[9, 0], q[10] = 0.0, -0.0, np.nan
    q[9, 1:] = q[8, 1:]
    q[11] = q[10]
    *kinematics, _ = random_arm.point_kinematics
    each = np.concatenate([chain_points(q[k:k + 1], *kinematics) for k in range(len(q))])
    np.testing.assert_array_equal(chain_points(q, *kinematics).view(np.int64),
                                  each.view(np.int64))


def test_grid_look_ups_match_plain_bilinear_interpolation():
    real = humanoid_arms(0.79).grids["left"]
    rng = np.random.default_rng(3)
    grid = copy.copy(real)  # the real grid's lines, random solutions and reach
    grid.ok = rng.random(real.ok.shape) < 0.9
    grid.q = rng.normal(size=real.q.shape)
    lo, hi = grid.xs[0] - 0.1, grid.xs[-1] + 0.1
    xy = np.column_stack([rng.uniform(lo, hi, 3000),
                          rng.uniform(grid.ys[0] - 0.1, grid.ys[-1] + 0.1, 3000)])
    xy[:50, 0] = grid.xs[rng.integers(0, grid.xs.size, 50)]  # on grid lines and the edges
    xy[50:100, 1] = grid.ys[rng.integers(0, grid.ys.size, 50)]
    xy[100:110] = np.nan
    joints, reach = reference_grid_joints(grid, xy)
    assert reach.sum() > 1000 and (~reach).sum() > 1000
    assert np.array_equal(grid.reachable(xy), reach)
    assert np.abs(grid.joints(xy) - joints).max() < 1e-12
    # with the object's height in a third column, as the manipulation passes targets
    assert np.array_equal(grid.reachable(np.column_stack([xy, np.full(len(xy), 0.79)])), reach)


def test_each_target_is_reached_by_the_arm_on_its_side():
    arms = humanoid_arms(0.79)
    rng = np.random.default_rng(5)
    targets = np.column_stack([rng.uniform(-0.3, 0.7, 2000), rng.uniform(-0.9, 0.9, 2000),
                               np.full(2000, 0.79)])
    left = targets[:, 1] >= 0
    expected = np.where(left, reference_grid_joints(arms.grids["left"], targets)[1],
                        reference_grid_joints(arms.grids["right"], targets)[1])
    assert expected.any() and not expected.all()
    assert np.array_equal(arms.reachable(targets), expected)
    assert np.array_equal(arms.reachable(targets[left]), expected[left])      # one side only
    assert np.array_equal(arms.reachable(targets[~left]), expected[~left])
    assert arms.reachable(targets[:0]).shape == (0,)
