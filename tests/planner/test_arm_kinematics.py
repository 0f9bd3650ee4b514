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
