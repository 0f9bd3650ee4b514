"""Disturbance campaigns: one kind of disturbance swept over magnitudes and seeds, with
and without online replanning, summarised as success rates with Wilson intervals.

Each seed is planned once (the plan does not depend on the disturbance, which happens
after planning) and that plan is executed under every (magnitude, replan) pair, so the
rows differ only in what they say they differ in. Where the disturbance goes is drawn
from the seed by `campaign_events`, from the scenario and the plan:

- `move_object` by `magnitude` m: at t = 0 (the plan was made on stale perception), in a
  direction drawn among those that keep the object's footprint on its table (a move
  that cannot stay on the table is refused as bad input);
- `add_obstacle` of side `magnitude` m: a square box, 0.4 m high, centred on the plan's
  path `LEAD` m (plus half its side) ahead of where the plan has the robot when it
  appears, at a time drawn after the grasp (the remaining path is the drive to the
  goal; anywhere in the middle of a plan without one), never over the object, its
  table, the goal or the robot;
- `push` of `magnitude` N s: lateral to the planned heading, its side drawn, at the
  middle of the manipulation (tau = 0.5, so during the grasp);
- `object_slip` of `magnitude` m: downwards in the hand, 1.5 s after the grasp closes.

Every run goes through `run_campaign_job`, one picklable job in, one result file out, on
one of the batch's backends (scenarios/backends.py: a fresh local process per run, or
Ray), and each finished run goes into the batch's JSON-lines run log (scenarios/runlog.py)
the moment it ends: a campaign started again runs only what the log lacks (the seeds
with runs left are planned again, which gives the same plans).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import sys
import traceback
import zlib
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from models.events import AddObstacle, MoveObject, ObjectSlip, Push, ScenarioEvent, Trigger
from models.scene import Scenario
from planner.plan import Plan
from scenarios.backends import Backend, LocalBackend, WorkerDied
from scenarios.batch import LOGS, format_failures, format_seconds
from scenarios.execute import RunResult
from scenarios.problem import build_problem, plan_scenario
from scenarios.replan_planner import replan_function
from scenarios.runlog import RunKey, RunLog, finite_json, scenario_digest
from scenarios.stats import wilson_interval
from sim.execution import execute_plan
from sim.result import ExecutionResult
from sim.robot import get_robot

KINDS = ("move_object", "add_obstacle", "push", "object_slip")
REPLAN_CHOICES = {"on": (True,), "off": (False,), "both": (True, False)}
LEAD = 0.45           # m of path between the robot's planned position and the box's near side
BOX_HEIGHT = 0.4      # m
TABLE_MARGIN = 0.005  # m the moved object's footprint keeps inside its table's top
SLIP_DELAY = 1.5      # s after tau = 1


class CampaignError(ValueError):
    """A campaign that cannot be set up as asked (a move that leaves the table...)."""


@dataclass(frozen=True)
class CampaignJob:
    """One run of a campaign: the scenario, the seed's plan (as a dict), what to do to it."""

    scenario: Scenario
    seed: int
    kind: str
    magnitude: float
    replan: bool
    plan: dict


def campaign_events(scenario: Scenario, plan: Plan, kind: str, magnitude: float, seed: int
                    ) -> tuple[ScenarioEvent, ...]:
    """The disturbance of one run, drawn from (kind, magnitude, seed); see the module."""
    rng = np.random.default_rng([seed, zlib.crc32(kind.encode()), round(magnitude * 1e6)])
    if kind == "move_object":
        return (_move_object(scenario, magnitude, rng),)
    if kind == "add_obstacle":
        return (_add_obstacle(scenario, plan, magnitude, rng),)
    if kind == "push":
        t = _tau_time(scenario, plan, 0.5)
        i = min(int(np.searchsorted(plan.t, t)), len(plan) - 1)
        side = 1.0 if rng.random() < 0.5 else -1.0
        th = float(plan.theta[i]) + side * math.pi / 2
        return (Push(Trigger(at_time=t), impulse=(magnitude * math.cos(th),
                                                  magnitude * math.sin(th), 0.0)),)
    if kind == "object_slip":
        return (ObjectSlip(Trigger(at_time=_tau_time(scenario, plan, 1.0) + SLIP_DELAY),
                           dx=0.0, dy=0.0, dz=-magnitude),)
    raise CampaignError(f"--disturb must be one of {', '.join(KINDS)}, got {kind!r}")


def _tau_time(scenario: Scenario, plan: Plan, tau: float) -> float:
    if not scenario.manipulates or not (plan.tau >= tau).any():
        raise CampaignError(f"{scenario.name}: the plan has no manipulation to disturb")
    return float(plan.t[int(np.argmax(plan.tau >= tau))])


def _move_object(scenario: Scenario, magnitude: float, rng: np.random.Generator) -> MoveObject:
    obj = scenario.object
    if obj is None:
        raise CampaignError(f"{scenario.name}: move_object needs an object")
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    dx, dy = magnitude * np.cos(angles), magnitude * np.sin(angles)
    table = scenario.support
    if table is None:
        ok = np.ones(angles.size, dtype=bool)
    else:
        hx, hy = obj.size[0] / 2 + TABLE_MARGIN, obj.size[1] / 2 + TABLE_MARGIN
        x, y = obj.position[0] + dx, obj.position[1] + dy
        ok = ((x - hx >= table.min[0]) & (x + hx <= table.max[0])
              & (y - hy >= table.min[1]) & (y + hy <= table.max[1]))
    if not ok.any():
        raise CampaignError(f"{scenario.name}: a move of {magnitude} m in any direction takes "
                            "the object off its table")
    a = float(rng.choice(angles[ok]))
    return MoveObject(Trigger(at_time=0.0), dx=magnitude * math.cos(a),
                      dy=magnitude * math.sin(a))


def _add_obstacle(scenario: Scenario, plan: Plan, side: float, rng: np.random.Generator
                  ) -> AddObstacle:
    footprint = get_robot(scenario.robot).locomotion().footprint_radius
    xy = np.column_stack([plan.x, plan.y])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    half = side / 2
    keep_out = [(b.min, b.max) for b in (scenario.support,) if b is not None]
    if scenario.object is not None:
        (ox, oy, _), (sx, sy, _) = scenario.object.position, scenario.object.size
        keep_out.append(((ox - sx, oy - sy), (ox + sx, oy + sy)))
    goal = scenario.goal
    candidates = []
    if scenario.manipulates and (plan.tau >= 1.0).any():
        window = plan.tau >= 1.0
    else:
        window = (plan.t >= 0.2 * plan.duration) & (plan.t <= 0.8 * plan.duration)
    for i in np.flatnonzero(window):
        j = int(np.searchsorted(s, s[i] + LEAD + half))
        if j >= len(plan):
            continue
        c = xy[j]
        lo, hi = c - half, c + half
        clear_goal = _box_distance(lo, hi, (goal.x, goal.y)) > footprint + goal.tolerance
        clear_robot = _box_distance(lo, hi, xy[i]) > footprint + 0.1
        clear_rest = all(hi[0] < a[0] or lo[0] > b[0] or hi[1] < a[1] or lo[1] > b[1]
                         for a, b in keep_out)
        if clear_goal and clear_robot and clear_rest:
            candidates.append((float(plan.t[i]), lo, hi))
    if not candidates:
        raise CampaignError(f"{scenario.name}: no place on the plan's path fits a {side} m box")
    t, lo, hi = candidates[int(rng.integers(len(candidates)))]
    return AddObstacle(Trigger(at_time=t), min=(float(lo[0]), float(lo[1])),
                       max=(float(hi[0]), float(hi[1])), height=BOX_HEIGHT)


def _box_distance(lo: np.ndarray, hi: np.ndarray, p: Sequence[float]) -> float:
    d = np.maximum(np.maximum(lo - np.asarray(p), np.asarray(p) - hi), 0.0)
    return float(np.hypot(*d))


def plan_seed(scenario: Scenario, seed: int) -> dict:
    """The plan of one seed, as a dict (what a job carries to its worker)."""
    plan, _ = plan_scenario(scenario, seed=seed)
    return plan.to_dict()


def _plan_seed_job(job: tuple[Scenario, int]) -> dict:
    return plan_seed(*job)


def run_campaign_job(job: CampaignJob) -> dict:
    """One campaign run: the seed's plan executed under its disturbance; the result file
    (scenarios/execute.RunResult) plus what was done to it."""
    plan = Plan.from_dict(job.plan)
    scenario = job.scenario
    if not plan.found:  # nothing to disturb
        execution = ExecutionResult(success=False, failure="no_plan")
    else:
        events = campaign_events(scenario, plan, job.kind, job.magnitude, job.seed)
        scenario = dataclasses.replace(scenario, events=(*scenario.events, *events))
        execution = execute_plan(scenario, plan,
                                 replan=(replan_function(job.seed, warm_for=scenario)
                                         if job.replan else None))
    result = RunResult(scenario, job.seed, plan, execution).to_dict()
    return {"seed": job.seed, "magnitude": job.magnitude,
            "replan": "on" if job.replan else "off", "result": result}


def campaign_key(row: dict) -> RunKey:
    """A campaign row's key in the run log: (scenario sha256, disturbance, magnitude,
    replan, seed)."""
    return (row["scenario_sha256"], row["disturbance"], float(row["magnitude"]),
            row["replan"], int(row["seed"]))


def campaign_log_path(out: Path | None, scenario: Scenario, kind: str) -> Path:
    """Where a campaign's finished runs are logged: beside the table (table.json ->
    table.runs.jsonl), else in logs/ under a name fixed by the scenario and the
    disturbance, so the same command started again finds its runs."""
    if out is not None and (not Path(out).exists() or Path(out).is_file()):
        out = Path(out)
        return out.with_name(out.name.removesuffix(".json") + ".runs.jsonl")
    digest = hashlib.sha256(f"{scenario_digest(scenario)}|{kind}".encode()).hexdigest()
    return LOGS / f"campaign-{digest[:12]}.runs.jsonl"


def _guarded(run_job: Callable[[CampaignJob], dict], job: CampaignJob) -> dict:
    """`run_job(job)`, or the row of a run that raised (with its traceback)."""
    try:
        return run_job(job)
    except Exception as err:
        return _failure_row(job, "error", f"{type(err).__name__}: {err}",
                            traceback.format_exc())


def _failure_row(job: CampaignJob, failure: str, reason: str, trace: str | None = None
                 ) -> dict:
    execution = {"success": False, "failure": failure, "completion_time_s": None,
                 "replans": [], "events": []}
    return {"seed": job.seed, "magnitude": job.magnitude,
            "replan": "on" if job.replan else "off",
            "result": {"scenario": job.scenario.name, "robot": job.scenario.robot,
                       "seed": job.seed, "plan": None, "execution": execution},
            "error": reason, "traceback": trace}


def run_campaign(scenario: Scenario, kind: str, magnitudes: Sequence[float], seeds: Iterable[int],
                 replan: str = "both", workers: int = 1, progress: bool = True,
                 run_job: Callable[[CampaignJob], dict] = run_campaign_job,
                 backend: Backend | None = None, run_log: Path | None = None) -> dict:
    """The campaign table (the shared design's schema): rows per (magnitude, replan), and
    every run, in table order, with "resumed": how many came from `run_log`. Every
    disturbance is drawn (and refused if impossible) before any run. Runs (and the plans
    of the seeds with runs left) go to `backend` (`workers` local processes unless
    given); with a `run_log`, each finished run is appended as it ends, and the runs
    already there are not run again. A run that raises is a failure row ("error"), one
    whose worker dies a "worker_died" row."""
    if kind not in KINDS:
        raise CampaignError(f"--disturb must be one of {', '.join(KINDS)}, got {kind!r}")
    seeds = list(seeds)
    magnitudes = [float(m) for m in magnitudes]
    if kind == "move_object":  # refused before any planning: it needs no plan
        for m in magnitudes:
            _move_object(scenario, m, np.random.default_rng(0))
    build_problem(scenario)  # a scenario the planner refuses is bad input, here
    backend = backend or LocalBackend(workers)
    digest = scenario_digest(scenario)
    log = RunLog(run_log, key=campaign_key) if run_log is not None else None
    pairs = [(m, on) for m in magnitudes for on in REPLAN_CHOICES[replan]]
    keys = {(m, on, s): (digest, kind, m, "on" if on else "off", s)
            for m, on in pairs for s in seeds}
    logged = log.read() if log is not None else {}
    done = {k: logged[k] for k in keys.values() if k in logged}
    left = [s for s in seeds if any(keys[m, on, s] not in done for m, on in pairs)]
    plans = dict(zip(left, _map(backend, _plan_seed_job, [(scenario, s) for s in left],
                                progress, "plans"), strict=True))
    for seed, plan in plans.items():
        if isinstance(plan, WorkerDied):
            raise RuntimeError(f"seed {seed}: the planning worker died: {plan.reason}")
        if plan["found"]:
            for m in magnitudes:
                campaign_events(scenario, Plan.from_dict(plan), kind, m, seed)
    todo = [CampaignJob(scenario, s, kind, m, on, plans[s]) for m, on in pairs
            for s in left if keys[m, on, s] not in done]
    bar = tqdm(total=len(keys), initial=len(done), desc="runs", unit="run",
               disable=not progress, file=sys.stderr)
    outcomes = backend.map_unordered(functools.partial(_guarded, run_job), todo)
    try:
        for i, outcome in outcomes:
            job = todo[i]
            if isinstance(outcome, WorkerDied):
                outcome = _failure_row(job, "worker_died", outcome.reason)
            row = finite_json({**outcome, "disturbance": kind, "scenario_sha256": digest})
            if log is not None:
                log.append(row)
            done[keys[job.magnitude, job.replan, job.seed]] = row
            bar.update()
    finally:
        getattr(outcomes, "close", lambda: None)()
        bar.close()
    runs = [done[keys[m, on, s]] for m, on in pairs for s in seeds]
    return {"scenario": scenario.name, "disturbance": kind, "rows": summarise(kind, runs),
            "runs": runs, "resumed": len(keys) - len(todo)}


def _map(backend: Backend, function: Callable, jobs: list, progress: bool, desc: str
         ) -> list:
    """`function(job)` for each job on `backend`, in order (a dead worker's WorkerDied in
    its place)."""
    out: list = [None] * len(jobs)
    with tqdm(total=len(jobs), desc=desc, unit="run", disable=not progress,
              file=sys.stderr) as bar:
        for i, outcome in backend.map_unordered(function, jobs):
            out[i] = outcome
            bar.update()
    return out


def summarise(kind: str, runs: list[dict]) -> list[dict]:
    """One row per (magnitude, replan): success rate and its Wilson interval, failure
    reasons, mean completion time of the successes, replans, their latency, and how much
    longer a new plan is than what the plan it replaced had left to run."""
    groups: dict[tuple[float, str], list[dict]] = {}
    for r in runs:
        groups.setdefault((r["magnitude"], r["replan"]), []).append(r)
    rows = []
    for (magnitude, replan), rs in sorted(groups.items(), key=lambda kv: (kv[0][0],
                                                                          kv[0][1] == "off")):
        ex = [r["result"]["execution"] for r in rs]
        ok = [e for e in ex if e["success"]]
        latencies = [p["planning_time_s"] for e in ex for p in e["replans"]]
        cpu = [p["planning_cpu_s"] for e in ex for p in e["replans"] if "planning_cpu_s" in p]
        times = [e["completion_time_s"] for e in ok if e["completion_time_s"] is not None]
        extra = [p["cost"] - p["old_plan_left_s"] for e in ex for p in e["replans"]
                 if p.get("cost") is not None and p.get("old_plan_left_s") is not None]
        rows.append({
            "kind": kind, "magnitude": magnitude, "replan": replan, "runs": len(rs),
            "success_rate": len(ok) / len(rs),
            "success_ci": list(wilson_interval(len(ok), len(rs))),
            "failures": dict(Counter(e["failure"] for e in ex if e["failure"])),
            "mean_completion_time_s": float(np.mean(times)) if times else None,
            "replans": len(latencies),
            "median_replan_latency_s": float(np.median(latencies)) if latencies else None,
            "median_replan_cpu_s": float(np.median(cpu)) if cpu else None,
            "mean_replan_extra_s": float(np.mean(extra)) if extra else None,
        })
    return rows


def format_campaign(table: dict) -> str:
    head = (f"{'disturbance':<13} {'size':>6} {'replan':>6} {'runs':>4} {'success':>8} "
            f"{'95% CI':>11} {'done s':>7} {'replans':>7} {'latency':>7} {'cpu':>7} "
            f"{'extra':>7}  failures")
    lines = [f"{table['scenario']}: {table['disturbance']}", head, "-" * len(head)]
    for r in table["rows"]:
        lo, hi = r["success_ci"]
        lat = r["median_replan_latency_s"]
        done = r["mean_completion_time_s"]
        lines.append(
            f"{r['kind']:<13} {r['magnitude']:>6.3g} {r['replan']:>6} {r['runs']:>4} "
            f"{r['success_rate']:>8.0%} {f'{lo:.2f}-{hi:.2f}':>11} "
            f"{format_seconds(done)} {r['replans']:>7} {format_seconds(lat)} "
            f"{format_seconds(r.get('median_replan_cpu_s'))} "
            f"{format_seconds(r.get('mean_replan_extra_s'))}  "
            + format_failures(r["failures"]))
    return "\n".join(lines)
