"""The planner's arm model: inverse and forward kinematics agree, limits are honoured."""

import numpy as np

from models.mobile_manipulator_params import MOBILE_MANIPULATOR
from sim.robots.mobile_manipulator import arm_model


def test_inverse_then_forward_lands_on_the_target():
    arm = arm_model()
    rng = np.random.default_rng(0)
    hits = 0
    for _ in range(500):
        target = np.r_[rng.uniform(-0.4, 0.4, 2), rng.uniform(0.0, 0.5)]
        q = arm.inverse(target)
        if q is None:
            continue
        hits += 1
        assert np.allclose(arm.forward(q), target, atol=1e-9)
        for value, (lo, hi) in zip(q, MOBILE_MANIPULATOR.arm.joint_limits, strict=True):
            assert lo <= value <= hi
    assert hits > 50


def test_out_of_reach_is_none():
    arm = arm_model()
    assert arm.inverse(np.array([1.0, 0.0, 0.3])) is None


def test_horizontal_reach_is_the_reachable_edge():
    arm = arm_model()
    r = arm.horizontal_reach(0.33)
    mx, my = arm.mount_xy
    assert arm.inverse(np.array([mx, my + r - 1e-4, 0.33])) is not None
    assert arm.inverse(np.array([mx, my + r + 1e-3, 0.33])) is None


def _numpy_inverse(arm, targets: np.ndarray, pitch: float) -> np.ndarray:
    """The plain numpy formula the compiled inverse replaced: the reference."""
    dx, dy = targets[:, 0] - arm.mount_xy[0], targets[:, 1] - arm.mount_xy[1]
    yaw = np.arctan2(dy, dx)
    r = np.hypot(dx, dy) - arm.hand * np.cos(pitch)
    z = targets[:, 2] - arm.shoulder_height - arm.hand * np.sin(pitch)
    l1, l2 = arm.upper_arm, arm.forearm
    c2 = (r * r + z * z - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    ok = np.abs(c2) <= 1.0
    q2 = -np.arccos(np.clip(c2, -1.0, 1.0))
    q1 = np.arctan2(z, r) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    q3 = (pitch - q1 - q2 + np.pi) % (2 * np.pi) - np.pi
    q = np.stack([yaw, q1, q2, q3], axis=1)
    lo, hi = np.array(arm.joint_limits).T
    ok &= np.all((q >= lo) & (q <= hi), axis=1)
    q[~ok] = np.nan
    return q


def test_compiled_inverse_matches_the_numpy_formula():
    arm = arm_model()
    rng = np.random.default_rng(1)
    for pitch in (0.0, 0.4, -0.7):
        targets = np.column_stack([rng.uniform(-0.6, 0.6, (4000, 2)), rng.uniform(-0.2, 0.7, 4000)])
        expected = _numpy_inverse(arm, targets, pitch)
        got = arm.inverse_many(targets, pitch)
        assert np.isnan(got).any(axis=1).sum() not in (0, len(targets))  # both verdicts seen
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
        assert np.array_equal(np.isnan(got), np.isnan(expected))
        assert np.array_equal(arm.reachable(targets, pitch), ~np.isnan(expected).any(axis=1))
    assert arm.reachable(targets[:0]).shape == (0,)
