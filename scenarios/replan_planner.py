"""The planner as online replanning calls it (sim/replanning.py): the same P-Search*
problem as a scenario's first plan, built from the measured scenario, with a budget small
enough to plan while the robot stands.

The budget is iterations first (so the same run replans the same way), with a wall-clock
cap as a guard; an attempt that finds nothing is followed by the next of MODES, each
with its own seed (the robot is standing anyway, a fresh tree escapes a bad first one,
and a sequential grasp, standing still, is found more often where the object is hard
to reach), all of it counted in the replan's latency. A measured state the problem refuses (the
robot braked inside an inflated obstacle, the object out of reach) is a replan that
found nothing.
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

REPLAN_ITERATIONS = 600   # of the search, per attempt
REPLAN_TIME_LIMIT = 8.0   # s of wall clock at most, per attempt
MODES = ("parallel", "sequential", "parallel")  # one attempt each, until one finds a plan
SEED_STRIDE = 7919        # replan k of a run with seed s plans with seed s + (k+1)*stride


def replan_function(seed: int, iterations: int = REPLAN_ITERATIONS,
                    time_limit: float = REPLAN_TIME_LIMIT, attempts: int = len(MODES)
                    ) -> PlanFunction:
    """A PlanFunction for a run planned with `seed`: up to `attempts` of MODES. (A
    sequential-mode scenario stays sequential.)"""

    def replan(scenario: Scenario, index: int) -> Replanned:
        nothing = Replanned(Plan.not_found(), np.zeros((0, 5)), np.zeros(0, dtype=int))
        for attempt in range(attempts):
            mode = "sequential" if scenario.planner.mode == "sequential" else MODES[
                attempt % len(MODES)]
            try:
                plan, search = plan_scenario(
                    scenario, seed=seed + (index * attempts + attempt + 1) * SEED_STRIDE,
                    mode=mode, time_limit=time_limit, max_iterations=iterations)
            except (ScenarioError, PlanningError, DisconnectedPrimitiveGraph):
                return nothing
            n = len(search.tree)
            found = Replanned(plan, search.tree.states[:n].copy(),
                              search.tree.parent[:n].copy())
            if plan.found:
                break
        return found

    return replan
