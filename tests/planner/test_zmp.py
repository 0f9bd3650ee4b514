"""The humanoid's balance check: dynamics matter. A fast arm swing with a heavy object,
which a quasi-static (CoM projection) check accepts, is rejected; slow motion passes.
The compiled formulas agree with plain numpy ones (below) on random inputs."""

from dataclasses import replace

import numpy as np
import pytest
from tests_support import reference_centres_of_mass_and_grip, reference_grid_joints

from planner.primitives.manipulation import Manipulation
from planner.zmp import (
    GRAVITY,
    BalanceCheck,
    SupportPolygon,
    _arm_targets,
    _whole_body_error,
    multibody_zmp,
    second_derivative,
    zmp_error,
)
from scenarios.problem import build_problem
from scenarios.schema import parse_scenario

SCENARIO = {
    "name": "zmp_probe", "robot": "humanoid",
    "workspace": {"x": [-0.5, 4.0], "y": [-1.2, 1.0]},
    "start": {"x": 0.0, "y": 0.0}, "goal": {"x": 3.5, "y": 0.0, "tau": 1.0},
    "object": {"position": [1.8, 0.45, 0.79], "size": [0.05, 0.05, 0.08], "mass": 1.0},
    "obstacles": [{"min": [1.6, 0.39], "max": [2.0, 0.8], "height": 0.75}],
}


@pytest.fixture(scope="module")
def manipulation() -> Manipulation:
    problem, _ = build_problem(parse_scenario(SCENARIO))
    return problem.primitives[1]


def swing(manipulation: Manipulation, duration: float):
    """An edge that walks at 0.08 m/s past the object while the arm reaches for it and
    grasps it (tau 0 -> 1), with the whole manipulation lasting `duration` seconds."""
    fast = Manipulation(manipulation.space, replace(manipulation.task, duration=duration),
                        max_duration=10.0)
    z0 = np.array([1.8 - 0.08 * duration / 2, 0.0, 0.0, 0.08, 0.0])
    edge = fast.steer(z0, np.array([3.0, 0.0, 0.0, 0.0, 1.0]))
    n = max(3, int(np.ceil(edge.duration / 0.02)) + 1)
    return edge.sample(np.linspace(0, edge.duration, n)), edge.duration / (n - 1)


def test_fast_swing_with_a_heavy_object_is_rejected(manipulation):
    check = manipulation.task.balance
    states, dt = swing(manipulation, duration=0.6)
    assert states[-1, 4] == pytest.approx(1.0)
    assert check(states, dt, quasi_static=True)      # the CoM projection looks fine
    assert not check(states, dt)                     # the ZMP leaves the foot
    err = np.abs(check.error(states, dt))
    assert err.max() > 0.02


def test_slow_motion_is_accepted(manipulation):
    check = manipulation.task.balance
    states, dt = swing(manipulation, duration=5.0)
    assert check(states, dt) and check(states, dt, quasi_static=True)


def test_heavier_objects_shift_the_static_zmp(manipulation):
    check = manipulation.task.balance
    states, dt = swing(manipulation, duration=5.0)
    heavy = BalanceCheck(check.arms, check.robot_mass, check.com_height, 4.0, check.obj,
                         check.support, check.engage_tau, check.close_tau, check.lift_height)
    light_err = np.abs(check.error(states, dt, quasi_static=True))[-1]
    heavy_err = np.abs(heavy.error(states, dt, quasi_static=True))[-1]
    assert heavy_err[1] > 3 * light_err[1]  # across the heading: the object is beside


def test_standing_on_both_feet_allows_a_wider_shift_across(manipulation):
    check = manipulation.task.balance
    states, dt = swing(manipulation, duration=5.0)
    heavy = BalanceCheck(check.arms, check.robot_mass, check.com_height, 3.0, check.obj,
                         check.support, check.engage_tau, check.close_tau, check.lift_height)
    across = np.abs(heavy.error(states, dt, quasi_static=True))[:, 1].max()
    _, walking, both_feet = check.support.half_extents()
    assert walking < across < both_feet  # beside the one foot, within both
    assert not heavy(states, dt, quasi_static=True)
    states[:, 3] = 0.0
    assert heavy(states, dt, quasi_static=True)


def test_zmp_of_a_resting_mass_is_below_it_and_an_accelerating_one_shifts_back():
    t = np.linspace(0, 1, 101)
    still = np.stack([np.full_like(t, 0.3), np.zeros_like(t), np.full_like(t, 1.0)], 1)
    zmp = multibody_zmp(still[:, None], np.array([2.0]), 0.01)
    assert np.allclose(zmp, [0.3, 0.0])
    accel = still.copy()
    accel[:, 0] = 0.5 * 2.0 * t ** 2  # 2 m/s^2 forward at 1 m height
    zmp = multibody_zmp(accel[:, None], np.array([2.0]), 0.01)
    mid = slice(10, 90)
    assert np.allclose(zmp[mid, 0], accel[mid, 0] - 1.0 * 2.0 / 9.81, atol=1e-6)


def test_support_polygon_is_wider_standing():
    polygon = SupportPolygon(0.16, 0.06, 0.20, 0.01)
    walking, standing = polygon.limits(np.array([False, True]))
    assert walking[0] == standing[0] == pytest.approx(0.07)
    assert walking[1] == pytest.approx(0.02) and standing[1] == pytest.approx(0.12)


def reference_acceleration(f: np.ndarray, dt: float) -> np.ndarray:
    return np.gradient(np.gradient(f, dt, axis=0), dt, axis=0)


def reference_zmp(positions, masses, dt, quasi_static=False):
    """multibody_zmp in numpy: sum m (x (z'' + g) - z x'') / sum m (z'' + g)."""
    acc = (np.zeros_like(positions) if quasi_static or len(positions) < 3
           else reference_acceleration(positions, dt))
    m = masses if masses.ndim == 2 else masses[None, :]
    w = m * (acc[:, :, 2] + GRAVITY)
    num = [(w * positions[:, :, i] - m * positions[:, :, 2] * acc[:, :, i]).sum(axis=1)
           for i in (0, 1)]
    return np.stack(num, axis=1) / w.sum(axis=1)[:, None]


def reference_zmp_error(base, arm_points, arm_masses, robot_mass, com_height, object_points,
                        object_mass, dt, quasi_static=False):
    """zmp_error in numpy: the body makes up for the arm about the planned CoM."""
    n = len(base)
    com = np.column_stack([base[:, :2], np.full(n, com_height)])
    body_mass = robot_mass - arm_masses.sum()
    body = (robot_mass * com - np.einsum("k,nki->ni", arm_masses, arm_points)) / body_mass
    points = np.concatenate([body[:, None], arm_points, object_points[:, None]], axis=1)
    masses = np.column_stack([np.full(n, body_mass), np.tile(arm_masses, (n, 1)), object_mass])
    planned = com[:, :2]
    if not (quasi_static or n < 3):
        planned = planned - com_height / GRAVITY * reference_acceleration(com[:, :2], dt)
    d = reference_zmp(points, masses, dt, quasi_static) - planned
    c, s = np.cos(base[:, 2]), np.sin(base[:, 2])
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])


def reference_balance_error(check: BalanceCheck, states, dt, quasi_static=False):
    """BalanceCheck.error in numpy, from the plain arm model of tests_support."""
    c, s = np.cos(states[:, 2]), np.sin(states[:, 2])
    dx, dy = check.obj[0] - states[:, 0], check.obj[1] - states[:, 1]
    local = np.column_stack([c * dx + s * dy, -s * dx + c * dy])
    side = check.arms.side(local.mean(axis=0))
    arm, stow = check.arms.arms[side], check.arms.stow[side]
    blend = np.clip(states[:, 4] / check.engage_tau, 0.0, 1.0)
    blend = blend * blend * (3 - 2 * blend)
    q = stow + blend[:, None] * (reference_grid_joints(check.arms.grids[side], local)[0] - stow)
    pts, masses, hand = reference_centres_of_mass_and_grip(arm, q)

    def to_world(p):
        out = p.copy()
        cc, ss = c.reshape((-1,) + (1,) * (p.ndim - 2)), s.reshape((-1,) + (1,) * (p.ndim - 2))
        x, y = states[:, 0].reshape(cc.shape), states[:, 1].reshape(cc.shape)
        out[..., 0] = cc * p[..., 0] - ss * p[..., 1] + x
        out[..., 1] = ss * p[..., 0] + cc * p[..., 1] + y
        return out

    tau = states[:, 4]
    held = np.where(tau >= check.close_tau, check.object_mass, 0.0)
    lift = np.clip((tau - check.close_tau) / (1.0 - check.close_tau), 0.0, 1.0)
    carried = to_world(hand)
    carried[:, 2] += check.lift_height * lift * lift * (3 - 2 * lift)
    return reference_zmp_error(states[:, :3], to_world(pts), masses, check.robot_mass,
                               check.com_height, carried, held, dt, quasi_static)


def test_second_derivative_is_numpy_gradient_twice():
    rng = np.random.default_rng(0)
    for n in (2, 3, 17):
        f = rng.normal(size=(n, 4))
        assert np.array_equal(second_derivative(f, 0.05), reference_acceleration(f, 0.05))


@pytest.mark.parametrize("quasi_static", [False, True])
def test_zmp_error_matches_the_plain_formula(quasi_static):
    rng = np.random.default_rng(1)
    for n in (2, 3, 40):
        base = np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
        arm = rng.uniform(-0.5, 0.5, (n, 8, 3)) + [0.0, 0.0, 1.0]
        masses = rng.uniform(0.1, 1.0, 8)
        obj, held = rng.uniform(0.0, 1.0, (n, 3)), rng.uniform(0.0, 2.0, n)
        args = (base, arm, masses, 35.0, 0.6, obj, held, 0.05, quasi_static)
        assert np.abs(zmp_error(*args) - reference_zmp_error(*args)).max() < 1e-12
        zmp = multibody_zmp(arm, masses, 0.05, quasi_static)
        assert np.abs(zmp - reference_zmp(arm, masses, 0.05, quasi_static)).max() < 1e-12


def test_balance_error_matches_the_plain_pipeline(manipulation):
    check = manipulation.task.balance
    rng = np.random.default_rng(2)
    for duration in (0.6, 2.0, 5.0):
        states, dt = swing(manipulation, duration)
        states = states + rng.normal(0.0, [0.02, 0.02, 0.05, 0.0, 0.0], states.shape)
        for quasi_static in (False, True):
            err = check.error(states, dt, quasi_static)
            ref = reference_balance_error(check, states, dt, quasi_static)
            assert np.abs(err - ref).max() < 1e-12
            limits = check.support.limits(states[:, 3] <= 1e-9)
            assert check(states, dt, quasi_static) == bool(np.all(np.abs(ref) <= limits))
    right = states.copy()
    right[:, 1] = 2 * check.obj[1] - right[:, 1] + 0.3  # the object on the right arm's side
    right[:, 2] = -right[:, 2]
    assert check.arms.side(check.obj[:2] - right[:, :2].mean(axis=0)) == "right"
    assert np.abs(check.error(right, dt) - reference_balance_error(check, right, dt)).max() < 1e-12
    standing = states.copy()
    standing[::2, 3] = 0.0  # both feet down: the wider support
    limits = check.support.limits(standing[:, 3] <= 1e-9)
    for scale in (0.5, 1.0, 2.0, 4.0):  # errors around the limits: verdicts both ways
        err = np.abs(reference_balance_error(check, standing, dt / scale))
        assert check(standing, dt / scale) == bool(np.all(err <= limits))


def test_compiled_balance_error_is_the_composed_kernels_bit_for_bit(manipulation):
    """`BalanceCheck.error` in one compiled call is the grid's joints, the arm's
    kinematics and the whole-body error called one after the other, bit for bit."""
    check = manipulation.task.balance
    rng = np.random.default_rng(4)
    for duration in (0.6, 2.0):
        states, dt = swing(manipulation, duration)
        states = states + rng.normal(0.0, [0.02, 0.02, 0.05, 0.0, 0.0], states.shape)
        for quasi_static in (False, True):
            local, blend, mean = _arm_targets(states, check.obj, check.engage_tau)
            np.testing.assert_array_equal(mean, local.mean(axis=0))
            side = check.arms.side(mean)
            stow = check.arms.stow[side]
            q = stow + blend[:, None] * (check.arms.grids[side].joints(local) - stow)
            pts, masses, hand = check.arms.arms[side].centres_of_mass_and_grip(q)
            composed = _whole_body_error(states, pts, hand, masses, check.robot_mass,
                                         check.com_height, check.object_mass, check.close_tau,
                                         check.lift_height, dt, quasi_static)
            np.testing.assert_array_equal(check.error(states, dt, quasi_static), composed)


def test_both_arms_reach_in_one_call_as_each_arm_on_its_side(manipulation):
    """`HumanoidArms.reachable` asks the grid of the arm on each target's side."""
    arms = manipulation.task.arm
    rng = np.random.default_rng(6)
    targets = np.column_stack([rng.uniform(-0.4, 0.8, 4000), rng.uniform(-1.0, 1.0, 4000),
                               np.full(4000, arms.height)])
    targets[::97, 1] = 0.0
    left = targets[:, 1] >= 0
    want = np.where(left, arms.grids["left"].reachable(targets),
                    arms.grids["right"].reachable(targets))
    np.testing.assert_array_equal(arms.reachable(targets), want)
    assert 0 < want.sum() < want.size
