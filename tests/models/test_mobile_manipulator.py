"""The MuJoCo robot must be the planner's robot: same kinematics, limits and wheels."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from models.mobile_manipulator import (
    ARM_JOINTS,
    BASE_BODY,
    FINGER_PADS,
    GRIP_SITE,
    WHEEL_ACTUATORS,
    add_mobile_manipulator,
    arm_ik_model,
    base_pose,
    build_mobile_manipulator,
    stow_qpos,
)
from models.mobile_manipulator_params import MOBILE_MANIPULATOR as P
from models.world import add_floor, build_world, new_world_spec
from planner.primitives.arm_kinematics import ArmModel
from scenarios.schema import Box, Goal, ObjectSpec, Scenario, Start, Workspace

ARM = ArmModel(P.arm.mount_xy, P.arm.shoulder_height, P.arm.upper_arm, P.arm.forearm,
               P.arm.hand, P.arm.joint_limits)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return build_mobile_manipulator().compile()


def _set_arm(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray) -> None:
    for joint, value in zip(ARM_JOINTS, q, strict=True):
        data.qpos[model.joint(joint).qposadr[0]] = value


def test_grip_site_matches_arm_model_forward(model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    lo = np.array([lim[0] for lim in P.arm.joint_limits])
    hi = np.array([lim[1] for lim in P.arm.joint_limits])
    for _ in range(200):
        q = rng.uniform(lo, hi)
        _set_arm(model, data, q)
        mujoco.mj_kinematics(model, data)
        grip = data.site(GRIP_SITE).xpos - data.body(BASE_BODY).xpos  # base at the origin
        assert np.linalg.norm(grip - ARM.forward(q)) < 1e-3, q


def test_ik_model_is_the_arm_of_the_simulated_robot_on_a_fixed_base(model) -> None:
    """The arm IK solves on this model in base-frame coordinates: its grip site (position
    and orientation) must be the simulated robot's, seen from the base, everywhere."""
    ik = arm_ik_model()
    assert [ik.joint(j).name for j in range(ik.njnt)] == list(ARM_JOINTS) and ik.nu == 0
    np.testing.assert_allclose(ik.jnt_range, [model.joint(j).range for j in ARM_JOINTS])
    full, fixed = mujoco.MjData(model), mujoco.MjData(ik)
    rng = np.random.default_rng(1)
    lo, hi = ik.jnt_range[:, 0], ik.jnt_range[:, 1]
    for _ in range(50):
        q = rng.uniform(lo, hi)
        _set_arm(model, full, q)
        _set_arm(ik, fixed, q)
        mujoco.mj_kinematics(model, full)
        mujoco.mj_kinematics(ik, fixed)
        base_rot = full.body(BASE_BODY).xmat.reshape(3, 3)
        in_base = base_rot.T @ (full.site(GRIP_SITE).xpos - full.body(BASE_BODY).xpos)
        np.testing.assert_allclose(fixed.site(GRIP_SITE).xpos, in_base, atol=1e-12)
        np.testing.assert_allclose(fixed.site(GRIP_SITE).xmat.reshape(3, 3),
                                   base_rot.T @ full.site(GRIP_SITE).xmat.reshape(3, 3),
                                   atol=1e-12)


def test_inverse_of_arm_model_puts_mujoco_grip_on_target_with_level_hand(
        model: mujoco.MjModel) -> None:
    data = mujoco.MjData(model)
    target = np.array([0.05, 0.25, 0.30])
    q = ARM.inverse(target, pitch=0.0)
    assert q is not None
    _set_arm(model, data, q)
    mujoco.mj_kinematics(model, data)
    assert np.linalg.norm(data.site(GRIP_SITE).xpos - target) < 1e-6
    # pitch 0: the hand's x axis (the approach direction) is horizontal
    assert abs(data.site(GRIP_SITE).xmat.reshape(3, 3)[2, 0]) < 1e-9


def test_joint_limits_and_actuators_come_from_params(model: mujoco.MjModel) -> None:
    for joint, limits in zip(ARM_JOINTS, P.arm.joint_limits, strict=True):
        np.testing.assert_allclose(model.joint(joint).range, limits)
        act = model.actuator(f"{joint}_servo")
        np.testing.assert_allclose(act.forcerange, [-P.arm.joint_torque, P.arm.joint_torque])
    for name in WHEEL_ACTUATORS:
        act = model.actuator(name)
        np.testing.assert_allclose(act.ctrlrange, [-P.base.wheel_max_speed, P.base.wheel_max_speed])
    for pad in FINGER_PADS:
        assert model.geom(pad).condim[0] == 6


def test_masses_are_plausible(model: mujoco.MjModel) -> None:
    total = model.body(BASE_BODY).subtreemass[0]
    arm = sum(P.arm.link_mass) + 2 * P.arm.finger_mass
    assert total == pytest.approx(P.base.mass + arm, abs=0.05)
    assert 3.5 < total < 5.0  # a Create 2 (3.6 kg) with a toy arm


def test_robot_stands_level_and_still_in_stow() -> None:
    spec = new_world_spec()
    add_floor(spec)
    add_mobile_manipulator(spec, spec.worldbody, pose=(0.3, -0.2, 0.0))
    model = spec.compile()
    data = mujoco.MjData(model)
    stow_qpos(model, data)
    for _ in range(1000):
        mujoco.mj_step(model, data)
    pose = base_pose(model, data)
    np.testing.assert_allclose(pose, [0.3, -0.2, 0.0], atol=1e-3)
    arm = [data.qpos[model.joint(j).qposadr[0]] for j in ARM_JOINTS]
    np.testing.assert_allclose(arm, P.arm.stow, atol=2e-3)
    assert data.body(BASE_BODY).xmat.reshape(3, 3)[2, 2] > 0.999


def test_world_builds_obstacles_object_and_start_pose() -> None:
    scenario = Scenario(
        name="w", robot="mobile_manipulator", workspace=Workspace((-1, 3), (-1, 1)),
        start=Start(0.5, 0.1, 0.7), goal=Goal(2.0, 0.0),
        object=ObjectSpec((1.2, 0.4, 0.33), (0.04, 0.05, 0.06), 0.05),
        obstacles=(Box((1.1, 0.3), (1.3, 0.5), 0.30), Box((2.0, -1.0), (2.2, -0.8), 0.5)))
    model = build_world(scenario).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(base_pose(model, data), [0.5, 0.1, 0.7], atol=1e-9)
    np.testing.assert_allclose(model.geom("obstacle_1").size, [0.1, 0.1, 0.25])
    np.testing.assert_allclose(data.body("object").xpos, [1.2, 0.4, 0.33])
    np.testing.assert_allclose(model.geom("object_box").size, [0.02, 0.025, 0.03])
    assert model.body("object").mass[0] == pytest.approx(0.05)
    for _ in range(500):  # the object rests on its table
        mujoco.mj_step(model, data)
    assert abs(data.body("object").xpos[2] - 0.33) < 2e-3
