"""A robot defined outside the stack (tests/sim/point_mass_robot.py) runs end to end:
registered once, planned, executed in MuJoCo by the one run loop, judged, recorded."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
from point_mass_robot import MASS, NAME, POINT_MASS, ROOT

from scenarios.cli import main
from scenarios.problem import plan_scenario
from scenarios.schema import ScenarioError, load_scenario
from sim.disturbances import Impulse
from sim.execution import execute_plan
from sim.robot import get_robot, register, robot_names, unregister
from sim.rrd_inspect import inspect_recording

SCENARIO = textwrap.dedent(f"""
    name = "puck_around_a_box"
    robot = "{NAME}"
    [workspace]
    x = [-0.5, 3.0]
    y = [-1.0, 1.0]
    [start]
    x = 0.0
    y = 0.0
    [goal]
    x = 2.5
    y = 0.0
    tau = 0.0
    tolerance = 0.10
    [[obstacles]]
    min = [1.0, -0.3]
    max = [1.4, 0.3]
    height = 0.4
    [planner]
    max_iterations = 600
    """)


@pytest.fixture
def puck(tmp_path: Path):
    register(POINT_MASS)
    path = tmp_path / "puck.toml"
    path.write_text(SCENARIO)
    yield path
    unregister(NAME)


def test_an_unregistered_robot_is_bad_input(tmp_path: Path) -> None:
    path = tmp_path / "puck.toml"
    path.write_text(SCENARIO)
    assert NAME not in robot_names()
    with pytest.raises(ScenarioError, match="robot"):
        load_scenario(path)


def test_cli_runs_a_registered_third_robot_end_to_end(puck: Path, tmp_path: Path) -> None:
    out, rrd = tmp_path / "result.json", tmp_path / "puck.rrd"
    assert main(["run", str(puck), "--seed", "0", "--out", str(out), "--rrd", str(rrd)]) == 0
    result = json.loads(out.read_text())
    assert result["robot"] == NAME and result["plan"]["found"]
    ex = result["execution"]
    assert ex["success"] and ex["collisions"] == 0 and ex["goal_error_m"] <= 0.10
    # the plan went round the box, and the puck followed it in the physics
    assert 0.0 < ex["completion_time_s"] < ex["sim_time_s"]
    entities = " ".join(inspect_recording(rrd)["entities"])
    assert f"robot/{ROOT}" in entities and "puck/tracking_error" in entities


def test_an_impulse_event_changes_the_measured_velocity_by_p_over_m(puck: Path) -> None:
    scenario = load_scenario(puck)
    plan, _ = plan_scenario(scenario, seed=0)
    speeds = []

    class Probe:
        def frame(self, t, poses, scalars):
            speeds.append((t, scalars["puck/vy"]))

    quiet = execute_plan(scenario, plan, Probe())
    quiet_speeds = dict(speeds)
    speeds.clear()
    push = Impulse(at_time=2.0, body=ROOT, impulse=(0.0, 1.0, 0.0))  # 0.5 m/s sideways
    pushed = execute_plan(scenario, plan, Probe(), events=[push])
    first_after = min(t for t, _ in speeds if t > 2.0)
    # the velocity along the impulse (the speed alone depends on where the puck heads)
    jump = dict(speeds)[first_after] - quiet_speeds[first_after]
    assert jump > 0.5 * 1.0 / MASS  # the controller has only begun to brake it
    assert quiet.success and pushed.success  # ... and it recovers to the goal
    assert pushed.completion_time_s >= quiet.completion_time_s - 1e-9
    assert quiet.events == [] and pushed.events == [
        {"time": pytest.approx(2.0), "kind": "push", "body": ROOT, "impulse": [0.0, 1.0, 0.0]}]


def test_the_registry_names_the_known_robots() -> None:
    assert {"mobile_manipulator", "humanoid"} <= set(robot_names())
    with pytest.raises(KeyError, match="known"):
        get_robot("no_such_robot")
    assert np.isfinite(get_robot("mobile_manipulator").locomotion().footprint_radius)
