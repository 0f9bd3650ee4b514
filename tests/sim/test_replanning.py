"""Online replanning on the mobile manipulator: each deviation is seen from the measured
world, the new plan starts where the robot stands, the latency is paid in sim time, and a
replan that finds nothing stops the robot and fails the run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from models.events import AddObstacle, MoveObject, Trigger
from planner.plan import Plan
from scenarios.replan_planner import replan_function
from sim.episodes.mm_hand_cases import straight_grasp_plan, table_scenario
from sim.execution import simulate
from sim.replanning import Replanned, Replanner, ReplanSettings
from sim.robots.mobile_manipulator import ROBOT

GOAL_X = 2.6
PLAN = straight_grasp_plan(speed=0.08, goal_x=GOAL_X)
GRASPED_AT = float(PLAN.t[np.argmax(PLAN.tau >= 1.0)])
# after the grasp, once past the table, a box across the rest of the straight path
BOX = AddObstacle(Trigger(at_time=GRASPED_AT + 5.0), min=(2.05, -0.2), max=(2.15, 0.25),
                  height=0.4)


def scenario_with(*events):
    return dataclasses.replace(table_scenario(goal_x=GOAL_X), events=tuple(events))


def test_a_box_on_the_remaining_path_is_driven_round_after_a_replan() -> None:
    sim = simulate(ROBOT, scenario_with(BOX), PLAN,
                   replan=replan_function(0, iterations=300, attempts=2))
    (replan,) = sim.result.replans
    assert replan["reason"] == "obstacle_on_path" and replan["found"]
    assert replan["time"] == pytest.approx(BOX.trigger.at_time, abs=0.011)
    assert replan["start"][4] == 1.0  # planned from the held object: only the drive is left
    assert sim.result.success, sim.result
    assert sim.result.collisions == 0 and sim.result.object_held
    # the latency was paid in sim time: the new plan began after the planner's wall time
    assert replan["resume_time"] - replan["time"] >= replan["planning_time_s"]


def not_found(scenario, index):
    return Replanned(Plan.not_found(), np.zeros((0, 5)), np.zeros(0, dtype=int),
                     refused="the start lies inside an (inflated) obstacle")


def test_a_failed_replan_stops_the_robot_and_fails_the_run() -> None:
    sim = simulate(ROBOT, scenario_with(BOX), PLAN, replan=not_found)
    assert sim.result.failure == "replan_failed" and not sim.result.success
    assert sim.result.collisions == 0  # it stood before the box instead of driving into it
    (replan,) = sim.result.replans
    assert not replan["found"] and replan["cost"] is None
    assert replan["refused"] == "the start lies inside an (inflated) obstacle"
    vx, vy, _ = sim.controller.base.twist(sim.data)
    assert np.hypot(vx, vy) < 0.03


def test_a_box_off_the_path_is_not_a_reason_to_replan() -> None:
    aside = AddObstacle(Trigger(at_time=3.0), min=(0.5, -0.9), max=(0.7, -0.7), height=0.3)
    sim = simulate(ROBOT, scenario_with(aside), PLAN, replan=not_found)
    assert sim.result.replans == [] and sim.result.success


def test_the_new_plan_starts_at_the_measured_state() -> None:
    seen = []

    def straight_on(scenario, index):
        s = scenario.start
        seen.append(scenario)
        plan = straight_grasp_plan(speed=0.08, goal_x=GOAL_X)
        plan.x = plan.x - plan.x[0] + s.x  # the same drive, from where the robot stands
        plan.y = plan.y - plan.y[0] + s.y
        return Replanned(plan, np.zeros((0, 5)), np.zeros(0, dtype=int))

    moved = MoveObject(Trigger(at_time=0.5), dx=0.0, dy=0.03)
    sim = simulate(ROBOT, scenario_with(moved), PLAN, replan=straight_on)
    (replan,) = sim.result.replans
    assert replan["reason"] == "object_moved"
    (scenario,) = seen
    # the planner saw the measured object and the measured base, not the planned ones
    np.testing.assert_allclose(scenario.object.position[:2], [1.2, 0.41], atol=2e-3)
    np.testing.assert_allclose([scenario.start.x, scenario.start.y], replan["start"][:2])
    assert replan["start"][0] > 0.0  # it had driven off before it stopped


class FakeTarget:
    footprint_radius = 0.2

    def __init__(self):
        self.base, self.ref, self.tau, self.plan_tau = (0.0, 0.0, 0.0, 0.1), (0.0, 0.0), 0.0, 0.0
        self.object, self.held, self.reaching_ = np.array([1.0, 0.5, 0.3]), False, False
        self.reaches = False  # the rest of the plan takes a moved object (never, here)

    def base_state(self):
        return self.base

    def reference_xy(self, t):
        return self.ref

    def plan_time(self, t):
        return t

    def planned_tau(self, t):
        return self.plan_tau

    def achieved_tau(self):
        return self.tau

    def reaching(self):
        return self.reaching_

    def object_position(self):
        return self.object

    def holding(self):
        return self.held

    def stopped(self, t):
        return abs(self.base[3]) <= 0.02

    def plan_reaches(self, obj, t):
        return self.reaches


def watcher(target):
    scenario = dataclasses.replace(table_scenario(object_xy=(1.0, 0.5)))
    obj = scenario.object
    scenario = dataclasses.replace(scenario, object=dataclasses.replace(
        obj, position=(1.0, 0.5, 0.3)))
    return Replanner(type("Inner", (), {"control_dt": 0.01})(), target, scenario, PLAN,
                     not_found, ReplanSettings())


def test_each_deviation_is_named() -> None:
    target = FakeTarget()
    w = watcher(target)
    assert w._deviation(1.0) is None
    target.object = np.array([1.0, 0.53, 0.3])
    assert w._deviation(1.0) == "object_moved"
    target.reaches = True  # a target whose plan still takes the object there: no replan
    assert w._deviation(1.0) is None
    target.reaches = False
    target.reaching_ = True  # the hand reaches in: the object is the hand's business now
    assert w._deviation(1.0) is None
    target.ref = (0.5, 0.0)
    assert w._deviation(1.0) == "tracking_error"
    target.ref, target.tau = (0.0, 0.0), 1.0
    assert w._deviation(2.0) is None  # the grasp just ended: give the fingers time
    assert w._deviation(2.7) == "grasp_failed"
    target.held = True
    assert w._deviation(2.8) is None
    # the plan's grasp ended and the hand never got there
    late = watcher(FakeTarget())
    late.target.plan_tau = 1.0
    assert late._deviation(5.0) is None and late._deviation(7.9) is None
    assert late._deviation(8.0) == "grasp_failed"


def test_the_recording_shows_the_event_and_the_replan(tmp_path) -> None:
    from test_recorder import read_entity

    from sim.recorder import RunRecorder
    from sim.rrd_inspect import inspect_recording

    rrd = tmp_path / "replan.rrd"
    with RunRecorder(rrd, "replan") as recorder:
        sim = simulate(ROBOT, scenario_with(BOX), PLAN, recorder,
                       replan=replan_function(0, iterations=300, attempts=2))
    assert sim.result.success, sim.result
    entities = inspect_recording(rrd)["entities"]
    for path in ("/events", "/replans", "/world/obstacle_event_0", "/replan/0/base_path",
                 "/replan/0/tree", "/signals/replan/count"):
        assert path in entities, path
    times, text = read_entity(rrd, "replans")["TextLog:text"]
    line = str(np.ravel(text[0])[0])
    assert "obstacle_on_path" in line and "planning" in line
    assert float(times[0]) == pytest.approx(sim.result.replans[0]["time"], abs=1e-6)


def test_a_slipped_object_is_planned_for_once_it_lies_still() -> None:
    from models.events import ObjectSlip

    def stand(scenario, index):  # a plan to stand where the robot is, watching
        s, t = scenario.start, np.array([0.0, 5.0])
        plan = Plan(t=t, x=np.full(2, s.x), y=np.full(2, s.y), theta=np.full(2, s.theta),
                    v=np.zeros(2), tau=np.zeros(2), primitive=["start", "hold"])
        return Replanned(plan, np.zeros((0, 5)), np.zeros(0, dtype=int))

    slip = ObjectSlip(Trigger(at_time=GRASPED_AT + 1.5), dx=0.0, dy=0.0, dz=-0.05)
    sim = simulate(ROBOT, scenario_with(slip), PLAN, replan=stand)
    first, *more = sim.result.replans
    assert first["reason"] == "grasp_failed" and first["start"][4] == 0.0
    # planned for where the fallen object came to rest, it is not seen to move again
    assert [r["reason"] for r in more] == []



def test_the_mobile_manipulators_target_stops_below_its_speed_and_replans_any_move() -> None:
    """Its own rule: a wheeled base may plan once it drives slower than stop_speed, and
    a moved object is never still taken by the rest of the plan."""
    import mujoco

    from sim.robots.mobile_manipulator_replan import STOP_SPEED, MobileManipulatorReplanTarget

    scenario = table_scenario(goal_x=GOAL_X)
    model = ROBOT.build_world(scenario).compile()
    data = mujoco.MjData(model)
    target = MobileManipulatorReplanTarget(model, data,
                                           ROBOT.controller(model, data, scenario, PLAN))
    mujoco.mj_forward(model, data)
    assert target.stopped(0.0)
    root = int(model.joint("base_free").dofadr[0])
    for speed, stopped in ((0.5 * STOP_SPEED, True), (-0.9 * STOP_SPEED, True),
                           (1.5 * STOP_SPEED, False), (-1.5 * STOP_SPEED, False)):
        data.qvel[root] = speed  # along x, the base's heading at the start
        mujoco.mj_forward(model, data)
        assert target.base_state()[3] == pytest.approx(speed, abs=1e-9)
        assert target.stopped(0.0) is stopped
    assert not target.plan_reaches(np.array(scenario.object.position) + (0.0, 0.05, 0.0), 0.0)
