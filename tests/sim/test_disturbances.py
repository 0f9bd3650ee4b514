"""Each declared disturbance, applied by the run loop in real MuJoCo, changes the world
the way it says, fires once at its trigger, and lands in the result."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from models.events import AddObstacle, MoveObject, ObjectSlip, Push, Trigger
from models.world import EVENT_BOX_PREFIX, PARKED_Z
from sim.disturbances import scenario_disturbances
from sim.episodes.mm_hand_cases import straight_grasp_plan, table_scenario
from sim.execution import simulate
from sim.robots.mobile_manipulator import ROBOT

PLAN = straight_grasp_plan(speed=0.08)


def run(*events, plan=PLAN, **scene):
    scenario = dataclasses.replace(table_scenario(**scene), events=tuple(events))
    return simulate(ROBOT, scenario, plan)


def test_move_object_displaces_it_once_at_its_time() -> None:
    sim = run(MoveObject(Trigger(at_time=1.0), dx=0.03, dy=0.02, dyaw=0.3))
    (record,) = sim.result.events
    assert record["kind"] == "move_object" and abs(record["time"] - 1.0) < 0.011
    start = np.array(table_scenario().object.position)
    np.testing.assert_allclose(record["object"], start + [0.03, 0.02, 0.0], atol=1e-3)
    # the arm re-targets the measured object: it is taken where it now is
    assert sim.result.success, sim.result
    assert sim.result.object_held


def test_near_object_fires_when_the_robot_comes_close() -> None:
    sim = run(MoveObject(Trigger(near_object=0.6), dx=0.0, dy=0.02))
    (record,) = sim.result.events
    assert 0.55 < record["distance"] <= 0.6  # the first tick within reach, not later
    assert record["time"] > 5.0


def test_push_changes_the_robots_momentum_by_the_impulse() -> None:
    scenario = dataclasses.replace(
        table_scenario(), events=(Push(Trigger(at_time=0.0), impulse=(0.0, 3.0, 0.0)),))
    model = ROBOT.build_world(scenario).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    (push,) = scenario_disturbances(scenario.events, model, ROBOT.root_body)
    root = model.body(ROBOT.root_body).id
    mass = model.body_subtreemass[root]

    def momentum() -> np.ndarray:
        mujoco.mj_subtreeVel(model, data)
        return mass * data.subtree_linvel[root].copy()

    before = momentum()
    record = push.apply(model, data)
    np.testing.assert_allclose(momentum() - before, [0.0, 3.0, 0.0], atol=1e-6)
    assert record["impulse"] == [0.0, 3.0, 0.0]


def test_a_pushed_run_records_the_push_and_recovers() -> None:
    sim = run(Push(Trigger(at_time=3.0), impulse=(0.0, 2.0, 0.0)))
    assert [e["kind"] for e in sim.result.events] == ["push"]
    assert sim.result.success, sim.result


def test_an_added_obstacle_stays_away_until_it_appears_then_blocks_the_path() -> None:
    box = AddObstacle(Trigger(at_time=2.0), min=(1.55, -0.1), max=(1.75, 0.25), height=0.4)
    scenario = dataclasses.replace(table_scenario(), events=(box,))
    model = ROBOT.build_world(scenario).compile()
    geom = model.geom(f"{EVENT_BOX_PREFIX}0").id
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert model.geom_contype[geom] == 0 and data.geom_xpos[geom][2] < PARKED_Z / 2
    sim = simulate(ROBOT, scenario, PLAN, model=model)
    (record,) = sim.result.events
    assert record["kind"] == "add_obstacle" and abs(record["time"] - 2.0) < 0.011
    np.testing.assert_allclose(sim.data.geom_xpos[geom], [1.65, 0.075, 0.2], atol=1e-9)
    # driven blind into it: the physics saw the hit
    assert sim.result.failure == "collision" and sim.result.collisions >= 1


def test_object_slip_moves_the_held_object_in_the_hand_frame() -> None:
    slip_at = float(PLAN.t[np.argmax(PLAN.tau >= 1.0)]) + 2.5
    sim = run(ObjectSlip(Trigger(at_time=slip_at), dx=0.0, dy=0.0, dz=0.008))
    (record,) = sim.result.events
    assert record["hand"] == "hand"
    start = np.array(table_scenario().object.position)
    moved = np.array(record["object"]) - start
    assert moved[2] > 0.02  # it was lifted before it slipped
    assert sim.result.events[0]["time"] == pytest.approx(slip_at, abs=0.011)


def test_the_slip_is_the_given_distance_in_the_hand_frame() -> None:
    slip = ObjectSlip(Trigger(at_time=0.0), dx=0.0, dy=0.01, dz=-0.02)
    scenario = dataclasses.replace(table_scenario(), events=(slip,))
    model = ROBOT.build_world(scenario).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    (applier,) = scenario_disturbances(scenario.events, model, ROBOT.root_body, ROBOT.hands)
    hand = model.body("hand").id
    expected = data.xpos[model.body("object").id] + data.xmat[hand].reshape(3, 3) @ [0, 0.01, -0.02]
    record = applier.apply(model, data)
    np.testing.assert_allclose(record["object"], expected, atol=1e-9)


def _welded_pair() -> mujoco.MjModel:
    """A fixed "hand" and a free "object" 0.1 m below it, welded together (active)."""
    spec = mujoco.MjSpec()
    hand = spec.worldbody.add_body(name="hand", pos=[0.0, 0.0, 1.0], quat=[0.9239, 0, 0, 0.3827])
    hand.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], contype=0, conaffinity=0)
    obj = spec.worldbody.add_body(name="object", pos=[0.0, 0.0, 0.9])
    obj.add_freejoint()
    obj.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03] * 3, mass=0.2, contype=0,
                 conaffinity=0)
    weld = spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                             name1="hand", name2="object")
    # anchor, the object's pose in the hand's frame (turned back by the hand's 45 degrees),
    # torque scale
    weld.data[:11] = [0.0, 0.0, 0.0, 0.0, 0.0, -0.1, 0.9239, 0.0, 0.0, -0.3827, 1.0]
    return spec.compile()


def test_a_slip_moves_the_weld_that_holds_the_object_with_it() -> None:
    """A welded grasp (the G1's) holds the object where it slipped to instead of pulling
    it straight back to where it was welded."""
    model = _welded_pair()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    hand, obj = model.body("hand").id, model.body("object").id
    slip = ObjectSlip(Trigger(at_time=0.0), dx=0.01, dy=0.0, dz=-0.02)
    (applier,) = scenario_disturbances((slip,), model, "hand", ("hand",))
    expected = data.xpos[obj] + data.xmat[hand].reshape(3, 3) @ [0.01, 0.0, -0.02]
    record = applier.apply(model, data)
    assert record["welds_moved"] == 1
    np.testing.assert_allclose(record["object"], expected, atol=1e-9)
    for _ in range(500):  # 1 s: the weld holds it there, under gravity
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(data.xpos[obj], expected, atol=2e-3)
    # without the weld's pose moved, the same slip is undone by the constraint
    model = _welded_pair()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    start = data.xpos[obj].copy()
    data.qpos[:3] += data.xmat[hand].reshape(3, 3) @ [0.01, 0.0, -0.02]
    for _ in range(500):
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(data.xpos[obj], start, atol=2e-3)
