"""A batch table as an OMPL benchmark log: one planner per (scenario, mode).

Per run: OMPL's own planning properties (time, solved, status, best cost, iterations,
graph states) and the cost-over-time progress from P-Search*'s cost history, then the
execution in MuJoCo as extra properties (success, failure, simulated and completion time,
goal error), so Planner Arena's plots of planning sit beside what the plan did.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from scenarios.batch import RUN_FAILURES
from scenarios.ompl_log import STATUS, Experiment, PlannerRuns, write_benchmark_log
from scenarios.schema import Scenario
from sim.result import FAILURES

EXECUTION_FAILURES = ("none", *FAILURES, *RUN_FAILURES)


def write_batch_ompl_log(path: str | Path, table: dict, scenarios: Sequence[Scenario]) -> None:
    """Write the batch's runs in OMPL's benchmark log format."""
    by_name = {s.name: s for s in scenarios}
    planners = []
    several = len(by_name) > 1
    for row in table["rows"]:
        scenario = by_name[row["scenario"]]
        runs = [r for r in table["runs"]
                if r["scenario"] == row["scenario"] and r["mode"] == row["mode"]]
        name = f"PSearchStar_{row['mode']}"
        planners.append(PlannerRuns(
            name=f"{scenario.name}:{name}" if several else name,
            settings={"scenario": scenario.name, "robot": scenario.robot,
                      "mode": row["mode"], "time_limit": scenario.planner.time_limit,
                      "max_iterations": scenario.planner.max_iterations,
                      "scenario_sha256": runs[0]["scenario_sha256"]},
            runs=[_ompl_run(r) for r in runs]))
    seeds = [r["seed"] for r in table["runs"]]
    experiment = Experiment(
        name=scenarios[0].name if not several else "locoman_batch",
        setup="\n\n".join(_setup(s) for s in by_name.values()),
        time_limit_s=max(s.planner.time_limit for s in by_name.values()),
        seed=min(seeds, default=0),
        total_time_s=sum(_run_time(r) for r in table["runs"]),
        properties={"scenarios": " ".join(by_name), "seeds": len(set(seeds))})
    write_benchmark_log(path, experiment, planners,
                        enums={"status": STATUS, "execution failure": EXECUTION_FAILURES})


def _ompl_run(r: dict) -> dict:
    plan, ex = r["plan"], r["execution"]
    if plan is None:  # the run itself failed: nothing is known about its plan
        status, plan = "Crash", {}
    else:
        status = "Exact solution" if plan["found"] else "Timeout"
    return {
        "time": plan.get("planning_time_s"),
        "solved": bool(plan.get("found", False)),
        "status": status,
        "best cost": plan.get("cost"),
        "iterations": plan.get("iterations"),
        "graph states": plan.get("nodes"),
        "time to first solution": plan.get("first_solution_time_s"),
        "seed": r["seed"],
        "execution success": ex["success"],
        "execution failure": ex["failure"] or "none",
        "execution time": ex.get("sim_time_s"),
        "completion time": ex.get("completion_time_s"),
        "execution wall time": ex.get("wall_time_s"),
        "goal error": ex.get("goal_error_m"),
        "progress": [{"time": t, "best cost": cost, "iterations": int(it)}
                     for t, it, cost in plan.get("cost_history", [])],
    }


def _run_time(r: dict) -> float:
    plan = r["plan"] or {}
    return (plan.get("planning_time_s") or 0.0) + (r["execution"].get("wall_time_s") or 0.0)


def _setup(scenario: Scenario) -> str:
    if scenario.path and Path(scenario.path).is_file():
        return f"# {scenario.path}\n" + Path(scenario.path).read_text()
    return f"# scenario {scenario.name} ({scenario.robot})"
