"""Batches: seeds run in worker processes and come back as success-rate rows; every
finished run is in the run log at once, a batch started again resumes, and a run that
raises is a failure row, not a lost batch."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from scenarios.batch import (
    batch_jobs,
    format_run_errors,
    format_table,
    run_batch,
    run_log_path,
)
from scenarios.cli import main
from scenarios.runlog import RunLog
from scenarios.schema import load_scenario

TINY = Path(__file__).parent / "data" / "tiny_drive.toml"
ROOT = Path(__file__).resolve().parents[2]


def test_two_seeds_two_workers():
    table = run_batch([load_scenario("mm_table_grasp")], seeds=range(2), workers=2,
                      progress=False)
    (row,) = table["rows"]
    assert row["runs"] == 2 and len(table["runs"]) == 2
    assert {r["seed"] for r in table["runs"]} == {0, 1}
    successes = sum(r["execution"]["success"] for r in table["runs"])
    assert row["success_rate"] == successes / 2
    failures = sum(row["failures"].values())
    assert failures == 2 - successes
    lo, hi = row["success_ci"]
    assert 0.0 <= lo <= row["success_rate"] <= hi <= 1.0 and hi - lo > 0.3
    text = format_table(table)
    assert "mm_table_grasp" in text and "parallel" in text


def test_batch_cli_writes_the_table_and_the_run_log_beside_it(tmp_path, capsys):
    out = tmp_path / "table.json"
    code = main(["batch", "mm_table_grasp", "--seeds", "1", "--out", str(out)])
    table = json.loads(out.read_text())
    assert code == (0 if table["rows"][0]["success_rate"] == 1.0 else 1)
    assert "success" in capsys.readouterr().out
    (line,) = (tmp_path / "table.runs.jsonl").read_text().splitlines()
    assert json.loads(line)["seed"] == 0 and json.loads(line) == table["runs"][0]


def test_batch_rejects_zero_seeds(capsys):
    assert main(["batch", "mm_table_grasp", "--seeds", "0"]) == 2
    assert "--seeds" in capsys.readouterr().err


def test_address_without_ray_backend_is_bad_input(tmp_path, capsys):
    out = tmp_path / "sub" / "table.json"
    assert main(["batch", str(TINY), "--seeds", "1", "--address", "auto",
                 "--out", str(out)]) == 2
    assert "--address" in capsys.readouterr().err
    assert not (tmp_path / "sub").exists()


def test_unwritable_plot_path_is_refused_before_any_run(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    out = tmp_path / "table.json"
    assert main(["batch", str(TINY), "--seeds", "1", "--out", str(out),
                 "--plot", str(tmp_path / "file" / "plot.png")]) == 2
    assert "plot.png" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "table.runs.jsonl").exists()


def test_jobs_are_unique_and_in_table_order():
    tiny = load_scenario(TINY)
    jobs = batch_jobs([tiny, tiny], range(2), mode="both")
    assert [(j.mode, j.seed) for j in jobs] == [("parallel", 0), ("parallel", 1),
                                               ("sequential", 0), ("sequential", 1)]
    changed = dataclasses.replace(tiny, goal=dataclasses.replace(tiny.goal, x=0.7))
    assert batch_jobs([changed], [0])[0].digest != jobs[0].digest


def test_run_log_path_sits_beside_the_table(tmp_path):
    tiny = load_scenario(TINY)
    assert run_log_path(tmp_path / "t.json", [tiny]) == tmp_path / "t.runs.jsonl"
    default = run_log_path(None, [tiny])
    assert default.parent == Path("logs") and default == run_log_path(None, [tiny])
    assert run_log_path(None, [tiny], "both") != default


def test_resume_skips_logged_runs_and_ignores_a_line_cut_short(tmp_path):
    tiny = load_scenario(TINY)
    log = tmp_path / "runs.jsonl"
    first = run_batch([tiny], range(2), progress=False, run_log=log)
    assert first["resumed"] == 0
    lines = log.read_text().splitlines()
    assert len(lines) == 2
    # as if killed during the second run's write: one whole row and half of one
    log.write_text(lines[0] + "\n" + lines[1][: len(lines[1]) // 2])
    again = run_batch([tiny], range(3), progress=False, run_log=log)
    assert again["resumed"] == 1
    rows = list(RunLog(log).read().values())
    assert sorted(r["seed"] for r in rows) == [0, 1, 2]
    assert [r["seed"] for r in again["runs"]] == [0, 1, 2]
    assert again["runs"][0] == first["runs"][0]  # read back, not run again
    # the same plan on the re-run: seeded runs reproduce
    assert again["runs"][1]["plan"]["cost"] == first["runs"][1]["plan"]["cost"]
    third = run_batch([tiny], range(3), progress=False, run_log=log)
    assert third["resumed"] == 3 and third["runs"] == again["runs"]


def test_a_run_that_raises_is_a_failure_row(tmp_path):
    tiny = load_scenario(TINY)
    # built in Python past the loader's checks; planning refuses it in the worker
    broken = dataclasses.replace(tiny, name="broken", workspace=dataclasses.replace(
        tiny.workspace, x=(1.0, -1.0)))
    for workers in (1, 2):
        table = run_batch([broken, tiny], range(1), workers=workers, progress=False,
                          run_log=tmp_path / f"runs{workers}.jsonl")
        bad, good = table["runs"]
        assert bad["execution"] == {"success": False, "failure": "error"}
        assert bad["plan"] is None and "ScenarioError" in bad["error"]
        assert "Traceback" in bad["traceback"]
        assert good["execution"]["success"]
        rows = {r["scenario"]: r for r in table["rows"]}
        assert rows["broken"]["failures"] == {"error": 1}
        assert rows["broken"]["success_rate"] == 0.0 == rows["broken"]["plan_found_rate"]
        assert len((tmp_path / f"runs{workers}.jsonl").read_text().splitlines()) == 2
        (message,) = format_run_errors(table).splitlines()
        assert message.startswith("broken [parallel, seed 0]: error: ScenarioError")


def test_killed_batch_resumes_without_redoing_finished_runs(tmp_path):
    """SIGKILL the CLI once the first run is logged; the second start only runs the rest."""
    out = tmp_path / "table.json"
    log = tmp_path / "table.runs.jsonl"
    cmd = [sys.executable, "-m", "scenarios", "batch", str(TINY), "--seeds", "5",
           "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not (log.exists() and log.read_text().count("\n") >= 1):
        assert proc.poll() is None, "the batch ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not out.exists()
    logged = log.read_text().count("\n")
    assert 1 <= logged < 5
    done = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"({logged} resumed)" in done.stderr
    lines = log.read_text().splitlines()
    assert len(lines) == 5  # nothing run twice
    assert sorted(json.loads(line)["seed"] for line in lines) == [0, 1, 2, 3, 4]
    assert json.loads(out.read_text())["rows"][0]["runs"] == 5
