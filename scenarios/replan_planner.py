"""The planner as online replanning calls it (sim/replanning.py): the same P-Search*
problem as a scenario's first plan, built from the measured scenario, with a budget small
enough to plan while the robot stands.

The budget is iterations first (so the same run replans the same way), with a wall-clock
cap as a guard. The attempts of SCHEDULE run in turn, each with its own seed, until one
finds a plan: a short one first (a drive round a new box is found in a few iterations,
and the search would go on improving it for the whole budget), then full ones (a fresh
tree escapes a bad first one, and a sequential grasp, standing still, is found more
often where the object is hard to reach). All of it counts in the replan's latency.
A measured state the problem refuses (the robot braked inside an inflated obstacle, the
object out of reach) is a replan that found nothing.
"""

from __future__ import annotations

import numpy as np

from models.scene import Scenario
from planner.graph import DisconnectedPrimitiveGraph
from planner.plan import Plan
from planner.psearch import PlanningError
from scenarios.problem import plan_scenario
from scenarios.schema import ScenarioError
from sim.replanning import PlanFunction, Replanned

REPLAN_ITERATIONS = 600   # of the search, per full attempt
REPLAN_TIME_LIMIT = 8.0   # s of wall clock at most, per attempt
#: (mode, share of REPLAN_ITERATIONS) of each attempt, until one finds a plan
SCHEDULE = (("parallel", 0.25), ("parallel", 1.0), ("sequential", 1.0))
SEED_STRIDE = 7919        # replan k of a run with seed s plans with seed s + (k+1)*stride


def replan_function(seed: int, iterations: int = REPLAN_ITERATIONS,
                    time_limit: float = REPLAN_TIME_LIMIT, attempts: int = len(SCHEDULE)
                    ) -> PlanFunction:
    """A PlanFunction for a run planned with `seed`: up to `attempts` of SCHEDULE, with
    `iterations` for a full one. (A sequential-mode scenario stays sequential.)"""

    def replan(scenario: Scenario, index: int) -> Replanned:
        nothing = Replanned(Plan.not_found(), np.zeros((0, 5)), np.zeros(0, dtype=int))
        for attempt in range(attempts):
            mode, share = SCHEDULE[attempt % len(SCHEDULE)]
            if scenario.planner.mode == "sequential":
                mode = "sequential"
            try:
                plan, search = plan_scenario(
                    scenario, seed=seed + (index * attempts + attempt + 1) * SEED_STRIDE,
                    mode=mode, time_limit=time_limit,
                    max_iterations=max(1, round(share * iterations)))
            except (ScenarioError, PlanningError, DisconnectedPrimitiveGraph):
                return nothing
            n = len(search.tree)
            found = Replanned(plan, search.tree.states[:n].copy(),
                              search.tree.parent[:n].copy())
            if plan.found:
                break
        return found

    return replan
