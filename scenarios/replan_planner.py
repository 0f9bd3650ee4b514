"""The planner as online replanning calls it (sim/replanning.py): the same P-Search*
problem as a scenario's first plan, built from the measured scenario, with a budget small
enough to plan while the robot stands.

The budget is iterations (so the same measured state replans the same way), with a
wall-clock cap over all attempts as a guard. The attempts of SCHEDULE run in turn, each
with its own seed, until one finds a plan. Short ones come first, because the robot
stands while it plans: after a moved object, 27 of 28 measured replans (mm_table_grasp and
its wide table) had their first solution within 60 iterations, a drive round a new box
within a dozen. Full ones follow (a fresh big tree escapes what short ones miss, and a
sequential grasp, standing still, is found more often where the object is hard to
reach). All of it counts in the replan's latency.

Every attempt goes on for AFTER_SOLUTION iterations past its first solution and stops
there (planner/psearch.SearchSettings.iterations_after_solution). Replans find their
first solution early (a dozen iterations, most of them) and stopping soon after leaves a
poor plan: on mm_table_grasp's replans (moved object, new box) a 60-iteration plan was
1.3 s longer than a 600-iteration one, and 100 iterations past the first solution win
1.0 s of that back, for twice the 60-iteration CPU time and a sixth of the full one.

A fresh process's first search loads the compiled kernels (about a second): `warm_up`
pays that before the run, as a robot's planner is started before the robot moves.
A measured state the problem refuses (the robot braked inside an inflated obstacle, the
object out of reach) is a replan that found nothing.
"""

from __future__ import annotations

import time

import numpy as np

from models.scene import Scenario
from planner.graph import DisconnectedPrimitiveGraph
from planner.plan import Plan
from planner.psearch import PlanningError
from scenarios.problem import plan_scenario
from scenarios.schema import ScenarioError
from sim.replanning import PlanFunction, Replanned

REPLAN_ITERATIONS = 600   # of the search before a first solution, in a full attempt
AFTER_SOLUTION = 100      # iterations of improvement after an attempt's first solution
REPLAN_TIME_LIMIT = 4.0   # s of wall clock at most, over all attempts of one replan
#: (mode, share of REPLAN_ITERATIONS for a first solution) of each attempt, until one
#: finds a plan
SCHEDULE = (("parallel", 0.1), ("parallel", 0.1), ("parallel", 1.0), ("sequential", 1.0))
SEED_STRIDE = 7919        # replan k of a run with seed s plans with seed s + (k+1)*stride
WARM_UP_ITERATIONS = 5


def replan_function(seed: int, iterations: int = REPLAN_ITERATIONS,
                    time_limit: float = REPLAN_TIME_LIMIT, attempts: int = len(SCHEDULE),
                    warm_for: Scenario | None = None,
                    after_solution: int | None = AFTER_SOLUTION) -> PlanFunction:
    """A PlanFunction for a run planned with `seed`: up to `attempts` of SCHEDULE, with
    `iterations` for a full one's first solution and `after_solution` more iterations
    after it (None: an attempt runs its whole budget), within `time_limit` s in all. (A
    sequential-mode scenario stays sequential.) With `warm_for`, the planner is warmed
    up on that scenario now."""
    if warm_for is not None:
        warm_up(warm_for)

    def replan(scenario: Scenario, index: int) -> Replanned:
        found = Replanned(Plan.not_found(), np.zeros((0, 5)), np.zeros(0, dtype=int))
        deadline = time.perf_counter() + time_limit
        for attempt in range(attempts):
            left = deadline - time.perf_counter()
            if left <= 0.0:
                break
            mode, share = SCHEDULE[attempt % len(SCHEDULE)]
            if scenario.planner.mode == "sequential":
                mode = "sequential"
            try:
                plan, search = plan_scenario(
                    scenario, seed=seed + (index * attempts + attempt + 1) * SEED_STRIDE,
                    mode=mode, time_limit=left,
                    max_iterations=max(1, round(share * iterations)) + (after_solution or 0),
                    iterations_after_solution=after_solution)
            except (ScenarioError, PlanningError, DisconnectedPrimitiveGraph) as error:
                found = Replanned(Plan.not_found(), found.tree_states, found.tree_parents,
                                  refused=str(error))
                break
            n = len(search.tree)
            found = Replanned(plan, search.tree.states[:n].copy(),
                              search.tree.parent[:n].copy())
            if plan.found:
                break
        return found

    return replan


def warm_up(scenario: Scenario) -> None:
    """A few iterations of the scenario's own problem, thrown away; a scenario the
    planner refuses warms nothing (its run will say why)."""
    try:
        plan_scenario(scenario, max_iterations=WARM_UP_ITERATIONS)
    except (ScenarioError, PlanningError, DisconnectedPrimitiveGraph):
        pass
