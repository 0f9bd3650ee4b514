"""What a search hands back: its tree, the best goal node and the statistics, and the
plan that runs the path to that node."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from planner.plan import Plan
from planner.primitive import Primitive
from planner.tree import Tree


@dataclass
class SearchResult:
    """`best_node`: the cheapest goal node (None: no plan found); `cost_history`: rows
    of (seconds, iteration, cost) at each improvement, and at the end."""

    tree: Tree
    primitives: list[Primitive]
    best_node: int | None
    iterations: int
    planning_time_s: float
    first_solution_time_s: float
    cost_history: list[tuple[float, int, float]] = field(default_factory=list)
    stopped_by: str = "iterations"

    @property
    def found(self) -> bool:
        return self.best_node is not None

    @property
    def cost(self) -> float:
        return float(self.tree.cost[self.best_node]) if self.found else math.inf

    def path_nodes(self) -> list[int]:
        return self.tree.path_to(self.best_node) if self.found else []

    def to_plan(self, dt: float = 0.05, mode: str = "parallel") -> Plan:
        stats = dict(iterations=self.iterations, nodes=len(self.tree),
                     planning_time_s=self.planning_time_s,
                     first_solution_time_s=self.first_solution_time_s, mode=mode,
                     cost_history=list(self.cost_history), stopped_by=self.stopped_by)
        if not self.found:
            return Plan.not_found(**stats)
        edges = [self.tree.edges[k] for k in self.path_nodes()[1:]]
        return Plan.from_edges(self.tree.states[0], edges, dt, self.cost, **stats)
