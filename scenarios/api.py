"""The Python API for scenario scripts: what the `locoman` command does, callable from code.

    from scenarios import api

    scenario = api.load("mm_table_grasp")              # a bundled name or a .toml path
    result = api.run(scenario, seed=0)                  # plan, execute in MuJoCo, judge
    print(result.success, result.execution.completion_time_s)

    room = api.scenario(name="my_room", robot="mobile_manipulator",
                        workspace=api.Workspace((-0.5, 3.0), (-1.0, 1.5)),
                        start=api.Start(0.0, 0.0), goal=api.Goal(2.5, 0.0, tau=0.0))
    table = api.batch([room], seeds=range(4))           # success rates, as `locoman batch`
    print(table.format())

Scenarios built in code are validated exactly as files are (the same messages, raised as
ScenarioError). Results are typed: `PlanResult`, `RunResult` (its `to_dict()` is the
result file), `BatchResult` (its `to_dict()` is the batch table). Nothing here parses
command lines; scenarios/cli.py is built on this module.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from models.scene import Box, Goal, ObjectSpec, PlannerSettings, Scenario, Start, Workspace
from planner.plan import Plan
from planner.psearch import SearchResult
from scenarios.backends import Backend
from scenarios.execute import RunResult
from scenarios.execute import run as _run
from scenarios.outputs import Output
from scenarios.schema import ScenarioError, load_scenario, parse_scenario
from sim.run_loop import Event

__all__ = ["BatchResult", "Box", "Goal", "ObjectSpec", "PlanResult", "PlannerSettings",
           "RunResult", "Scenario", "ScenarioError", "Start", "Workspace", "batch", "load",
           "plan", "run", "scenario"]


def load(name_or_path: str | Path) -> Scenario:
    """A scenario file, or a bundled scenario by name; ScenarioError if it is bad."""
    return load_scenario(name_or_path)


def scenario(*, name: str, robot: str, workspace: Workspace, start: Start, goal: Goal,
             obstacles: Sequence[Box] = (), object: ObjectSpec | None = None,  # noqa: A002
             planner: PlannerSettings | None = None, description: str = "") -> Scenario:
    """A scenario built in code, validated like a file (ScenarioError naming the key)."""
    planner = planner or PlannerSettings()
    data: dict = {
        "name": name, "robot": robot, "description": description,
        "workspace": {"x": list(workspace.x), "y": list(workspace.y)},
        "start": {"x": start.x, "y": start.y, "theta": start.theta, "v": start.v},
        "goal": {k: v for k, v in (("x", goal.x), ("y", goal.y), ("theta", goal.theta),
                                   ("tau", goal.tau), ("tolerance", goal.tolerance))
                 if v is not None},
        "obstacles": [{"min": list(b.min), "max": list(b.max), "height": b.height}
                      for b in obstacles],
        "planner": {"seed": planner.seed, "time_limit": planner.time_limit,
                    "max_iterations": planner.max_iterations, "mode": planner.mode},
    }
    if object is not None:
        data["object"] = {"position": list(object.position), "size": list(object.size),
                          "mass": object.mass}
    return parse_scenario(data, f"<scenario {name}>")


@dataclass(frozen=True)
class PlanResult:
    """A plan and the search that made it."""

    plan: Plan
    search: SearchResult
    seed: int

    @property
    def found(self) -> bool:
        return self.plan.found


def plan(scenario: Scenario, seed: int | None = None, mode: str | None = None) -> PlanResult:
    """Plan only, with P-Search* (no simulator)."""
    from scenarios.problem import plan_scenario

    seed = scenario.planner.seed if seed is None else seed
    p, search = plan_scenario(scenario, seed=seed, mode=mode)
    return PlanResult(p, search, seed)


def run(scenario: Scenario, seed: int | None = None, mode: str | None = None,
        rrd: str | Path | Output | None = None, events: Sequence[Event] = (),
        video: str | Path | Output | None = None, replan: bool = True) -> RunResult:
    """Plan, execute closed-loop in MuJoCo (headless), judge; record to `rrd` if given
    (written by the rules of scenarios/outputs.py). `events` are disturbances applied at
    their sim times (sim/disturbances.py); `video` (an .mp4, with `rrd`) renders the run
    headless; `replan`: replan online on a deviation (sim/replanning.py)."""
    rrd, video = (Path(p) if isinstance(p, str) else p for p in (rrd, video))
    return _run(scenario, seed=seed, mode=mode, rrd=rrd, events=events, video=video,
                replan=replan)


@dataclass(frozen=True)
class BatchResult:
    """Success rates per (scenario, mode) and every run's row (its result file)."""

    rows: list[dict]
    runs: list[dict]
    resumed: int = 0  # runs read back from the run log instead of run again

    def format(self) -> str:
        """The table `locoman batch` prints."""
        from scenarios.batch import format_table

        return format_table(self.to_dict())

    def to_dict(self) -> dict:
        """The batch table (`locoman batch --out`)."""
        return {"rows": self.rows, "runs": self.runs, "resumed": self.resumed}


def batch(scenarios: Sequence[Scenario], seeds: Iterable[int], workers: int = 1,
          mode: str | None = None, progress: bool = False, backend: Backend | None = None,
          run_log: Path | None = None) -> BatchResult:
    """Every (scenario, mode, seed), in `workers` local processes or on `backend`
    (scenarios/backends.py); `mode="both"` runs each scenario in both modes. With a
    `run_log` (JSON lines), finished runs are appended as they end and the ones already
    there are not run again."""
    from scenarios.batch import run_batch

    table = run_batch(scenarios, seeds=seeds, workers=workers, mode=mode, progress=progress,
                      backend=backend, run_log=run_log)
    return BatchResult(table["rows"], table["runs"], table["resumed"])
