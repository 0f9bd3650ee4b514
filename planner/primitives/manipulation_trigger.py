"""The manipulation's trigger on one state in plain floats, compiled: a slow enough base
not yet manipulating whose arm's yaw axis is within reach of the object, the reach
grown by what the base drives before the hand must be there.

`Manipulation.trigger` asks it of every state and the entry placement's kernel of
every candidate, so the test lives once, here, apart from both.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.compiled_planar import compiled_to_world
from planner.state import TAU, THETA, V, X, Y


@njit("boolean(float64, float64, float64, float64, float64, float64, float64, float64,"
      " float64, float64, float64, float64)", cache=True)
def trigger_holds(x: float, y: float, theta: float, v: float, tau: float, obj_x: float,
                  obj_y: float, mount_x: float, mount_y: float, reach: float,
                  lead_time: float, fastest: float) -> bool:
    """Whether the manipulation may begin at (x, y, theta, v, tau): tau 0, v at most
    `fastest`, and the yaw axis (mount_x, mount_y in the base frame) no farther from the
    object than reach + max(v, 0) lead_time (`ManipulationTask.lead`)."""
    if tau != 0.0 or v > fastest:
        return False
    axis_x, axis_y = compiled_to_world((x, y, theta), mount_x, mount_y)
    return math.hypot(obj_x - axis_x, obj_y - axis_y) <= reach + max(v, 0.0) * lead_time


@njit("boolean[:](float64[:, :], float64, float64, float64, float64, float64, float64,"
      " float64)", cache=True)
def triggers_hold(states: np.ndarray, obj_x: float, obj_y: float, mount_x: float,
                  mount_y: float, reach: float, lead_time: float,
                  fastest: float) -> np.ndarray:
    """`trigger_holds` of each state (N, 5)."""
    out = np.empty(states.shape[0], dtype=np.bool_)
    for i in range(states.shape[0]):
        out[i] = trigger_holds(states[i, X], states[i, Y], states[i, THETA], states[i, V],
                               states[i, TAU], obj_x, obj_y, mount_x, mount_y, reach,
                               lead_time, fastest)
    return out
