"""One run of a scenario: plan, execute closed-loop in MuJoCo, record, judge.

`RunResult.to_dict()` is the result file of the design; it is computed from the plan and
the simulation, never asserted.
"""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.plan import Plan
from planner.psearch import SearchResult
from scenarios.outputs import Output, check_output, streamed
from scenarios.problem import plan_scenario
from scenarios.replan_planner import replan_function
from scenarios.schema import MODES, NAME_PATTERN, Scenario
from sim.execution import execute_plan
from sim.result import ExecutionResult
from sim.robot import PlanRefused, get_robot
from sim.run_loop import Event

__all__ = ["PlanRefused", "RunResult", "default_rrd_path", "execute_plan", "run",
           "run_scenario"]

LOGS = Path("logs")
BOX_COLOURS = {"floor": (200, 200, 200), "obstacle": (150, 90, 60), "table": (170, 130, 80),
               "object": (220, 40, 40)}


def default_rrd_path(name: str, seed: int, mode: str | None = None) -> Path:
    """logs/<name>-<seed>.rrd, or logs/<name>-<seed>-<mode>.rrd for a mode other than the
    scenario's own (so running both modes keeps both recordings); always inside logs/
    (names are validated by the schema, modes are one of MODES)."""
    if mode is not None and mode not in MODES:
        raise ValueError(f"mode {mode!r} is not one of {', '.join(MODES)}")
    path = LOGS / (f"{name}-{seed}.rrd" if mode is None else f"{name}-{seed}-{mode}.rrd")
    if path.parent != LOGS or not NAME_PATTERN.fullmatch(name) or seed < 0:
        raise ValueError(f"scenario name {name!r} / seed {seed} would leave {LOGS}/")
    return path


@dataclass(frozen=True)
class RunResult:
    """One run: the plan, the execution judged from the physics, where it was recorded."""

    scenario: Scenario
    seed: int
    plan: Plan
    execution: ExecutionResult
    rrd: Path | None = None

    @property
    def success(self) -> bool:
        return self.execution.success

    def to_dict(self) -> dict:
        """The result file (see the shared design's contract)."""
        return {"scenario": self.scenario.name, "robot": self.scenario.robot,
                "seed": self.seed, "mode": self.plan.mode,
                "plan": {**self.plan.summary(),
                         "cost_history": [list(r) for r in self.plan.cost_history]},
                "execution": self.execution.to_dict(),
                "rrd": str(self.rrd) if self.rrd is not None else None}


def run_scenario(scenario: Scenario, seed: int | None = None, mode: str | None = None,
                 rrd: Path | Output | None = None, video: Path | Output | None = None,
                 replan: bool = True) -> dict:
    """Plan and execute; returns the result file's dict (see shared design)."""
    return run(scenario, seed=seed, mode=mode, rrd=rrd, video=video, replan=replan).to_dict()


def run(scenario: Scenario, seed: int | None = None, mode: str | None = None,
        rrd: Path | Output | None = None, events: Sequence[Event] = (),
        video: Path | Output | None = None, replan: bool = True) -> RunResult:
    """Plan and execute; `events` are disturbances the run loop applies at their sim
    times (sim/disturbances.py), besides the scenario's own. `replan`: replan online
    when the world departs from the plan (sim/replanning.py).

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
        return _execute(scenario, seed, plan, search, None, None, events, replan=replan)
    with contextlib.ExitStack() as outputs:
        sink = outputs.enter_context(streamed(rrd, discard_on=(PlanRefused,)))
        video_sink = (None if video is None
                      else outputs.enter_context(streamed(video, discard_on=(PlanRefused,))))
        return _execute(scenario, seed, plan, search, rrd.path, sink, events, video_sink,
                        replan=replan)


def _execute(scenario: Scenario, seed: int, plan: Plan, search: SearchResult,
             rrd: Path | None, sink: Path | None, events: Sequence[Event],
             video_sink: Path | None = None, replan: bool = True) -> RunResult:
    recorder = _open_recorder(sink, scenario, seed, video_sink)
    execution: ExecutionResult | None = None
    result: RunResult | None = None
    failure_note = None
    try:
        if recorder is not None:
            _record_world(recorder, scenario)
            _record_plan(recorder, plan, search)
        if not plan.found:
            execution = ExecutionResult(success=False, failure="no_plan")
        else:
            replanner = replan_function(seed, warm_for=scenario) if replan else None
            execution = execute_plan(scenario, plan, recorder, events=events,
                                     replan=replanner)
        result = RunResult(scenario, seed, plan, execution, rrd)
    except BaseException as err:
        failure_note = f"exception: {type(err).__name__}: {err}"
        raise
    finally:
        if recorder is not None:
            recorder.close(result.to_dict() if result is not None else None,
                           failure=failure_note or (execution.failure if execution else None))
    return result


def _open_recorder(rrd: Path | None, scenario: Scenario, seed: int, video: Path | None = None):
    if rrd is None:
        return None
    from sim.recorder import RunRecorder

    base = f"robot/{get_robot(scenario.robot).root_body}"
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
