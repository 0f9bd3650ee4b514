"""The G1 takes the box off the table in MuJoCo: while walking, standing, and not at all
when the box is out of reach. Every verdict comes from the physics (sim/humanoid_metrics.py):
the weld is on in MuJoCo, the hand is at the box, the box is off its table, the pelvis at
the goal, no robot geom touched an obstacle, the robot never fell.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controllers.humanoid_arm import ARM_SETTINGS, PHASES
from models.g1_arm import G1_MANIPULATION
from scenarios.schema import Box, load_scenario
from sim.episodes.hand_plans import manipulation_walk_plan
from sim.humanoid_metrics import LIFT_THRESHOLD
from sim.humanoid_runner import simulate_humanoid

SPEED, ACCEL = 0.15, 0.3
GRASP_SPEED = 0.08          # m/s past the table while tau rises (parallel mode)
LIMIT = G1_MANIPULATION.max_base_speed    # m/s the planner may grasp at, read from the sweep


class FrameLog:
    def __init__(self):
        self.rows: list[tuple[float, dict, dict]] = []

    def frame(self, t, poses, scalars):
        self.rows.append((t, poses, scalars))


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("humanoid_remove_object")


def _walk_past(scenario, manip_speed: float, x_tau: float):
    """Walk the corridor; tau starts rising at x_tau so the box is in reach from engage on."""
    return manipulation_walk_plan(scenario.goal.x, x_tau, SPEED, manip_speed, ACCEL,
                                  G1_MANIPULATION.duration)


def _assert_taken(run, scenario):
    r = run.result
    assert r.success, (r, run.monitor.collision_names())
    assert not r.fell and r.collisions == 0 and r.object_held
    assert r.object_final[2] >= r.object_initial[2] + LIFT_THRESHOLD
    assert r.goal_error_m <= scenario.goal.tolerance
    grasp = run.grasp
    assert grasp.activations == 1 and grasp.breaks == 0
    # the weld went on while the hand touched the box (independent distance query)
    assert grasp.activation_distance <= grasp.touch_distance
    assert run.arm.tau == 1.0 and run.arm.phase == "carry"


def _carried_sway(log: FrameLog) -> np.ndarray:
    """The carried object's standard deviation (m) in x, y, z of the pelvis' floor frame
    while the robot walks on with it drawn in (`HumanoidArmSettings` settle + carry time
    after the carry began): how much the load swings with the gait."""
    carry = float(PHASES.index("carry"))
    t_carry = next(t for t, _, s in log.rows if s["arm/phase"] == carry)
    tucked = t_carry + ARM_SETTINGS.settle_time + ARM_SETTINGS.carry_time
    local = []
    for t, poses, s in log.rows:
        if t < tucked or s["arm/phase"] != carry or s["walk/plan_v"] <= 0.05:
            continue
        (p, (w, qx, qy, qz)), (o, _) = poses["robot/pelvis"], poses["object"]
        yaw = np.arctan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        d = np.asarray(o) - np.asarray(p)
        local.append((np.cos(yaw) * d[0] + np.sin(yaw) * d[1],
                      -np.sin(yaw) * d[0] + np.cos(yaw) * d[1], d[2]))
    assert len(local) > 100           # a second of walking on, at least
    return np.std(local, axis=0)


@pytest.fixture(scope="module")
def walked_past(scenario):
    """The walk past the table grasping at GRASP_SPEED: the plan, the run and its frames."""
    plan = _walk_past(scenario, GRASP_SPEED, x_tau=1.45)
    log = FrameLog()
    return plan, simulate_humanoid(scenario, plan, recorder=log), log


def test_grasp_while_walking_past_the_table(scenario, walked_past):
    plan, run, log = walked_past
    _assert_taken(run, scenario)
    # it really walked while grasping: the plan's speed at the weld, and the pelvis moved
    t_weld = run.grasp.activation_time
    assert plan.at(t_weld).v == pytest.approx(GRASP_SPEED)
    assert G1_MANIPULATION.close_tau <= plan.at(t_weld).tau < 1.0
    pelvis = {round(t, 2): p["robot/pelvis"][0] for t, p, _ in log.rows}
    times = sorted(pelvis)
    before = pelvis[min(times, key=lambda t: abs(t - (t_weld - 1.0)))]
    after = pelvis[min(times, key=lambda t: abs(t - (t_weld + 1.0)))]
    assert after[0] - before[0] > 0.10
    # the recording holds the hand, the object and the grasp's signals
    t, poses, scalars = log.rows[-1]
    assert "object" in poses and "robot/left_hand" in poses
    for key in ("tau/planned", "tau/achieved", "arm/hand_error", "grasp/welded"):
        assert key in scalars
    welded = [s["grasp/welded"] for _, _, s in log.rows]
    assert welded[0] == 0.0 and welded[-1] == 1.0
    # achieved tau never ran ahead of the plan
    assert all(s["tau/achieved"] <= s["tau/planned"] + 1e-9 for _, _, s in log.rows)
    # while it went down onto the box the hand tracked its target to within a few cm
    assert run.max_hand_error < 0.08


def test_the_carried_box_rides_still_while_walking_on(walked_past):
    """The carried box stays put against the pelvis as the robot walks on: its target is
    carried onto the measured pelvis and the servo-sag offset is learnt slower than the
    gait (controllers/humanoid_arm.py). When the offset chased the gait's pelvis sway it
    swung the box 1.8 cm (std) fore and aft here, 3-4 cm on the planner's 0.35 m/s
    carries, where the G1 fell (humanoid_remove_object seed 2, parallel)."""
    _, run, log = walked_past
    assert run.result.success
    sway = _carried_sway(log)
    assert np.all(sway[:2] < 0.01), sway


def test_grasp_standing_still_beside_the_table(scenario):
    plan = _walk_past(scenario, 0.0, x_tau=1.68)
    run = simulate_humanoid(scenario, plan)
    _assert_taken(run, scenario)
    assert plan.at(run.grasp.activation_time).v == 0.0


def test_a_box_moved_out_of_reach_after_planning_is_not_taken(scenario):
    """Plan for the box at 0.46 m from the path, then put it 0.30 m deeper on a deeper
    table: the hand must neither weld air nor land on the table, and the run fails."""
    obstacles = list(scenario.obstacles)
    obstacles[1] = Box(min=(-0.5, 1.05), max=(4.0, 1.15), height=1.2)   # left wall back
    obstacles[2] = Box(min=(1.5, 0.40), max=(1.9, 1.0), height=0.70)    # deeper table
    deep = dataclasses.replace(scenario, obstacles=tuple(obstacles),
                               workspace=dataclasses.replace(scenario.workspace, y=(-0.7, 1.0)))
    plan = _walk_past(scenario, GRASP_SPEED, x_tau=1.45)
    run = simulate_humanoid(deep, plan, object_shift=(0.0, 0.30, 0.0))
    r = run.result
    assert not r.success
    assert r.failure in ("object_dropped", "goal_missed"), (r, run.monitor.collision_names())
    assert not r.object_held and not r.fell
    assert run.grasp.activations == 0          # never welded: there was nothing to touch
    assert run.arm.tau <= G1_MANIPULATION.close_tau
    assert run.arm.phase == "aborted"
    np.testing.assert_allclose(r.object_final, r.object_initial, atol=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["parallel", "sequential"])
@pytest.mark.parametrize("seed", range(3))
def test_planned_grasp_executes(scenario, mode, seed):
    """P-Search*'s plans for the bundled scenario, executed closed-loop."""
    from scenarios.problem import plan_scenario

    plan, _ = plan_scenario(scenario, seed=seed, mode=mode)
    assert plan.found
    run = simulate_humanoid(scenario, plan)
    _assert_taken(run, scenario)


def test_grasp_while_walking_at_the_planner_limit(scenario):
    """At the planner's limit (models/g1_arm.py), timed like benchmarks/g1_grasp_speed_sweep.py:
    tau starts so that the pelvis passes the box as tau reaches close_tau."""
    m = G1_MANIPULATION
    v = LIMIT
    x_tau = scenario.object.position[0] - scenario.start.x - v * m.close_tau * m.duration
    plan = manipulation_walk_plan(scenario.goal.x, x_tau, v, v, ACCEL, m.duration)
    run = simulate_humanoid(scenario, plan)
    _assert_taken(run, scenario)
    assert plan.at(run.grasp.activation_time).v == pytest.approx(v)
