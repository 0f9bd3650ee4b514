"""The task a manipulation primitive serves: where the object is, the arm that reaches
it, how long the task takes, and the limits on the base while it runs (planner/primitives/
manipulation.py is the primitive that plans with it)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from planner.primitives.arm_kinematics import ArmModel


@dataclass(frozen=True)
class ManipulationTask:
    object_position: tuple[float, float, float]
    arm: ArmModel
    duration: float          # s for tau 0 -> 1 at the full rate
    max_base_speed: float    # m/s while manipulating
    engage_tau: float        # from here on the hand must reach the object
    reach_margin: float      # share of the geometric reach the trigger trusts
    max_turn_rate: float
    min_turn_radius: float    # while manipulating (the arm follows the object in the world)
    sequential: bool = False
    #: obstacles the reaching arm must clear, (K, 4) xmin ymin xmax ymax: all but the
    #: table the object stands on; and the arm's half-width for that sweep
    arm_obstacles: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    arm_radius: float = 0.04
    #: an extra dynamic check along the edge (states (N, 5), dt) -> balanced, e.g. the
    #: humanoid's ZMP (planner/zmp.py BalanceCheck); None for a statically stable base
    balance: Callable[[np.ndarray, float], bool] | None = None

    @property
    def rate(self) -> float:
        return 1.0 / self.duration

    @cached_property
    def reach(self) -> float:
        """Distance delta from the arm's yaw axis to the object the hand trusts (asked
        by every entry placed: kept once known, the task being immutable)."""
        return self.reach_margin * self.arm.horizontal_reach(self.object_position[2])

    def lead(self, v: np.ndarray | float) -> np.ndarray | float:
        """How far a base at speed v drives before the hand must be at the object."""
        return v * (self.engage_tau * self.duration)
