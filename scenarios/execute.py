"""One run of a scenario: plan, execute closed-loop in MuJoCo, record, judge.

The result dict is the result file of the design; it is computed from the plan and the
simulation, never asserted.
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

import numpy as np

from planner.plan import Plan
from planner.psearch import SearchResult
from scenarios.outputs import Output, check_output, streamed
from scenarios.problem import plan_scenario
from scenarios.schema import NAME_PATTERN, Scenario
from sim.result import ExecutionResult

LOGS = Path("logs")
BOX_COLOURS = {"floor": (200, 200, 200), "obstacle": (150, 90, 60), "table": (170, 130, 80),
               "object": (220, 40, 40)}


class PlanRefused(ValueError):
    """The robot's controller cannot follow the plan (checked before simulating)."""


def default_rrd_path(name: str, seed: int) -> Path:
    """logs/<name>-<seed>.rrd; always inside logs/ (names are validated by the schema)."""
    path = LOGS / f"{name}-{seed}.rrd"
    if path.parent != LOGS or not NAME_PATTERN.fullmatch(name) or seed < 0:
        raise ValueError(f"scenario name {name!r} / seed {seed} would leave {LOGS}/")
    return path


def run_scenario(scenario: Scenario, seed: int | None = None, mode: str | None = None,
                 rrd: Path | Output | None = None, video: Path | Output | None = None) -> dict:
    """Plan and execute; returns the result file's dict (see shared design).

    `rrd` (a path, or an `Output` the caller checked before its own work) is written by
    the rules of `scenarios.outputs`; a plan refused before simulation leaves no recording.
    `video` (an .mp4, same rules; needs `rrd`) renders the run headless into that file and
    into the recording.
    """
    seed = scenario.planner.seed if seed is None else seed
    if rrd is not None and not isinstance(rrd, Output):
        rrd = check_output(rrd, "rrd")
    if video is not None and not isinstance(video, Output):
        video = check_output(video, "video")
    if video is not None and rrd is None:
        raise ValueError("a video is written with its recording: give an rrd path")
    plan, search = plan_scenario(scenario, seed=seed, mode=mode)
    if rrd is None:
        return _execute(scenario, seed, plan, search, None, None)
    with contextlib.ExitStack() as outputs:
        sink = outputs.enter_context(streamed(rrd, discard_on=(PlanRefused,)))
        video_sink = (None if video is None
                      else outputs.enter_context(streamed(video, discard_on=(PlanRefused,))))
        return _execute(scenario, seed, plan, search, rrd.path, sink, video_sink)


def _execute(scenario: Scenario, seed: int, plan: Plan, search: SearchResult,
             rrd: Path | None, sink: Path | None, video_sink: Path | None = None) -> dict:
    recorder = _open_recorder(sink, scenario, seed, video_sink)
    execution: ExecutionResult | None = None
    result: dict | None = None
    failure_note = None
    try:
        if recorder is not None:
            _record_world(recorder, scenario)
            _record_plan(recorder, plan, search)
        if not plan.found:
            execution = ExecutionResult(success=False, failure="no_plan")
        else:
            execution = execute_plan(scenario, plan, recorder)
        result = _result(scenario, seed, plan, execution, rrd)
    except BaseException as err:
        failure_note = f"exception: {type(err).__name__}: {err}"
        raise
    finally:
        if recorder is not None:
            recorder.close(result,
                           failure=failure_note or (execution.failure if execution else None))
    return result


def execute_plan(scenario: Scenario, plan: Plan, recorder=None) -> ExecutionResult:
    """Run a plan on the scenario's robot in MuJoCo and judge it from the physics."""
    start = time.perf_counter()
    if scenario.robot == "mobile_manipulator":
        from sim.mobile_manipulator_runner import run_mobile_manipulator

        result = run_mobile_manipulator(scenario, plan, recorder=recorder)
    else:
        from controllers.zmp_walker import PlanNotWalkable
        from sim.humanoid_runner import run_humanoid

        try:
            result = run_humanoid(scenario, plan, recorder=recorder)
        except PlanNotWalkable as err:
            raise PlanRefused(str(err)) from None
    if not result.wall_time_s:
        result.wall_time_s = time.perf_counter() - start
    return result


def _result(scenario: Scenario, seed: int, plan: Plan, execution: ExecutionResult,
            rrd: Path | None) -> dict:
    return {"scenario": scenario.name, "robot": scenario.robot, "seed": seed, "mode": plan.mode,
            "plan": {**plan.summary(), "cost_history": [list(r) for r in plan.cost_history]},
            "execution": execution.to_dict(),
            "rrd": str(rrd) if rrd is not None else None}


def _open_recorder(rrd: Path | None, scenario: Scenario, seed: int, video: Path | None = None):
    if rrd is None:
        return None
    from sim.recorder import RunRecorder

    base = "robot/base" if scenario.robot == "mobile_manipulator" else "robot/pelvis"
    return RunRecorder(rrd, f"{scenario.name}-{seed}", base_entity=base, video=video)


def _record_world(recorder, scenario: Scenario) -> None:
    ws = scenario.workspace
    boxes = [("floor", ((ws.x[0] + ws.x[1]) / 2, (ws.y[0] + ws.y[1]) / 2, -0.005),
              (ws.x[1] - ws.x[0], ws.y[1] - ws.y[0], 0.01), BOX_COLOURS["floor"])]
    support = scenario.support
    for i, b in enumerate(scenario.obstacles):
        kind = "table" if b is support else "obstacle"
        boxes.append((f"{kind}_{i}", ((b.min[0] + b.max[0]) / 2, (b.min[1] + b.max[1]) / 2,
                                      b.height / 2),
                      (b.max[0] - b.min[0], b.max[1] - b.min[1], b.height), BOX_COLOURS[kind]))
    if scenario.object is not None:
        boxes.append(("object_start", scenario.object.position, scenario.object.size,
                      BOX_COLOURS["object"]))
        recorder.attach_box("object", scenario.object.size, BOX_COLOURS["object"])
    recorder.world(boxes)


def _record_plan(recorder, plan: Plan, search: SearchResult) -> None:
    tree = search.tree
    n = len(tree)
    names = [p.name for p in search.primitives]
    origin = np.maximum(tree.origin[:n], 0)
    if plan.found:
        path = np.stack([plan.x, plan.y, plan.theta, plan.v, plan.tau], axis=1)
        index = {name: i for i, name in enumerate(names)}
        path_prim = np.array([index.get(p, 0) for p in plan.primitive])
    else:
        path, path_prim = np.zeros((0, 5)), np.zeros(0, dtype=int)
    times = plan.t - plan.t[0] if plan.found else None
    recorder.planner_tree(tree.states[:n], tree.parent[:n], origin, names, path, path_prim,
                          path_times=times)
    recorder.cost_history(plan.cost_history)
