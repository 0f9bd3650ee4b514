"""The mink arm controller: reaches, keeps up with a moving base, and gates the grasp."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from controllers.arm_ik import ArmIKController, ArmIKSettings
from models.mobile_manipulator import (
    GRIP_SITE,
    WHEEL_ACTUATORS,
    add_mobile_manipulator,
    base_pose,
    stow_qpos,
)
from models.mobile_manipulator_params import MOBILE_MANIPULATOR as P
from models.mobile_manipulator_params import wheel_speeds
from models.world import add_floor, build_world, new_world_spec
from planner.primitives.arm_kinematics import ArmModel
from scenarios.schema import Box, Goal, ObjectSpec, Scenario, Start, Workspace

DT = 0.01
ARM = ArmModel(P.arm.mount_xy, P.arm.shoulder_height, P.arm.upper_arm, P.arm.forearm,
               P.arm.hand, P.arm.joint_limits)


def _setup(model: mujoco.MjModel, settings: ArmIKSettings | None = None):
    data = mujoco.MjData(model)
    stow_qpos(model, data)
    mujoco.mj_forward(model, data)
    arm = ArmIKController(model, DT, settings=settings or ArmIKSettings())
    arm.reset(data)
    return data, arm


def _floor_model() -> mujoco.MjModel:
    spec = new_world_spec()
    add_floor(spec)
    add_mobile_manipulator(spec, spec.worldbody)
    return spec.compile()


def _step(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    for _ in range(round(DT / model.opt.timestep)):
        mujoco.mj_step(model, data)


def _grip_in_base(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    x, y, th = base_pose(model, data)
    d = data.site(GRIP_SITE).xpos - np.array([x, y, 0.0])
    c, s = np.cos(th), np.sin(th)
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])


def test_reaches_planner_reachable_targets_with_a_level_hand() -> None:
    model = _floor_model()
    rng = np.random.default_rng(1)
    reached = 0
    while reached < 4:
        yaw, r, z = rng.uniform(-2.0, 2.0), rng.uniform(0.15, 0.30), rng.uniform(0.15, 0.35)
        target = np.array([P.arm.mount_xy[0] + r * np.cos(yaw),
                           P.arm.mount_xy[1] + r * np.sin(yaw), z])
        if ARM.inverse(target, pitch=0.0) is None:  # the planner would not ask for it
            continue
        data, arm = _setup(model)
        for _ in range(300):
            arm.solve(data, target, pitch=0.0)
            arm.apply(data)
            _step(model, data)
        err = np.linalg.norm(_grip_in_base(model, data) - target)
        assert err < 0.004, (target, err)
        hand_x = data.site(GRIP_SITE).xmat.reshape(3, 3)[:, 0]
        assert abs(hand_x[2]) < 0.03  # gripper pitch ~0
        reached += 1


def test_respects_joint_speed_and_limits() -> None:
    model = _floor_model()
    data, arm = _setup(model)
    lo = np.array([lim[0] for lim in P.arm.joint_limits])
    hi = np.array([lim[1] for lim in P.arm.joint_limits])
    prev = arm.q_cmd.copy()
    for _ in range(150):
        arm.solve(data, np.array([-0.3, -0.2, 0.6]), pitch=0.0)  # far out of reach
        step = np.abs(arm.q_cmd - prev).max()
        assert step <= P.arm.max_joint_speed * DT * 1.01
        assert np.all(arm.q_cmd >= lo - 1e-9) and np.all(arm.q_cmd <= hi + 1e-9)
        prev = arm.q_cmd.copy()
        arm.apply(data)
        _step(model, data)
    assert arm.ik_failures == 0


def _track_point_while_driving(lookahead: float) -> float:
    """Max grip error to a world-fixed point while the base drives past it at 0.1 m/s."""
    model = _floor_model()
    data, arm = _setup(model, ArmIKSettings(lookahead=lookahead))
    point = np.array([0.4, 0.28, 0.25])
    left, right = wheel_speeds(0.10, 0.0)
    data.ctrl[model.actuator(WHEEL_ACTUATORS[0]).id] = left
    data.ctrl[model.actuator(WHEEL_ACTUATORS[1]).id] = right
    worst = 0.0
    while data.time < 7.0:
        x, y, th = base_pose(model, data)
        c, s = np.cos(th), np.sin(th)
        d = point - np.array([x, y, 0.0])
        target_b = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
        arm.solve(data, target_b, pitch=0.0)
        arm.apply(data)
        _step(model, data)
        if 2.5 < data.time < 5.5:  # the point is well within reach: x_base in 0.25..0.55
            worst = max(worst, float(np.linalg.norm(data.site(GRIP_SITE).xpos - point)))
    return worst


def test_base_velocity_feed_forward_keeps_the_hand_on_a_fixed_point() -> None:
    with_ff = _track_point_while_driving(lookahead=ArmIKSettings().lookahead)
    without = _track_point_while_driving(lookahead=0.0)
    assert with_ff < 0.003, with_ff
    assert with_ff < 0.5 * without, (with_ff, without)


def _grasp_scenario(object_y: float) -> Scenario:
    return Scenario(
        name="ik", robot="mobile_manipulator", workspace=Workspace((-1, 3), (-1, 1)),
        start=Start(0.0, 0.0, 0.0), goal=Goal(0.0, 0.0),
        object=ObjectSpec((0.02, object_y, 0.33), (0.04, 0.04, 0.06), 0.05),
        obstacles=(Box((-0.1, 0.28), (0.1, 0.60), 0.30),))


@pytest.mark.parametrize(("object_y", "reachable"), [(0.32, True), (0.50, False)])
def test_phases_follow_tau_and_closing_waits_for_the_hand(object_y: float,
                                                           reachable: bool) -> None:
    model = build_world(_grasp_scenario(object_y)).compile()
    data, arm = _setup(model)
    phases = []
    while data.time < 5.0:
        tau_plan = float(np.clip((data.time - 0.5) / P.manipulation.duration, 0.0, 1.0))
        cmd = arm.command(data.time, tau_plan, data)
        if not phases or phases[-1] != cmd.phase:
            phases.append(cmd.phase)
        _step(model, data)
        assert cmd.tau <= tau_plan + 1e-9
    if reachable:
        assert phases == ["stow", "approach", "engage", "close", "hold"]
        assert arm.tau == 1.0
        assert cmd.grip_error < 0.01
        # the fingers started closing on a hand at rest on the object
        assert arm.grasp_rel_speed is not None
        assert arm.grasp_rel_speed <= ArmIKSettings().close_speed_gate
    else:
        assert phases == ["stow", "approach", "engage"]
        assert arm.tau == pytest.approx(P.manipulation.close_tau)
        assert arm.grasp_rel_speed is None  # never closed
    assert np.isfinite(cmd.rel_speed)
