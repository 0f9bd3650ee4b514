"""The planner comparison of benchmarks/planner_vs_ompl.py as an OMPL benchmark log:
P-Search* and OMPL's RRTstar as two planners of one experiment, one per time budget,
so Planner Arena shows them exactly as it shows OMPL's own benchmarks."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from scenarios.ompl_log import STATUS, Experiment, PlannerRuns, write_benchmark_log

PLANNER_NAMES = {"psearch": "locoman_PSearchStar", "ompl": "geometric_RRTstar"}


def write_comparison_log(path: str | Path, runs: Sequence[dict], setup: str,
                         seeds: Sequence[int]) -> None:
    """`runs` as the benchmark measures them (planner, seed, budget, found, cost, ...)."""
    budgets = sorted({r["budget"] for r in runs})
    planners = []
    for budget in budgets:
        for key, name in PLANNER_NAMES.items():
            mine = [r for r in runs if r["planner"] == key and r["budget"] == budget]
            if mine:
                planners.append(PlannerRuns(
                    name=name if len(budgets) == 1 else f"{name}_{budget:g}s",
                    settings={"time_limit": budget},
                    runs=[_ompl_run(r) for r in mine]))
    experiment = Experiment(
        name="planner_vs_ompl", setup=setup, time_limit_s=max(budgets, default=0.0),
        seed=min(seeds, default=0), total_time_s=sum(r["wall_s"] for r in runs),
        properties={"seeds": len(seeds), "budgets": " ".join(f"{b:g}" for b in budgets)})
    write_benchmark_log(path, experiment, planners, enums={"status": STATUS})


def _ompl_run(r: dict) -> dict:
    return {
        "time": r["wall_s"],
        "solved": bool(r["found"]),
        "status": "Exact solution" if r["found"] else "Timeout",
        "best cost": r["cost"],
        "iterations": int(r["iterations"]),
        "graph states": int(r["vertices"]),
        "time to first solution": r["first_solution_s"],
        "iteration of first solution": (int(r["first_solution_it"])
                                        if math.isfinite(r["first_solution_it"]) else None),
        "seed": int(r["seed"]),
        "time limit": float(r["budget"]),
    }
