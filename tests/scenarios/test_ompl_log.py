"""Our OMPL benchmark logs are read by OMPL's own `ompl_benchmark_statistics` script into
the SQLite database Planner Arena uses: the runs, planners and costs come back."""

import importlib.util
import json
import math
import os
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from scenarios.cli import main
from scenarios.ompl_log import STATUS, Experiment, PlannerRuns, write_benchmark_log

pytest.importorskip("ompl")  # the `bench` extra, which `make test` installs

TINY = Path(__file__).parent / "data" / "tiny_drive.toml"
BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "planner_vs_ompl.py"


def ompl_database(log: Path) -> sqlite3.Connection:
    """Run OMPL's script on the log, as a Planner Arena user would, and open its result."""
    script = shutil.which("ompl_benchmark_statistics", path=str(Path(sys.executable).parent))
    assert script, "the ompl package installs ompl_benchmark_statistics beside python"
    db = log.with_suffix(".db")
    subprocess.run([script, "-d", str(db), str(log)], check=True, capture_output=True)
    return sqlite3.connect(db)


def test_a_log_written_by_hand_round_trips_through_ompl(tmp_path):
    log = tmp_path / "bench.log"
    fast = PlannerRuns("fast_planner", settings={"range": 0.5}, runs=[
        {"time": 0.25, "solved": True, "status": "Exact solution", "best cost": 3.5,
         "iterations": 120, "note": "first; run",
         "progress": [{"time": 0.1, "best cost": 4.0, "iterations": 40},
                      {"time": 0.2, "best cost": 3.5, "iterations": 90}]},
        {"time": 1.0, "solved": False, "status": "Timeout", "best cost": math.inf,
         "iterations": 500, "note": None, "progress": []},
    ])
    slow = PlannerRuns("slow planner", runs=[
        {"time": 0.75, "solved": True, "status": "Exact solution", "best cost": 5.25,
         "iterations": 30}])
    write_benchmark_log(log, Experiment(name="hand made", setup="a 2-D room\n<<<| not a tag",
                                        time_limit_s=1.0, seed=7, total_time_s=2.0,
                                        properties={"rooms": 1}),
                        [fast, slow], enums={"status": STATUS})
    db = ompl_database(log)
    (exp,) = db.execute("SELECT name, timelimit, runcount, seed, version, rooms "
                        "FROM experiments").fetchall()
    assert exp == ("hand_made", 1.0, 2, "7", "locoman 0.1.0", 1)
    planners = dict(db.execute("SELECT name, id FROM plannerConfigs").fetchall())
    assert set(planners) == {"fast_planner", "slow planner"}
    runs = db.execute("SELECT plannerid, time, solved, status, best_cost, iterations, note "
                      "FROM runs ORDER BY id").fetchall()
    assert runs == [(planners["fast_planner"], 0.25, 1, 6, 3.5, 120, "first, run"),
                    (planners["fast_planner"], 1.0, 0, 4, None, 500, None),
                    (planners["slow planner"], 0.75, 1, 6, 5.25, 30, None)]
    progress = db.execute("SELECT time, best_cost, iterations FROM progress "
                          "ORDER BY time").fetchall()
    assert progress == [(0.1, 4.0, 40), (0.2, 3.5, 90)]
    status = dict(db.execute("SELECT value, description FROM enums WHERE name='status'"))
    assert status[6] == "Exact solution" and status[4] == "Timeout"


def test_batch_ompl_log_and_plot(tmp_path):
    out, log, png = tmp_path / "table.json", tmp_path / "batch.log", tmp_path / "batch.png"
    main(["batch", str(TINY), "--seeds", "2", "--mode", "both", "--out", str(out),
          "--ompl-log", str(log), "--plot", str(png)])
    table = json.loads(out.read_text())
    db = ompl_database(log)
    assert db.execute("SELECT name, runcount FROM experiments").fetchall() == [
        ("tiny_drive", 2)]
    names = dict(db.execute("SELECT id, name FROM plannerConfigs").fetchall())
    assert sorted(names.values()) == ["PSearchStar_parallel", "PSearchStar_sequential"]
    runs = db.execute("SELECT plannerid, seed, best_cost, iterations, execution_success, "
                      "execution_failure FROM runs").fetchall()
    assert len(runs) == len(table["runs"]) == 4
    expected = {(r["mode"], r["seed"]): r for r in table["runs"]}
    for planner, seed, cost, iterations, success, failure in runs:
        r = expected[names[planner].removeprefix("PSearchStar_"), seed]
        assert cost == pytest.approx(r["plan"]["cost"], rel=1e-12)
        assert iterations == r["plan"]["iterations"]
        assert success == int(r["execution"]["success"]) and failure == (0 if success else None)
    history = sum(len({row[0] for row in r["plan"]["cost_history"]}) for r in table["runs"])
    assert db.execute("SELECT COUNT(*) FROM progress").fetchone()[0] == history > 0

    import matplotlib.image

    pixels = matplotlib.image.imread(png)
    assert pixels.shape[0] > 300 and pixels.shape[1] > 600
    assert pixels[..., :3].std() > 0.05  # bars and boxes, not a blank canvas


def test_planner_benchmark_writes_an_ompl_log(tmp_path):
    log = tmp_path / "cmp.log"
    env = {**os.environ, "PYTHONPATH": str(BENCH.parents[1])}
    subprocess.run([sys.executable, str(BENCH), "--quick", "--ompl-log", str(log)],
                   check=True, capture_output=True, env=env, timeout=300)
    spec = importlib.util.spec_from_file_location("planner_vs_ompl", BENCH)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    db = ompl_database(log)
    rows = db.execute("SELECT p.name, r.seed, r.solved, r.best_cost, r.time_limit "
                      "FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id").fetchall()
    assert sorted((name, seed) for name, seed, *_ in rows) == [
        ("geometric_RRTstar", 1), ("geometric_RRTstar", 2),
        ("locoman_PSearchStar", 1), ("locoman_PSearchStar", 2)]
    straight = math.dist(bench.START, bench.GOAL)  # no path is shorter than this
    for _, _, solved, cost, limit in rows:
        assert limit == 0.5
        assert (cost is None) if not solved else cost > straight
