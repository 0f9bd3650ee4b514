"""Goal regions: the compiled pose-goal test against its formulas on arrays."""

import numpy as np
import pytest

from planner.goal import BallGoal, PoseGoal
from planner.planar import wrap_angles


def _reference(goal: PoseGoal, s: np.ndarray) -> np.ndarray:
    ok = np.hypot(s[:, 0] - goal.x, s[:, 1] - goal.y) <= goal.tolerance
    ok &= np.abs(s[:, 3]) <= goal.stop_speed
    ok &= np.abs(s[:, 4] - goal.tau) <= 1e-9
    if goal.theta is not None:
        ok &= np.abs(wrap_angles(s[:, 2] - goal.theta)) <= goal.theta_tolerance
    return ok


@pytest.mark.parametrize("theta", [None, 0.3, 3.1])
def test_a_pose_goal_is_its_formulas_bit_for_bit(theta):
    goal = PoseGoal(3.0, 1.0, 1.0, 0.05, theta=theta)
    rng = np.random.default_rng(0)
    n = 4000
    s = np.column_stack([goal.x + rng.uniform(-0.06, 0.06, n),
                         goal.y + rng.uniform(-0.06, 0.06, n),
                         (theta or 0.0) + rng.uniform(-0.5, 0.5, n)
                         + rng.choice([0.0, -2 * np.pi, 2 * np.pi], n),  # round the circle
                         rng.choice([0.0, 1e-6, 2e-6, -1e-6, 0.3], n),
                         rng.choice([0.0, 1.0, 1.0 + 1e-9, 1.0 - 2e-9], n)])
    s[::50] = [goal.x + goal.tolerance, goal.y, theta or 0.0, 0.0, 1.0]  # on the border: in
    s[1::50, 2] = np.nan
    want = _reference(goal, s)
    assert want.sum() > 100 and (~want).sum() > 100
    np.testing.assert_array_equal(goal.satisfied(s), want)
    assert goal.satisfied(s[7]).shape == (1,)  # a single state, as the search asks
    assert [goal.reached(z) for z in s[:400]] == want[:400].tolist()


def test_a_goal_reached_by_one_state_is_its_satisfied_mask():
    goal = BallGoal(np.array([1.0, 2.0, 0.0, 0.0]), 0.5)
    s = np.zeros((3, 5))
    s[0, :2] = [1.2, 2.1]
    s[2, :2] = [1.0, 2.5]  # on the border: in
    assert [goal.reached(z) for z in s] == goal.satisfied(s).tolist() == [True, False, True]
