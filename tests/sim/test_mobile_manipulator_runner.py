"""The closed loop end to end: a grasp while driving succeeds, bad plans fail for the
right reason (judged from the physics), and nothing crashes or passes by accident."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from models.mobile_manipulator_params import MOBILE_MANIPULATOR as P
from models.world import build_world
from scenarios.schema import Box
from sim.episodes.mm_hand_cases import straight_grasp_plan, table_scenario
from sim.metrics import RunMonitor, judge
from sim.mobile_manipulator_runner import run_mobile_manipulator


class ListRecorder:
    def __init__(self) -> None:
        self.frames: list[tuple[float, dict, dict]] = []

    def frame(self, t: float, poses: dict, scalars: dict) -> None:
        self.frames.append((t, poses, scalars))


@pytest.fixture(scope="module")
def grasp_run():
    recorder = ListRecorder()
    plan = straight_grasp_plan(speed=0.08)
    result = run_mobile_manipulator(table_scenario(), plan, recorder)
    return plan, result, recorder


def test_grasp_while_driving_succeeds(grasp_run) -> None:
    plan, result, _ = grasp_run
    manipulating = (plan.tau > 0) & (plan.tau < 1)
    assert plan.v[manipulating].min() > 0.07  # truly parallel: the base never stops
    assert result.success, result
    assert result.object_held and result.collisions == 0
    assert result.object_final[2] >= result.object_initial[2] + 0.02
    assert result.goal_error_m < 0.02
    # the object was carried to the goal, not left on the table, drawn in over the base
    # (the planner checks the footprint disc only)
    carried = np.hypot(result.object_final[0] - result.final_base[0],
                       result.object_final[1] - result.final_base[1])
    assert carried < P.base.radius


def test_recording_has_every_body_the_object_and_the_signals(grasp_run) -> None:
    plan, result, recorder = grasp_run
    times = np.array([f[0] for f in recorder.frames])
    assert 45 < 1.0 / np.median(np.diff(times)) < 55
    assert times[-1] == pytest.approx(result.sim_time_s, abs=0.05)
    t, poses, scalars = recorder.frames[-1]
    assert {"robot/base", "robot/hand", "robot/finger_left_link", "object"} <= set(poses)
    pos, quat = poses["object"]
    assert pos.shape == (3,) and quat.shape == (4,)
    np.testing.assert_allclose(pos, result.object_final, atol=0.02)
    for key in ("base/along_error", "base/cross_error", "base/heading_error",
                "wheel/left_cmd", "wheel/left_meas", "arm/elbow_target", "arm/elbow_measured",
                "tau/planned", "tau/achieved", "gripper/opening"):
        assert key in scalars and np.isfinite(scalars[key])
    cross = np.abs([f[2]["base/cross_error"] for f in recorder.frames])
    assert cross.max() < 0.01
    assert scalars["tau/achieved"] == 1.0
    assert 0.02 < scalars["gripper/opening"] < 0.05  # closed on the 4 cm box, not on air


def test_object_moved_beyond_reach_is_dropped_not_a_success() -> None:
    plan = straight_grasp_plan()  # planned for the object at y = 0.38
    moved = table_scenario(object_xy=(1.2, 0.48))  # 0.40 m from the yaw axis: out of reach
    result = run_mobile_manipulator(moved, plan)
    assert not result.success
    assert result.failure == "object_dropped"
    assert not result.object_held
    assert result.goal_error_m < 0.05  # the base did its part


def test_obstacle_in_the_way_is_a_collision() -> None:
    plan = straight_grasp_plan()
    blocked = table_scenario(extra_obstacles=(Box((0.5, -0.1), (0.6, 0.3), 0.2),))
    result = run_mobile_manipulator(blocked, plan)
    assert result.failure == "collision"
    assert result.collisions >= 1
    assert result.final_base[0] < 0.5  # it was stopped by the box, not driven through it


def test_locomotion_only_judges_goal_and_contacts_only() -> None:
    plan = straight_grasp_plan(manipulate=False, goal_x=1.0)
    result = run_mobile_manipulator(table_scenario(goal_x=1.0, manipulate=False), plan)
    assert result.success, result
    assert result.object_initial is None
    missed = run_mobile_manipulator(table_scenario(goal_x=1.3, manipulate=False), plan)
    assert missed.failure == "goal_missed"
    assert missed.goal_error_m == pytest.approx(0.3, abs=0.02)


def test_wall_clock_timeout_is_reported() -> None:
    plan = straight_grasp_plan(manipulate=False, goal_x=1.0)
    result = run_mobile_manipulator(table_scenario(goal_x=1.0, manipulate=False), plan,
                                    wall_timeout=0.0)
    assert result.failure == "timeout"


def test_divergence_outranks_everything_and_is_detected() -> None:
    scenario = table_scenario()
    model = build_world(scenario).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    monitor = RunMonitor(model)
    assert not monitor.check_divergence(data)
    data.qvel[0] = np.nan
    assert monitor.check_divergence(data)
    monitor.collisions = 3
    result = judge(scenario, model, data, monitor, data.body("object").xpos.copy(),
                   timed_out=False, wall_time_s=0.0)
    assert result.failure == "diverged"


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8))
def test_grasp_sweep_over_positions_and_speeds(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lateral = rng.uniform(0.24, 0.30)  # object to path, within the arm's reach at 0.33 m
    # the base (radius 0.17) keeps >= 3 cm from the table edge at y = 0.30
    object_xy = (rng.uniform(1.13, 1.27), rng.uniform(0.33, 0.10 + lateral))
    path_y = object_xy[1] - lateral
    speed = rng.uniform(0.04, P.manipulation.max_base_speed)
    plan = straight_grasp_plan(object_x=object_xy[0], path_y=path_y, speed=speed)
    result = run_mobile_manipulator(table_scenario(object_xy, path_y=path_y), plan)
    assert result.success, (object_xy, speed, path_y, result)


@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_bundled_mm_table_grasp_plans_and_executes(mode: str) -> None:
    """The real pipeline: P-Search* plan for the bundled scenario, executed closed-loop."""
    from scenarios.problem import plan_scenario
    from scenarios.schema import load_scenario

    scenario = load_scenario("mm_table_grasp")
    plan, _ = plan_scenario(scenario, seed=0, mode=mode)
    assert plan.found
    manipulating = (plan.tau > 0) & (plan.tau < 1)
    if mode == "sequential":
        assert np.abs(plan.v[manipulating]).max() < 1e-6
    result = run_mobile_manipulator(scenario, plan)
    assert result.success, result
    assert result.object_held and result.collisions == 0


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_bundled_mm_table_grasp_every_found_plan_executes(mode: str) -> None:
    """Over seeds, whatever the planner finds must execute (no_plan is the planner's)."""
    from scenarios.problem import plan_scenario
    from scenarios.schema import load_scenario

    scenario = load_scenario("mm_table_grasp")
    failures, found = [], 0
    for seed in range(8):
        plan, _ = plan_scenario(scenario, seed=seed, mode=mode)
        if not plan.found:
            continue
        found += 1
        result = run_mobile_manipulator(scenario, plan)
        if not result.success:
            failures.append((seed, result.failure))
    assert found >= 4
    assert not failures, failures
