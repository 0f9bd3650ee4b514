"""Many seeds of many scenarios on a backend, logged as they finish, summarised as
success rates.

A run that raises becomes a failure row ("error") and one whose worker dies a failure
row ("worker_died"), each with its reason: a batch never loses the runs around them.
With a run log, every finished run is on disk the moment it ends and a batch started
again skips the runs already there.
"""

from __future__ import annotations

import hashlib
import sys
import traceback
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from scenarios.backends import Backend, LocalBackend, WorkerDied
from scenarios.runlog import RunLog, finite_json, scenario_digest
from scenarios.schema import MODES, Scenario
from scenarios.stats import wilson_interval

LOGS = Path("logs")
RUN_FAILURES = ("error", "worker_died")  # failures of the run itself, not of the task


@dataclass(frozen=True)
class Job:
    scenario: Scenario
    mode: str
    seed: int
    digest: str  # scenario_digest: the file's bytes and the parsed scenario

    @property
    def key(self) -> tuple[str, int, str]:
        return self.digest, self.seed, self.mode


def batch_jobs(scenarios: Sequence[Scenario], seeds: Iterable[int],
               mode: str | None = None) -> list[Job]:
    """Every (scenario, mode, seed) once, in table order; `mode="both"` runs each mode."""
    seeds = list(seeds)
    jobs: dict[tuple[str, int, str], Job] = {}
    for scenario in scenarios:
        digest = scenario_digest(scenario)
        modes = MODES if mode == "both" else (mode or scenario.planner.mode,)
        for m in modes:
            for seed in seeds:
                job = Job(scenario, m, seed, digest)
                jobs.setdefault(job.key, job)
    return list(jobs.values())


def run_log_path(out: Path | None, scenarios: Sequence[Scenario],
                 mode: str | None = None) -> Path:
    """Where the batch's finished runs are logged: beside the table (table.json ->
    table.runs.jsonl), else in logs/ under a name fixed by the scenario files and mode,
    so the same command started again finds its runs."""
    if out is not None and (not Path(out).exists() or Path(out).is_file()):
        out = Path(out)
        return out.with_name(out.name.removesuffix(".json") + ".runs.jsonl")
    text = "|".join(sorted(scenario_digest(s) for s in scenarios)) + f"|{mode}"
    return LOGS / f"batch-{hashlib.sha256(text.encode()).hexdigest()[:12]}.runs.jsonl"


def run_batch(scenarios: Sequence[Scenario], seeds: Iterable[int], workers: int = 1,
              mode: str | None = None, progress: bool = True,
              backend: Backend | None = None, run_log: Path | None = None) -> dict:
    """Run every (scenario, mode, seed) not yet in `run_log` and return the table
    {"rows": [...], "runs": [...], "resumed": n}; runs are in table order."""
    jobs = batch_jobs(scenarios, seeds, mode)
    backend = backend or LocalBackend(workers)
    log = RunLog(run_log) if run_log is not None else None
    wanted = {job.key for job in jobs}
    done = {k: row for k, row in (log.read() if log else {}).items() if k in wanted}
    todo = [job for job in jobs if job.key not in done]
    bar = tqdm(total=len(jobs), initial=len(done), desc="runs", unit="run",
               disable=not progress, file=sys.stderr)
    outcomes = backend.map_unordered(run_job, todo)
    try:
        for i, outcome in outcomes:
            row = finite_json(_row(todo[i], outcome))
            if log is not None:
                log.append(row)
            done[todo[i].key] = row
            bar.update()
    finally:
        getattr(outcomes, "close", lambda: None)()
        bar.close()
    runs = [done[job.key] for job in jobs]
    return {"rows": _summarise(runs), "runs": runs, "resumed": len(jobs) - len(todo)}


def run_job(job: Job) -> dict:
    """One run as a log row; an exception becomes a failure row with its traceback."""
    from scenarios.execute import run_scenario

    try:
        result = run_scenario(job.scenario, seed=job.seed, mode=job.mode, rrd=None)
    except Exception as err:
        return failure_row(job, "error", f"{type(err).__name__}: {err}",
                           traceback.format_exc())
    return {**result, "scenario_sha256": job.digest}


def failure_row(job: Job, failure: str, reason: str, trace: str | None = None) -> dict:
    """A run that gave no result: what is known about it and why it failed."""
    return {"scenario": job.scenario.name, "robot": job.scenario.robot, "seed": job.seed,
            "mode": job.mode, "scenario_sha256": job.digest, "plan": None,
            "execution": {"success": False, "failure": failure}, "error": reason,
            "traceback": trace, "rrd": None}


def _row(job: Job, outcome: dict | WorkerDied) -> dict:
    if isinstance(outcome, WorkerDied):
        return failure_row(job, "worker_died", outcome.reason)
    return outcome


def _summarise(runs: list[dict]) -> list[dict]:
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in runs:
        groups.setdefault((r["scenario"], r["mode"]), []).append(r)
    rows = []
    for (name, mode), rs in groups.items():
        ok = [r for r in rs if r["execution"]["success"]]
        plans = [r["plan"] for r in rs if r["plan"] is not None]
        found = [p for p in plans if p["found"]]
        lo, hi = wilson_interval(len(ok), len(rs))
        rows.append({
            "scenario": name, "mode": mode, "runs": len(rs),
            "success_rate": len(ok) / len(rs),
            "success_ci": [lo, hi],
            "plan_found_rate": len(found) / len(rs),
            "mean_planning_time_s": _mean(p["planning_time_s"] for p in plans),
            "mean_plan_cost_s": _mean(p["cost"] for p in found),
            # when the task was done, not how long the run went on settling after it
            "mean_completion_time_s": _mean(r["execution"].get("completion_time_s")
                                            for r in ok),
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
    head = (f"{'scenario':<26} {'mode':<10} {'runs':>4} {'success':>8} {'95% CI':>9} "
            f"{'planned':>8} {'plan s':>7} {'cost s':>7} {'done s':>7} {'saving':>7}  failures")
    lines = [head, "-" * len(head)]
    for r in table["rows"]:
        saving = r.get("saving_vs_sequential")
        lo, hi = r["success_ci"]
        lines.append(
            f"{r['scenario']:<26} {r['mode']:<10} {r['runs']:>4} {r['success_rate']:>8.0%} "
            f"{f'{lo:.0%}-{hi:.0%}':>9} "
            f"{r['plan_found_rate']:>8.0%} {format_seconds(r['mean_planning_time_s'])} "
            f"{format_seconds(r['mean_plan_cost_s'])} "
            f"{format_seconds(r['mean_completion_time_s'])} "
            f"{(f'{saving:>7.0%}' if saving is not None else '      -')}  "
            + format_failures(r["failures"]))
    return "\n".join(lines)


def format_run_errors(table: dict, limit: int = 5) -> str:
    """The runs that failed as runs (raised, or their worker died), with their reasons."""
    bad = [r for r in table["runs"] if r["execution"]["failure"] in RUN_FAILURES]
    lines = [f"{r['scenario']} [{r['mode']}, seed {r['seed']}]: {r['execution']['failure']}: "
             f"{r['error']}" for r in bad[:limit]]
    if len(bad) > limit:
        lines.append(f"... and {len(bad) - limit} more (their rows in the run log say why)")
    return "\n".join(lines)


def format_seconds(v: float | None) -> str:
    """A table cell of seconds, 7 wide, or '-' where there is none."""
    return f"{v:>7.2f}" if v is not None else "      -"


def format_failures(failures: dict[str, int]) -> str:
    """A table cell: each failure reason with its count, or '-'."""
    return ", ".join(f"{k} x{v}" for k, v in sorted(failures.items())) or "-"
