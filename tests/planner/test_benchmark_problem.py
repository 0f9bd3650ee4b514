"""The P-Search* side of benchmarks/planner_vs_ompl.py solves the reference problem with a
valid path: the benchmark's cost numbers mean nothing if the path cuts a box or its cost is
not the 4-D path length OMPL reports. OMPL itself is only the `bench` extra: not used here.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np

from planner.psearch import PSearch, SearchSettings

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "planner_vs_ompl.py"


def load_benchmark() -> ModuleType:
    """benchmarks/ is no package; load the script by path (it imports OMPL lazily)."""
    spec = importlib.util.spec_from_file_location("planner_vs_ompl", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_reference_problem_path_is_free_reaches_goal_and_costs_its_length() -> None:
    bench = load_benchmark()
    problem = bench.reference_problem()
    # a budget in iterations, not seconds: the same tree on a loaded machine
    settings = SearchSettings(seed=1, time_limit=600.0, max_iterations=2000,
                              neighbours="k_nearest", goal_bias=bench.GOAL_BIAS,
                              rewire_factor=bench.REWIRE_FACTOR)
    result = PSearch(problem, settings).solve()
    assert result.found

    states = result.tree.states[result.path_nodes()]
    assert np.allclose(states[0, :4], bench.START)
    world = problem.primitives[0].space.world
    assert world.segments_free(states[:-1, :2], states[1:, :2]).all()
    assert np.linalg.norm(states[-1, :4] - np.array(bench.GOAL)) <= bench.GOAL_TOLERANCE

    length = np.linalg.norm(np.diff(states[:, :4], axis=0), axis=1).sum()
    assert abs(result.cost - length) <= 1e-9 * max(1.0, length)


def test_a_first_solution_run_stops_at_its_first_solution() -> None:
    bench = load_benchmark()
    run = bench.run_psearch(seed=3, budget=60.0, first_only=True)
    assert run["found"] and run["first_only"]
    assert run["iterations"] == run["first_solution_it"]
    assert 0.0 < run["cpu_s"] < 60.0


def test_first_solution_summary_splits_the_time_ratio_into_iterations_and_time_per_iteration(
        ) -> None:
    """Synthetic runs: P-Search* twice as fast per iteration, needing 1.5x the iterations."""
    bench = load_benchmark()
    runs = [dict(planner="ompl", found=True, cpu_s=0.001 * it, first_solution_it=it)
            for it in (100, 200, 300, 400, 500)]
    runs += [dict(planner="psearch", found=True, cpu_s=0.0005 * 1.5 * it,
                  first_solution_it=1.5 * it) for it in (100, 200, 300, 400, 500)]
    text, fields = bench.summarise_first(runs)
    values = dict(f.split("=") for f in fields)
    assert float(values["first_solution_ratio"]) == 0.75
    assert float(values["iterations_to_first_ratio"]) == 1.5
    assert float(values["time_per_iteration_ratio"]) == 0.5
    assert values["first_solution_seeds"] == "5"
    assert float(values["first_solution_ratio_p05"]) <= 0.75 <= float(
        values["first_solution_ratio_p95"])
    assert "5 seeds" in text
