"""Goal regions: which states count as solved, and the goal-biased samples."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numba import njit

from planner.compiled_planar import compiled_wrap_angle
from planner.image_space import dims_index
from planner.state import STATE_SIZE, TAU, THETA, V, X, Y, state


class GoalRegion(ABC):
    #: index of the primitive whose image space the goal-biased samples are drawn in
    primitive: int = 0
    #: goal-biased sampling stops once this many goal nodes exist (OMPL's
    #: maxSampleCount: a single goal state is worth reaching once)
    max_goal_samples: float = float("inf")

    @abstractmethod
    def satisfied(self, states: np.ndarray) -> np.ndarray:
        """(N,) mask of solved states."""

    def reached(self, z: np.ndarray) -> bool:
        """`satisfied` of one state (the search asks it of every new node)."""
        return bool(self.satisfied(z[None])[0])

    @abstractmethod
    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A goal-biased sample (full state)."""

    def connection_target(self, z: np.ndarray) -> np.ndarray | None:
        """A goal state worth connecting z to directly, or None (then only sampling and
        steering reach the goal)."""
        return None


@dataclass
class PoseGoal(GoalRegion):
    """Base within `tolerance` of (x, y), stopped, task at `tau`, heading optional."""

    x: float
    y: float
    tau: float
    tolerance: float
    theta: float | None = None
    theta_tolerance: float = 0.25
    stop_speed: float = 1e-6
    primitive: int = 0

    def satisfied(self, states: np.ndarray) -> np.ndarray:
        s = np.asarray(states, dtype=float).reshape(-1, STATE_SIZE)
        return pose_goal_reached(s, *self._kernel_args())

    def reached(self, z: np.ndarray) -> bool:
        """Compiled (`pose_reached`), one state in and a bool out: numba boxes a
        returned array at some cost, and the search asks this of every new node."""
        return pose_reached(z, *self._kernel_args())

    def _kernel_args(self) -> tuple[float, ...]:
        """The goal's parameters as `pose_reached` takes them (NaN: any heading)."""
        theta = math.nan if self.theta is None else self.theta
        return (self.x, self.y, self.tolerance, self.stop_speed, self.tau, theta,
                self.theta_tolerance)

    connect_radius: float = 2.0

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        theta = self.theta if self.theta is not None else rng.uniform(-np.pi, np.pi)
        return state(self.x, self.y, theta, 0.0, self.tau)

    def connection_target(self, z: np.ndarray) -> np.ndarray | None:
        """The goal, stopped, from nodes nearby on the goal's tau; a free heading points
        straight in from z, which is what the fastest arrival does."""
        if z[TAU] != self.tau:
            return None
        d = float(np.hypot(self.x - z[X], self.y - z[Y]))
        if d > self.connect_radius or d <= self.tolerance:
            return None
        theta = self.theta if self.theta is not None else float(
            np.arctan2(self.y - z[Y], self.x - z[X]))
        return state(self.x, self.y, theta, 0.0, self.tau)


@njit("boolean(float64[:], float64, float64, float64, float64, float64, float64, float64)",
      cache=True)
def pose_reached(s: np.ndarray, x: float, y: float, tolerance: float, stop_speed: float,
                 tau: float, theta: float, theta_tolerance: float) -> bool:
    """`PoseGoal.reached` of a state (5,): within `tolerance` of (x, y), stopped
    (|v| <= stop_speed), at `tau`, and heading within `theta_tolerance` of theta (any
    heading where theta is NaN)."""
    return math.hypot(s[X] - x, s[Y] - y) <= tolerance \
        and abs(s[V]) <= stop_speed and abs(s[TAU] - tau) <= 1e-9 \
        and (math.isnan(theta)
             or abs(compiled_wrap_angle(s[THETA] - theta)) <= theta_tolerance)


@njit("boolean[:](float64[:, :], float64, float64, float64, float64, float64, float64,"
      " float64)", cache=True)
def pose_goal_reached(states: np.ndarray, x: float, y: float, tolerance: float,
                      stop_speed: float, tau: float, theta: float,
                      theta_tolerance: float) -> np.ndarray:
    """`pose_reached` of each state (N, 5)."""
    out = np.empty(states.shape[0], dtype=np.bool_)
    for i in range(states.shape[0]):
        out[i] = pose_reached(states[i], x, y, tolerance, stop_speed, tau, theta,
                              theta_tolerance)
    return out


@dataclass
class BallGoal(GoalRegion):
    """Euclidean ball in the given dimensions (OMPL's GoalState with a threshold)."""

    center: np.ndarray
    radius: float
    dims: tuple[int, ...] = (X, Y, THETA, V)
    primitive: int = 0
    max_goal_samples: float = 1

    def __post_init__(self) -> None:
        self._dim_list = dims_index(self.dims)
        self._center = np.asarray(self.center, dtype=float)[self._dim_list]

    def satisfied(self, states: np.ndarray) -> np.ndarray:
        d = np.asarray(states).reshape(-1, STATE_SIZE)[:, self._dim_list] - self._center
        return np.einsum("ij,ij->i", d, d) <= self.radius ** 2

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        return np.asarray(self.center, dtype=float).copy()
