"""Many seeds of many scenarios in worker processes, summarised as success rates."""

from __future__ import annotations

import multiprocessing as mp
import sys
from collections import Counter
from collections.abc import Iterable, Sequence

import numpy as np
from tqdm import tqdm

from scenarios.execute import run_scenario
from scenarios.schema import MODES, Scenario


def run_batch(scenarios: Sequence[Scenario], seeds: Iterable[int], workers: int = 1,
              mode: str | None = None, progress: bool = True) -> dict:
    """Run every (scenario, mode, seed) and return {"rows": [...], "runs": [...]}."""
    jobs = []
    for scenario in scenarios:
        modes = MODES if mode == "both" else (mode or scenario.planner.mode,)
        for m in modes:
            jobs.extend((scenario, m, seed) for seed in seeds)
    bar = tqdm(total=len(jobs), desc="runs", unit="run", disable=not progress,
               file=sys.stderr)
    runs = []
    if workers == 1:
        for job in jobs:
            runs.append(_run_one(job))
            bar.update()
    else:
        # One task per child: each run starts from a fresh process (MuJoCo, Rerun state).
        with mp.get_context("spawn").Pool(workers, maxtasksperchild=1) as pool:
            for run in pool.imap(_run_one, jobs):
                runs.append(run)
                bar.update()
    bar.close()
    return {"rows": _summarise(runs), "runs": runs}


def _run_one(job: tuple[Scenario, str, int]) -> dict:
    scenario, mode, seed = job
    return run_scenario(scenario, seed=seed, mode=mode, rrd=None)


def _summarise(runs: list[dict]) -> list[dict]:
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in runs:
        groups.setdefault((r["scenario"], r["mode"]), []).append(r)
    rows = []
    for (name, mode), rs in groups.items():
        ok = [r for r in rs if r["execution"]["success"]]
        found = [r for r in rs if r["plan"]["found"]]
        rows.append({
            "scenario": name, "mode": mode, "runs": len(rs),
            "success_rate": len(ok) / len(rs),
            "plan_found_rate": len(found) / len(rs),
            "mean_planning_time_s": _mean(r["plan"]["planning_time_s"] for r in rs),
            "mean_plan_cost_s": _mean(r["plan"]["cost"] for r in found),
            # when the task was done, not how long the run went on settling after it
            "mean_completion_time_s": _mean(r["execution"]["completion_time_s"] for r in ok),
            "failures": dict(Counter(r["execution"]["failure"] for r in rs
                                     if r["execution"]["failure"])),
        })
    by_name: dict[str, dict[str, dict]] = {}
    for row in rows:
        by_name.setdefault(row["scenario"], {})[row["mode"]] = row
    for modes in by_name.values():
        if "parallel" in modes and "sequential" in modes:
            par = modes["parallel"]["mean_completion_time_s"]
            seq = modes["sequential"]["mean_completion_time_s"]
            if par is not None and seq is not None and seq > 0:
                modes["parallel"]["saving_vs_sequential"] = 1.0 - par / seq
    return rows


def _mean(values: Iterable[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


def format_table(table: dict) -> str:
    head = (f"{'scenario':<26} {'mode':<10} {'runs':>4} {'success':>8} {'planned':>8} "
            f"{'plan s':>7} {'cost s':>7} {'done s':>7} {'saving':>7}  failures")
    lines = [head, "-" * len(head)]
    for r in table["rows"]:
        saving = r.get("saving_vs_sequential")
        lines.append(
            f"{r['scenario']:<26} {r['mode']:<10} {r['runs']:>4} {r['success_rate']:>8.0%} "
            f"{r['plan_found_rate']:>8.0%} {_fmt(r['mean_planning_time_s'])} "
            f"{_fmt(r['mean_plan_cost_s'])} {_fmt(r['mean_completion_time_s'])} "
            f"{(f'{saving:>7.0%}' if saving is not None else '      -')}  "
            + (", ".join(f"{k} x{v}" for k, v in sorted(r["failures"].items())) or "-"))
    return "\n".join(lines)


def _fmt(v: float | None) -> str:
    return f"{v:>7.2f}" if v is not None else "      -"
