"""Backends: results stream back as jobs finish, a dead worker costs only its own job,
and Ray gives the same table as the local process pool."""

import os
import signal
from pathlib import Path

import pytest

from scenarios.backends import LocalBackend, RayBackend, WorkerDied, make_backend
from scenarios.batch import run_batch
from scenarios.schema import load_scenario

TINY = Path(__file__).parent / "data" / "tiny_drive.toml"

#: what a machine's speed decides; a batch or campaign row is the same without them
TIMINGS = {"planning_time_s", "planning_cpu_s", "first_solution_time_s", "wall_time_s",
           "cost_history", "mean_planning_time_s"}


def tenfold_or_die(job: int) -> int:
    """Job 1 kills its own worker the way the kernel's OOM killer would."""
    if job == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return 10 * job


def without_timings(value):
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k not in TIMINGS}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def test_local_pool_reports_a_dead_worker_and_finishes_the_rest():
    outcomes = dict(LocalBackend(workers=2).map_unordered(tenfold_or_die, [0, 1, 2, 3]))
    assert outcomes[0] == 0 and outcomes[2] == 20 and outcomes[3] == 30
    assert isinstance(outcomes[1], WorkerDied) and "SIGKILL" in outcomes[1].reason


def test_make_backend_checks_its_arguments():
    assert isinstance(make_backend("local", 3), LocalBackend)
    with pytest.raises(ValueError, match="address"):
        make_backend("local", 1, address="auto")
    with pytest.raises(ValueError, match="unknown backend"):
        make_backend("slurm")


@pytest.mark.slow
def test_ray_gives_the_same_table_as_local(tmp_path):
    pytest.importorskip("ray")
    tiny = load_scenario(TINY)
    local = run_batch([tiny], range(3), workers=2, mode="both", progress=False,
                      run_log=tmp_path / "local.jsonl")
    ray_table = run_batch([tiny], range(3), mode="both", progress=False,
                          backend=RayBackend(workers=2), run_log=tmp_path / "ray.jsonl")
    assert without_timings(ray_table) == without_timings(local)
    assert len((tmp_path / "ray.jsonl").read_text().splitlines()) == 6


def test_ray_reports_a_dead_worker_and_finishes_the_rest():
    pytest.importorskip("ray")

    def die_on_one(job: int) -> int:  # a closure: Ray ships it by value
        if job == 1:
            os.kill(os.getpid(), signal.SIGKILL)
        return 10 * job

    outcomes = dict(RayBackend(workers=2).map_unordered(die_on_one, [0, 1, 2]))
    assert outcomes[0] == 0 and outcomes[2] == 20
    assert isinstance(outcomes[1], WorkerDied) and "ray" in outcomes[1].reason
