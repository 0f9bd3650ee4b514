"""Online replanning on the G1: a moved object the plan no longer reaches stops the walk on
both feet, the new plan starts from the measured pelvis and is walked from where the feet
stand after the planner's latency, and a replan that finds nothing leaves it standing."""

from __future__ import annotations

import dataclasses
import time

import mujoco
import numpy as np
import pytest

from models.events import MoveObject, Trigger
from models.g1_arm import G1_MANIPULATION
from planner.plan import Plan
from scenarios.schema import load_scenario
from sim.episodes.hand_plans import manipulation_walk_plan
from sim.execution import simulate
from sim.replanning import Replanned
from sim.robots.humanoid import ROBOT
from sim.robots.humanoid_replan import HumanoidReplanTarget

SPEED, ACCEL, GRASP_SPEED = 0.15, 0.3, 0.08
X_TAU = 1.45      # the pelvis' x where tau starts rising: the box at x = 1.7 in reach
LATE_X_TAU = 2.4  # ... here the hand reaches out past the table: the box is out of reach
LATENCY = 0.2     # s the test's planner takes
MOVED_AT = 3.0


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("humanoid_remove_object")


def walk_past(scenario, x_tau: float, start: tuple[float, float] = (0.0, 0.0)) -> Plan:
    return manipulation_walk_plan(scenario.goal.x - start[0], x_tau - start[0], SPEED,
                                  GRASP_SPEED, ACCEL, G1_MANIPULATION.duration, start=start)


def good_plan_from_the_start(scenario, index):
    """A planner that knows the corridor: the good pass, from the state it is given."""
    time.sleep(LATENCY)
    s = scenario.start
    return Replanned(walk_past(scenario, X_TAU, (s.x, s.y)), np.zeros((0, 5)),
                     np.zeros(0, dtype=int))


def not_found(scenario, index):
    return Replanned(Plan.not_found(), np.zeros((0, 5)), np.zeros(0, dtype=int))


class Frames:
    def __init__(self):
        self.rows: list[tuple[float, dict, dict]] = []

    def frame(self, t, poses, scalars):
        self.rows.append((t, poses, scalars))


def moved(scenario):
    return dataclasses.replace(scenario, events=(MoveObject(Trigger(at_time=MOVED_AT),
                                                            dx=-0.05, dy=0.0),))


def test_a_moved_object_the_plan_misses_is_replanned_from_a_standstill(scenario):
    frames = Frames()
    sim = simulate(ROBOT, moved(scenario), walk_past(scenario, LATE_X_TAU), frames,
                   replan=good_plan_from_the_start)
    (replan,) = sim.result.replans
    assert replan["reason"] == "object_moved" and replan["found"]
    assert replan["time"] == pytest.approx(MOVED_AT, abs=0.011)
    # it walked to a stop at a double support before planning, within two steps
    assert 0.3 < replan["brake_time_s"] < 3.0
    stood = [s for t, _, s in frames.rows
             if replan["time"] + replan["brake_time_s"] <= t <= replan["resume_time"]]
    assert stood and all(s["walk/support"] == 0.0 for s in stood)
    xs = [p["robot/pelvis"][0][0] for t, p, _ in frames.rows
          if replan["time"] + replan["brake_time_s"] <= t <= replan["resume_time"]]
    assert max(xs) - min(xs) < 0.02  # it stood still while the planner ran
    # planned from the measured pelvis, and the latency was paid in sim time
    assert replan["start"][0] > 0.2 and replan["start"][4] == 0.0
    assert replan["resume_time"] - replan["time"] >= replan["brake_time_s"] + LATENCY
    r = sim.result
    assert r.success, r
    assert not r.fell and r.collisions == 0 and r.object_held
    assert sim.controller.walker.plan_switches == 1
    # the fresh arm took the box with the new plan
    assert sim.controller.grasp.activations == 1 and sim.controller.arm.phase == "carry"


def test_a_failed_replan_leaves_the_g1_standing_and_fails_the_run(scenario):
    sim = simulate(ROBOT, moved(scenario), walk_past(scenario, LATE_X_TAU), replan=not_found)
    r = sim.result
    assert r.failure == "replan_failed" and not r.success and not r.fell
    (replan,) = sim.result.replans
    assert not replan["found"]
    walker = sim.controller.walker
    t = float(sim.data.time)
    assert walker.standing(t) and walker.support_code(t) == 0
    assert np.linalg.norm(sim.data.qvel[:2]) < 0.05


def test_the_plan_reaches_the_box_where_the_hand_can_still_go_down_to_it(scenario):
    """plan_reaches: the descent window of the plan against the arm's descend reach."""
    model = ROBOT.build_world(scenario).compile()
    data = mujoco.MjData(model)
    box = np.array(scenario.object.position)
    good = HumanoidReplanTarget(model, data, ROBOT.controller(
        model, data, scenario, walk_past(scenario, X_TAU)))
    walking = 0.5  # s: the robot has left the plan's start
    assert good.plan_reaches(box, walking)
    assert good.plan_reaches(box + (-0.15, 0.0, 0.0), walking)  # the hand follows it along
    assert not good.plan_reaches(box + (0.0, 0.15, 0.0), walking)  # deeper than the arm goes
    assert not good.plan_reaches(box, 30.0)  # the window has passed
    # at the plan's start a replan costs only the planning time: a move is replanned
    assert not good.plan_reaches(box + (-0.05, 0.0, 0.0), 0.0)
    data = mujoco.MjData(model)
    late = HumanoidReplanTarget(model, data, ROBOT.controller(
        model, data, scenario, walk_past(scenario, LATE_X_TAU)))
    assert not late.plan_reaches(box, walking)


def test_the_recording_shows_the_replan_and_the_footsteps_it_replaced(scenario, tmp_path):
    from test_recorder import read_entity

    from sim.recorder import RunRecorder
    from sim.rrd_inspect import inspect_recording

    rrd = tmp_path / "g1_replan.rrd"
    with RunRecorder(rrd, "g1_replan") as recorder:
        sim = simulate(ROBOT, moved(scenario), walk_past(scenario, LATE_X_TAU), recorder,
                       replan=good_plan_from_the_start)
    assert sim.result.success, sim.result
    entities = inspect_recording(rrd)["entities"]
    for path in ("/events", "/replans", "/replan/0/base_path", "/signals/replan/count",
                 "/signals/replan/braking", "/footsteps/replaced/0", "/footsteps/planned"):
        assert path in entities, path
    times, text = read_entity(rrd, "replans")["TextLog:text"]
    line = str(np.ravel(text[0])[0])
    assert "object_moved" in line and "planning" in line
    assert float(times[0]) == pytest.approx(sim.result.replans[0]["time"], abs=1e-6)


def test_the_target_measures_the_pelvis_and_a_hold_makes_where_it_stands_the_reference(
        scenario):
    model = ROBOT.build_world(scenario).compile()
    data = mujoco.MjData(model)
    plan = walk_past(scenario, X_TAU)
    controller = ROBOT.controller(model, data, scenario, plan)
    target = HumanoidReplanTarget(model, data, controller)
    x, y, theta, v = target.base_state()
    assert (x, y, theta, v) == pytest.approx((0.0, 0.0, 0.0, 0.0), abs=0.02)
    assert target.reference_xy(5.0) == pytest.approx((plan.at(5.0).x, plan.at(5.0).y))
    data.qpos[0] += 0.4  # the robot is not where the plan has it
    mujoco.mj_forward(model, data)
    assert np.hypot(*np.subtract(target.base_state()[:2], target.reference_xy(0.0))) > 0.3
    target.hold(0.0)
    assert target.reference_xy(3.0) == pytest.approx(target.base_state()[:2])
    assert target.stopped(1.0)  # the walk had not begun: it does not begin
    new = walk_past(scenario, X_TAU, (0.4, 0.0))
    target.switch_plan(new, 2.0)
    assert target.plan_time(2.5) == pytest.approx(float(new.t[0]) + 0.5)
