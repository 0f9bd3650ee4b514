"""What P-Search* is asked (planner/psearch.py): the problem (start, primitives, goal,
bias samplers) and the search's settings; and the error of an ill-posed problem."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from planner.goal import GoalRegion
from planner.primitive import Primitive


class PlanningError(ValueError):
    """The problem is ill-posed (start outside every image space, start in collision...)."""


@dataclass(frozen=True)
class SearchSettings:
    seed: int = 0
    time_limit: float = 10.0
    max_iterations: int = 5000
    goal_bias: float = 0.05
    neighbours: str = "radius"  # "radius" (Karaman-Frazzoli) or "k_nearest"
    rewire_factor: float = 1.1
    max_neighbours: int = 100      # a cap for primitives whose exact steering is costly
    neighbour_range: float = math.inf  # Near ignores nodes farther than this (OMPL's range)
    mode: str = "parallel"
    #: after the first solution, sample only where a cheaper plan could pass, prune
    #: what cannot lead to one, and stop goal biasing (planner/informed.py); a problem
    #: the bounds do not cover (not unicycle locomotion to a pose goal) searches as if off
    informed: bool = True
    #: stop this many iterations after the one that found the first solution (None: run
    #: to max_iterations); an anytime search cut short where latency matters more than
    #: the last of the cost (e.g. a replan while the robot stands)
    iterations_after_solution: int | None = None


@dataclass(frozen=True)
class BiasSampler:
    """Draws a share of one primitive's samples somewhere special: e.g. locomotion
    samples where the manipulation's trigger holds (the paper's object bias points)."""

    primitive: int
    probability: float
    sample: Callable[[np.random.Generator], np.ndarray]
    #: the sample is a state worth reaching exactly (e.g. where a manipulation can
    #: start and succeed): ChooseParent connects Near nodes to it, instead of the
    #: nearest node steering toward it and, most often, stopping short
    reach_exactly: bool = True


@dataclass
class Problem:
    start: np.ndarray
    primitives: list[Primitive]
    goal: GoalRegion
    bias: list[BiasSampler] = field(default_factory=list)
