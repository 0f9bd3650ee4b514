"""Disturbance campaigns: the disturbances drawn from the seed are the ones asked for,
the per-run function executes them, the table's rates and intervals are right, and a
campaign that cannot be set up is bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.events import AddObstacle, MoveObject, Push
from scenarios.campaign import (
    CampaignError,
    CampaignJob,
    campaign_events,
    format_campaign,
    run_campaign_job,
    summarise,
)
from scenarios.cli import main
from scenarios.schema import load_scenario
from scenarios.stats import wilson_interval
from sim.episodes.mm_hand_cases import TABLE, straight_grasp_plan, table_scenario

PLAN = straight_grasp_plan(speed=0.08, goal_x=2.6)
SCENE = table_scenario(goal_x=2.6)


@pytest.mark.parametrize("seed", range(5))
def test_a_moved_object_moves_by_the_magnitude_and_stays_on_its_table(seed: int) -> None:
    (move,) = campaign_events(SCENE, PLAN, "move_object", 0.08, seed)
    assert isinstance(move, MoveObject) and move.trigger.at_time == 0.0
    assert math.hypot(move.dx, move.dy) == pytest.approx(0.08)
    x, y, _ = SCENE.object.position
    half = SCENE.object.size[0] / 2
    assert TABLE.min[0] <= x + move.dx - half and x + move.dx + half <= TABLE.max[0]
    assert TABLE.min[1] <= y + move.dy - half and y + move.dy + half <= TABLE.max[1]
    assert campaign_events(SCENE, PLAN, "move_object", 0.08, seed) == (move,)  # seeded


def test_a_move_that_cannot_stay_on_the_table_is_refused() -> None:
    with pytest.raises(CampaignError, match="off its table"):
        campaign_events(SCENE, PLAN, "move_object", 0.5, 0)


@pytest.mark.parametrize("seed", range(3))
def test_an_added_box_lies_on_the_remaining_path(seed: int) -> None:
    (box,) = campaign_events(SCENE, PLAN, "add_obstacle", 0.2, seed)
    assert isinstance(box, AddObstacle)
    assert box.max[0] - box.min[0] == pytest.approx(0.2)
    t = box.trigger.at_time
    later = PLAN.t > t
    on_path = ((PLAN.x[later] >= box.min[0]) & (PLAN.x[later] <= box.max[0])
               & (PLAN.y[later] >= box.min[1]) & (PLAN.y[later] <= box.max[1]))
    assert on_path.any()
    i = int(np.searchsorted(PLAN.t, t))
    assert box.min[0] - PLAN.x[i] > 0.3  # it appears ahead of the robot, not on it
    assert PLAN.tau[i] == 1.0  # after the grasp: the remaining path is the drive on


def test_a_push_is_lateral_and_during_the_grasp() -> None:
    (push,) = campaign_events(SCENE, PLAN, "push", 4.0, 0)
    assert isinstance(push, Push)
    assert abs(push.impulse[0]) < 1e-9 and abs(push.impulse[1]) == pytest.approx(4.0)
    i = int(np.searchsorted(PLAN.t, push.trigger.at_time))
    assert 0.0 < PLAN.tau[i] < 1.0


def test_one_job_runs_its_disturbance_and_returns_a_result_file() -> None:
    job = CampaignJob(SCENE, 0, "move_object", 0.03, False, PLAN.to_dict())
    run = run_campaign_job(job)
    assert run["replan"] == "off" and run["magnitude"] == 0.03
    (event,) = run["result"]["execution"]["events"]
    assert event["kind"] == "move_object"
    assert run["result"]["execution"]["replans"] == []


def _run(magnitude, replan, success, failure=None, latency=None, done=10.0):
    replans = [] if latency is None else [{"planning_time_s": latency,
                                           "planning_cpu_s": latency / 2,
                                           "cost": 10.0 + latency, "old_plan_left_s": 10.0}]
    return {"seed": 0, "magnitude": magnitude, "replan": replan, "result": {"execution": {
        "success": success, "failure": failure, "completion_time_s": done if success else None,
        "replans": replans}}}


def test_the_table_counts_rates_failures_and_latency() -> None:
    runs = [_run(0.1, "on", True, latency=0.2), _run(0.1, "on", True, latency=0.4),
            _run(0.1, "on", False, "replan_failed", latency=1.0),
            _run(0.1, "off", False, "object_dropped"), _run(0.1, "off", True, done=12.0)]
    on, off = summarise("move_object", runs)
    assert (on["replan"], on["runs"], on["success_rate"]) == ("on", 3, pytest.approx(2 / 3))
    assert on["failures"] == {"replan_failed": 1} and on["median_replan_latency_s"] == 0.4
    assert on["median_replan_cpu_s"] == 0.2
    # the new plans against what the replaced ones had left: 0.2, 0.4 and 1.0 s longer
    assert on["mean_replan_extra_s"] == pytest.approx(1.6 / 3)
    assert off["mean_replan_extra_s"] is None
    assert on["success_ci"] == list(wilson_interval(2, 3))
    assert off["mean_completion_time_s"] == 12.0 and off["replans"] == 0
    text = format_campaign({"scenario": "s", "disturbance": "move_object", "rows": [on, off]})
    assert "replan_failed x1" in text and "object_dropped x1" in text


@pytest.mark.parametrize("argv, message", [
    (["--disturb", "earthquake", "--magnitudes", "0.1"], "--disturb"),
    (["--disturb", "move_object", "--magnitudes", "a,b"], "--magnitudes"),
    (["--disturb", "move_object", "--magnitudes", "-0.1"], "positive"),
    (["--disturb", "move_object", "--magnitudes", "0.30"], "off its table"),
])
def test_a_campaign_that_cannot_be_set_up_exits_2(argv, message, capsys, tmp_path) -> None:
    out = tmp_path / "table.json"
    code = main(["campaign", "mm_table_grasp", "--seeds", "1", "--out", str(out), *argv])
    assert code == 2 and message in capsys.readouterr().err
    assert not out.exists()


def test_the_bundled_table_fits_the_smaller_moves() -> None:
    scenario = load_scenario("mm_table_grasp")
    for m in (0.05, 0.10):
        campaign_events(scenario, PLAN, "move_object", m, 0)


def test_a_bad_campaign_check_names_its_key(tmp_path) -> None:
    from scenarios.regression import load_campaign_checks
    from scenarios.schema import ScenarioError

    path = tmp_path / "regression.toml"
    path.write_text('[[campaign]]\nscenario = "mm_table_grasp"\ndisturb = "flood"\n'
                    'magnitude = 0.1\nseeds = 2\nmin_success_rate = 0.5\n')
    with pytest.raises(ScenarioError) as err:
        load_campaign_checks(path)
    assert err.value.key == "campaign[0].disturb"


def test_a_whole_campaign_in_process_plans_each_seed_once_and_fills_the_table() -> None:
    import dataclasses

    from models.scene import PlannerSettings
    from scenarios.campaign import run_campaign

    scene = dataclasses.replace(SCENE, planner=PlannerSettings(max_iterations=60))
    table = run_campaign(scene, "move_object", [0.02, 0.03], [0], replan="off",
                         progress=False)
    assert table["disturbance"] == "move_object" and len(table["runs"]) == 2
    assert [r["magnitude"] for r in table["rows"]] == [0.02, 0.03]
    plans = {str(r["result"]["plan"]) for r in table["runs"]}
    assert len(plans) == 1  # one plan for the seed, run under each magnitude
    for run in table["runs"]:
        ex = run["result"]["execution"]
        assert ex["failure"] == "no_plan" or ex["events"][0]["kind"] == "move_object"
