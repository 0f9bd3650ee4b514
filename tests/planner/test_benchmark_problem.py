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
