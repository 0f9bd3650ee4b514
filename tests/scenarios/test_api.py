"""The Python API for scenario scripts, and the two example scripts built on it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from scenarios import api
from scenarios.schema import SCENARIO_DIR

EXAMPLES = SCENARIO_DIR / "examples"


def _example(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_scenario_built_in_code_equals_the_same_file_loaded() -> None:
    built = _example("build_room").room(iterations=2000)
    loaded = api.load("mm_table_grasp")
    assert (built.workspace, built.start, built.goal, built.object, built.obstacles) == (
        loaded.workspace, loaded.start, loaded.goal, loaded.object, loaded.obstacles)
    assert built.support == built.obstacles[1]


def test_a_scenario_built_in_code_is_validated_like_a_file() -> None:
    with pytest.raises(api.ScenarioError, match="'start'.*outside the workspace"):
        api.scenario(name="bad", robot="mobile_manipulator",
                     workspace=api.Workspace((0.0, 1.0), (0.0, 1.0)),
                     start=api.Start(2.0, 0.5), goal=api.Goal(0.5, 0.5, tau=0.0))
    with pytest.raises(api.ScenarioError, match="robot"):
        api.scenario(name="bad", robot="unicorn", workspace=api.Workspace((0.0, 1.0), (0.0, 1.0)),
                     start=api.Start(0.2, 0.5), goal=api.Goal(0.8, 0.5, tau=0.0))


def test_plan_and_run_give_typed_results_matching_the_result_file(tmp_path: Path) -> None:
    scenario = api.scenario(name="open_floor", robot="mobile_manipulator",
                            workspace=api.Workspace((-0.5, 2.0), (-1.0, 1.0)),
                            start=api.Start(0.0, 0.0), goal=api.Goal(1.2, 0.0, tau=0.0),
                            planner=api.PlannerSettings(max_iterations=300))
    planned = api.plan(scenario, seed=3)
    assert planned.found and planned.seed == 3 and planned.plan.cost > 0
    result = api.run(scenario, seed=3)
    assert result.plan.cost == planned.plan.cost  # same scenario + seed -> same plan
    d = result.to_dict()
    assert d["execution"]["success"] == result.success is True
    assert d["robot"] == "mobile_manipulator" and d["seed"] == 3 and d["rrd"] is None
    ex = result.execution
    assert 0.0 < ex.completion_time_s < ex.sim_time_s


def test_build_room_example_runs_headless_and_succeeds(capsys) -> None:
    assert _example("build_room").main(["--iterations", "800"]) == 0
    out = capsys.readouterr().out
    assert "scripted_room [seed 0]: SUCCESS" in out


def test_sweep_example_prints_one_row_per_value(capsys) -> None:
    assert _example("sweep").main(["--offsets", "0.33,0.45", "--seeds", "1",
                                   "--iterations", "600"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].split()[:2] == ["object", "y"] and len(lines) == 3
    rows = [line.split() for line in lines[1:]]
    assert [float(r[0]) for r in rows] == [0.33, 0.45]
    assert all(r[2] == "100%" for r in rows)
