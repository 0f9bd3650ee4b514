"""The G1 walking closed-loop in MuJoCo: plans followed, pushes survived, plans refused.

Every number here is measured from the physics: the pelvis position at the end, contacts
with obstacles on every step, pelvis height and trunk tilt for falls.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.zmp_walker import PlanNotWalkable
from scenarios.schema import Box, Goal, Scenario, Start, Workspace, load_scenario
from sim.episodes.hand_plans import humanoid_walk_plan, unicycle_plan
from sim.humanoid_runner import Push, run_humanoid, simulate_humanoid

SPEED, ACCEL, TURN_RATE = 0.15, 0.3, 0.4     # radius 0.375 m on arcs


def _scenario(plan, obstacles=(), tolerance=0.15) -> Scenario:
    return Scenario(name="hand_plan", robot="humanoid",
                    workspace=Workspace((-5.0, 5.0), (-5.0, 5.0)),
                    start=Start(float(plan.x[0]), float(plan.y[0]), float(plan.theta[0])),
                    goal=Goal(float(plan.x[-1]), float(plan.y[-1]), tau=0.0,
                              tolerance=tolerance),
                    obstacles=tuple(obstacles))


class FrameLog:
    """A recorder stand-in that keeps what the runner sends."""

    def __init__(self):
        self.times: list[float] = []
        self.poses: list[dict] = []
        self.scalars: list[dict] = []

    def frame(self, t, poses, scalars):
        self.times.append(t)
        self.poses.append(poses)
        self.scalars.append(scalars)


def test_straight_walk_of_two_metres_reaches_the_goal():
    plan = unicycle_plan([("line", 2.0)], SPEED, ACCEL, TURN_RATE)
    log = FrameLog()
    result = run_humanoid(_scenario(plan), plan, recorder=log)
    assert result.success, result
    assert not result.fell and result.collisions == 0
    assert result.final_base[0] >= 1.9
    assert result.goal_error_m <= 0.15
    # recorded at about 50 Hz, with the main bodies and the walk's signals
    rate = (len(log.times) - 1) / (log.times[-1] - log.times[0])
    assert 45.0 < rate < 55.0
    for name in ("robot/pelvis", "robot/torso", "robot/left_foot", "robot/right_foot",
                 "robot/left_hand", "robot/right_hand"):
        pos, quat = log.poses[-1][name]
        assert pos.shape == (3,) and quat.shape == (4,)
        assert np.linalg.norm(quat) == pytest.approx(1.0)
    for key in ("walk/com_x", "walk/com_planned_y", "walk/zmp_planned_x", "walk/dcm_y",
                "walk/support", "walk/com_tracking_error"):
        assert key in log.scalars[-1]
    supports = {s["walk/support"] for s in log.scalars}
    assert supports == {0.0, 1.0, 2.0}
    # the measured CoM follows the planned one (feedback included) to within a few cm
    assert max(s["walk/com_tracking_error"] for s in log.scalars) < 0.05


def test_runs_are_deterministic():
    plan = unicycle_plan([("line", 0.6)], SPEED, ACCEL, TURN_RATE)
    a = run_humanoid(_scenario(plan), plan)
    b = run_humanoid(_scenario(plan), plan)
    assert a.final_base == b.final_base and a.sim_time_s == b.sim_time_s


def test_walk_with_a_ninety_degree_turn_reaches_the_goal():
    plan = unicycle_plan([("line", 0.6), ("arc", math.pi / 2), ("line", 0.6)],
                         SPEED, ACCEL, TURN_RATE)
    assert plan.theta[-1] == pytest.approx(math.pi / 2)
    result = run_humanoid(_scenario(plan), plan)
    assert result.success, result
    assert result.goal_error_m <= 0.15
    assert abs(result.final_base[2] - math.pi / 2) < 0.15


def test_lateral_push_survived_with_feedback_not_open_loop():
    """12 N s sideways at mid-walk: the closed loop keeps walking, playback falls.

    Measured on 16 push phases/sides over one step: the closed loop survives 12 N s at all
    of them; open-loop playback already falls at 8 of 16 with 4 N s and at all with 10 N s.
    With the ZMP reference 3 cm inside the soles (2026-12-15) playback survives 12 N s
    from +y at 5.2 s, and falls at 5.0, 5.13, 5.26 and 5.39 s from either side.
    """
    plan = unicycle_plan([("line", 1.2)], SPEED, ACCEL, TURN_RATE)
    push = (Push(t=5.0, force=(0.0, 120.0, 0.0), duration=0.1),)
    closed = simulate_humanoid(_scenario(plan), plan, pushes=push)
    open_loop = simulate_humanoid(_scenario(plan), plan, pushes=push, closed_loop=False)
    assert push[0].impulse == pytest.approx(12.0)
    assert closed.result.success, closed.result
    assert not closed.result.fell
    assert open_loop.result.fell and open_loop.result.failure == "fell"
    assert open_loop.walker.drift_corrections == 0   # playback never looked at the robot


def test_scenario_file_walk_around_the_obstacle():
    scenario = load_scenario("humanoid_walk")
    assert scenario.robot == "humanoid" and scenario.goal.tau == 0.0
    plan = humanoid_walk_plan(SPEED, ACCEL, TURN_RATE)
    assert math.hypot(plan.x[-1] - scenario.goal.x, plan.y[-1] - scenario.goal.y) < 0.01
    result = run_humanoid(scenario, plan)
    assert result.success, result
    assert result.collisions == 0


def test_walking_into_a_wall_is_a_collision():
    plan = unicycle_plan([("line", 1.5)], SPEED, ACCEL, TURN_RATE)
    wall = Box(min=(0.9, -1.0), max=(1.0, 1.0), height=1.2)
    result = run_humanoid(_scenario(plan, obstacles=[wall]), plan)
    assert not result.success
    assert result.collisions > 0
    assert result.failure in ("collision", "fell")
    assert result.final_base[0] < 1.0


def test_too_fast_and_too_sharp_plans_are_refused_before_simulating():
    fast = unicycle_plan([("line", 2.0)], 0.5, 1.0, TURN_RATE)
    with pytest.raises(PlanNotWalkable, match="too fast"):
        run_humanoid(_scenario(fast), fast)
    spin = unicycle_plan([("turn", math.pi)], SPEED, ACCEL, 2.0)
    with pytest.raises(PlanNotWalkable, match="turns too fast"):
        run_humanoid(_scenario(spin), spin)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_random_lateral_pushes_are_survived(seed):
    """Seeded push phase and side: 10 N s at any moment of a walk."""
    rng = np.random.default_rng(seed)
    plan = unicycle_plan([("line", 1.5)], SPEED, ACCEL, TURN_RATE)
    t = float(rng.uniform(3.0, 7.0))
    side = float(rng.choice([-1.0, 1.0]))
    push = (Push(t=t, force=(0.0, side * 100.0, 0.0), duration=0.1),)
    result = run_humanoid(_scenario(plan), plan, pushes=push)
    assert result.success, (t, side, result)


@pytest.mark.slow
def test_long_walk_with_turns_stays_on_the_plan_thanks_to_reanchoring():
    """5.5 m with three turns: re-anchoring the footsteps on the measured feet keeps the
    end on the plan; without it the slips add up (measured 0.02 m against 0.07 m on the
    5 m S-walk of the benchmark notes)."""
    plan = unicycle_plan([("line", 1.5), ("arc", math.pi / 2), ("line", 1.0),
                          ("arc", -math.pi / 2), ("line", 1.0), ("turn", math.pi / 2),
                          ("line", 0.5)], 0.18, ACCEL, 0.45)
    run = simulate_humanoid(_scenario(plan, tolerance=0.10), plan)
    assert run.result.success, run.result
    assert run.walker.replans > 20 and run.walker.drift_corrections > 0
    blind = simulate_humanoid(_scenario(plan, tolerance=0.10), plan,
                              feedback=("dcm", "torques"))
    assert blind.walker.drift_corrections == 0
    assert run.result.goal_error_m < blind.result.goal_error_m


@pytest.mark.slow
def test_without_dcm_feedback_the_push_is_fatal():
    """The ablation behind the push test: the DCM path is what catches 12 N s."""
    plan = unicycle_plan([("line", 1.2)], SPEED, ACCEL, TURN_RATE)
    push = (Push(t=5.2, force=(0.0, 120.0, 0.0), duration=0.1),)
    run = simulate_humanoid(_scenario(plan), plan, pushes=push,
                            feedback=("torques", "reanchor"))
    assert run.result.fell


def test_unknown_feedback_path_is_an_error():
    plan = unicycle_plan([("line", 0.5)], SPEED, ACCEL, TURN_RATE)
    with pytest.raises(ValueError, match="unknown feedback paths"):
        simulate_humanoid(_scenario(plan), plan, feedback=("dcm", "ankle"))
