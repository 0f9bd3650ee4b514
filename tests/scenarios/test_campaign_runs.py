"""Campaign runs on the batch's backends and run log: every finished run is logged as it
ends, a campaign started again runs only what the log lacks, a run that raises or whose
worker dies is a failure row, and another backend gives the same table."""

from __future__ import annotations

import dataclasses
import json
import os
import signal

import pytest
from test_backends import without_timings

from models.scene import PlannerSettings
from scenarios.backends import LocalBackend, RayBackend
from scenarios.campaign import (
    CampaignJob,
    campaign_key,
    campaign_log_path,
    run_campaign,
    run_campaign_job,
)
from scenarios.cli import main
from scenarios.runlog import RunLog
from sim.episodes.mm_hand_cases import table_scenario

SCENE = dataclasses.replace(table_scenario(goal_x=2.6), name="campaign_runs",
                            planner=PlannerSettings(max_iterations=60))


def must_not_run(job: CampaignJob) -> dict:
    raise AssertionError(f"seed {job.seed} magnitude {job.magnitude} ran again")


def raise_on_seed_1(job: CampaignJob) -> dict:
    if job.seed == 1:
        raise RuntimeError("a bug in the run")
    return run_campaign_job(job)


def die_on_seed_1(job: CampaignJob) -> dict:
    if job.seed == 1:
        os.kill(os.getpid(), signal.SIGKILL)  # as the kernel's OOM killer would
    return run_campaign_job(job)


def test_resume_runs_only_what_the_log_lacks_and_ignores_a_line_cut_short(tmp_path):
    log = tmp_path / "runs.jsonl"
    first = run_campaign(SCENE, "move_object", [0.02, 0.03], [0, 1], replan="off",
                         progress=False, run_log=log)
    assert first["resumed"] == 0 and len(first["runs"]) == 4
    lines = log.read_text().splitlines()
    assert len(lines) == 4
    assert {campaign_key(json.loads(line)) for line in lines} == {
        campaign_key(r) for r in first["runs"]}
    # as if killed while writing the last run: three whole rows and half of one
    log.write_text("\n".join(lines[:3]) + "\n" + lines[3][: len(lines[3]) // 2])
    again = run_campaign(SCENE, "move_object", [0.02, 0.03], [0, 1], replan="off",
                         progress=False, run_log=log)
    assert again["resumed"] == 3
    assert len(RunLog(log, key=campaign_key).read()) == 4
    assert without_timings(again["runs"]) == without_timings(first["runs"])  # same plans
    assert again["rows"] == first["rows"]
    third = run_campaign(SCENE, "move_object", [0.02, 0.03], [0, 1], replan="off",
                         progress=False, run_log=log, run_job=must_not_run)
    assert third["resumed"] == 4 and third["runs"] == again["runs"]
    # another magnitude is another run: only it runs
    more = run_campaign(SCENE, "move_object", [0.03, 0.04], [0], replan="off",
                        progress=False, run_log=log)
    assert more["resumed"] == 1 and [r["magnitude"] for r in more["runs"]] == [0.03, 0.04]


def test_a_resumed_campaign_plans_only_the_seeds_with_runs_left(tmp_path, monkeypatch):
    """Planning is most of a short campaign's time: a seed whose runs are all in the log
    is not planned again (no planner, no clocks here: the plans and runs are fakes)."""
    import scenarios.campaign as campaign
    from planner.plan import Plan

    planned: list[int] = []

    def fake_plan(job):
        planned.append(job[1])
        return Plan.not_found().to_dict()

    def fake_run(job: CampaignJob) -> dict:
        execution = {"success": True, "failure": None, "completion_time_s": 1.0, "replans": []}
        return {"seed": job.seed, "magnitude": job.magnitude,
                "replan": "on" if job.replan else "off", "result": {"execution": execution}}

    monkeypatch.setattr(campaign, "_plan_seed_job", fake_plan)
    log = tmp_path / "runs.jsonl"

    def again(run_job=fake_run):
        planned.clear()
        return run_campaign(SCENE, "move_object", [0.02, 0.03], [0, 1, 2], replan="both",
                            progress=False, run_log=log, run_job=run_job)

    assert again()["resumed"] == 0 and planned == [0, 1, 2]
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(rows) == 12
    # killed part way: seed 0's runs all logged, seed 1's none, seed 2's but one
    kept = [r for r in rows if r["seed"] == 0] + [
        r for r in rows if r["seed"] == 2 and (r["magnitude"], r["replan"]) != (0.03, "off")]
    log.write_text("".join(json.dumps(r) + "\n" for r in kept))
    table = again()
    assert planned == [1, 2] and table["resumed"] == 7 and len(table["runs"]) == 12
    table = again(run_job=must_not_run)
    assert planned == [] and table["resumed"] == 12


@pytest.mark.parametrize("workers", [1, 2])
def test_a_run_that_raises_is_a_failure_row_and_the_rest_go_on(tmp_path, workers):
    log = tmp_path / "runs.jsonl"
    table = run_campaign(SCENE, "move_object", [0.02], [0, 1], replan="off", progress=False,
                         run_job=raise_on_seed_1, workers=workers, run_log=log)
    good, bad = table["runs"]
    assert bad["result"]["execution"]["failure"] == "error"
    assert "RuntimeError: a bug in the run" in bad["error"] and "Traceback" in bad["traceback"]
    assert good["result"]["execution"]["failure"] != "error"
    (row,) = table["rows"]
    assert row["failures"].get("error") == 1 and row["runs"] == 2
    assert len(log.read_text().splitlines()) == 2


def test_a_dead_worker_costs_only_its_own_run(tmp_path):
    table = run_campaign(SCENE, "move_object", [0.02], [0, 1], replan="off", progress=False,
                         run_job=die_on_seed_1, backend=LocalBackend(workers=2))
    good, dead = table["runs"]
    assert dead["result"]["execution"]["failure"] == "worker_died"
    assert "SIGKILL" in dead["error"]
    assert good["result"]["execution"]["failure"] != "worker_died"


def test_local_processes_give_the_same_table_as_this_process(tmp_path):
    # without replanning: a replan's latency is wall time, which differs run to run
    here = run_campaign(SCENE, "move_object", [0.02], [0], replan="off", progress=False)
    there = run_campaign(SCENE, "move_object", [0.02], [0], replan="off", progress=False,
                         backend=LocalBackend(workers=2))
    assert without_timings(there["runs"]) == without_timings(here["runs"])


@pytest.mark.slow
def test_ray_gives_the_same_table_as_local(tmp_path):
    pytest.importorskip("ray")
    local = run_campaign(SCENE, "move_object", [0.02, 0.03], [0], replan="off",
                         progress=False, backend=LocalBackend(workers=2))
    ray_table = run_campaign(SCENE, "move_object", [0.02, 0.03], [0], replan="off",
                             progress=False, backend=RayBackend(workers=2),
                             run_log=tmp_path / "ray.jsonl")
    assert without_timings(ray_table["runs"]) == without_timings(local["runs"])
    assert len((tmp_path / "ray.jsonl").read_text().splitlines()) == 2


def test_the_run_log_sits_beside_the_table(tmp_path):
    assert campaign_log_path(tmp_path / "t.json", SCENE, "push") == tmp_path / "t.runs.jsonl"
    default = campaign_log_path(None, SCENE, "push")
    assert default.parent.name == "logs" and default == campaign_log_path(None, SCENE, "push")
    assert campaign_log_path(None, SCENE, "move_object") != default


def test_the_cli_logs_runs_beside_the_table_and_resumes(tmp_path, capsys):
    out = tmp_path / "table.json"
    argv = ["campaign", "mm_table_grasp", "--disturb", "move_object", "--magnitudes",
            "0.02", "--seeds", "1", "--replan", "off", "--out", str(out)]
    assert main(argv) == 0
    table = json.loads(out.read_text())
    (line,) = (tmp_path / "table.runs.jsonl").read_text().splitlines()
    assert json.loads(line) == table["runs"][0]
    capsys.readouterr()
    assert main(argv) == 0
    assert "(1 resumed)" in capsys.readouterr().err
    assert json.loads(out.read_text())["runs"] == table["runs"]


def test_an_address_without_the_ray_backend_is_bad_input(tmp_path, capsys):
    out = tmp_path / "table.json"
    code = main(["campaign", "mm_table_grasp", "--disturb", "move_object", "--magnitudes",
                 "0.02", "--seeds", "1", "--address", "auto", "--out", str(out)])
    assert code == 2 and "--address" in capsys.readouterr().err
    assert not out.exists()
