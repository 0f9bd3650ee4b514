"""The manipulation's reach check, compiled: whether the hand can be at the object at
every engaged state of an edge (within the trusted reach of the arm's yaw axis, and the
reaching arm clear of obstacles; the arm's own joint limits are its model's to check).

`Manipulation._arm_reaches_each` runs it on the edges Unfeasible checks and on the
completion arcs the entry placement tries, many edges and all the checks in one call
(a kernel per kind of arm model: `arm_reach_kernel`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit

from planner.collision import polyline_free
from planner.compiled_planar import compiled_to_local, compiled_to_world
from planner.primitives.arm_kinematics import ArmModel, arm_reachable
from planner.primitives.humanoid_arms import HumanoidArms
from planner.primitives.serial_arm import sided_reachable


@njit("Tuple((boolean[::1], int64[::1], float64[:, ::1], float64[:, ::1]))(float64[:, ::1],"
      " int64[::1], int64, float64, float64, float64, float64, float64, float64, float64)",
      cache=True)
def engaged_in_reach(states: np.ndarray, group: np.ndarray, n: int, obj_x: float,
                     obj_y: float, obj_z: float, mount_x: float, mount_y: float,
                     engage_tau: float, reach: float
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The reach check of `_arm_reaches_each`, the cheapest: per edge (n; group (M,) the
    edge of each state (M, 5)), whether at each of its engaged states (tau >=
    engage_tau) the object (obj_x, obj_y) lies within `reach` of the arm's yaw axis
    (mount_x, mount_y in the base frame). And, for the engaged states of the edges that
    pass, what the next checks need: their rows, the object (at height obj_z) in their
    base frame (K, 3) and the yaw axis in the world (K, 2). (Compiled: every
    manipulation edge checked and every entry placed asks.)"""
    m = states.shape[0]
    ok = np.ones(n, dtype=np.bool_)
    engaged = np.zeros(m, dtype=np.bool_)
    local = np.empty((m, 2))
    for i in range(m):
        if states[i, 4] >= engage_tau:
            engaged[i] = True
            pose = (states[i, 0], states[i, 1], states[i, 2])
            local[i, 0], local[i, 1] = compiled_to_local(pose, obj_x, obj_y)
            if math.hypot(local[i, 0] - mount_x, local[i, 1] - mount_y) > reach:
                ok[group[i]] = False
    count = 0
    for i in range(m):
        if engaged[i] and ok[group[i]]:
            count += 1
    rows = np.empty(count, dtype=np.int64)
    kept, world = np.empty((count, 3)), np.empty((count, 2))
    count = 0
    for i in range(m):
        if engaged[i] and ok[group[i]]:
            rows[count] = i
            kept[count, 0], kept[count, 1], kept[count, 2] = local[i, 0], local[i, 1], obj_z
            pose = (states[i, 0], states[i, 1], states[i, 2])
            world[count, 0], world[count, 1] = compiled_to_world(pose, mount_x, mount_y)
            count += 1
    return ok, rows, kept, world


@njit("void(boolean[::1], int64[::1], int64[::1], boolean[::1], float64[:, ::1], float64,"
      " float64, float64[:], float64[:, :], float64)", cache=True)
def arms_clear(ok: np.ndarray, group: np.ndarray, rows: np.ndarray, reachable: np.ndarray,
               reach_from: np.ndarray, obj_x: float, obj_y: float, bounds: np.ndarray,
               boxes: np.ndarray, radius: float) -> None:
    """The last checks of `_arm_reaches_each`, on `engaged_in_reach`'s rows (K,) of the
    states of edges group (M,): clears ok of the edge of each row its arm does not reach
    (`reachable` (K,), the arm model's verdict), then of each edge still ok where the
    arm, a disc of `radius` swept from its yaw axis reach_from (K, 2) to the object,
    meets an obstacle (`DiscWorld.segments_free`)."""
    for i in range(rows.size):
        if not reachable[i]:
            ok[group[rows[i]]] = False
    pair = np.empty((2, 2))
    pair[1, 0], pair[1, 1] = obj_x, obj_y
    for i in range(rows.size):
        g = group[rows[i]]
        if ok[g]:
            pair[0, 0], pair[0, 1] = reach_from[i, 0], reach_from[i, 1]
            if not polyline_free(pair, bounds, boxes, radius, 0.0):
                ok[g] = False


#: the signature both `_arm_reaches_each` kernels share before their arm model: the
#: states and edges, `engaged_in_reach`'s constants and the world `arms_clear` takes
_REACH_SIGNATURE = ("boolean[::1](float64[:, ::1], int64[::1], int64, float64, float64,"
                    " float64, float64, float64, float64, float64, float64[:], float64[:, :],"
                    " float64, ")


@njit(_REACH_SIGNATURE + "float64, float64[::1], float64[:, ::1])", cache=True)
def closed_form_arm_reaches(states: np.ndarray, group: np.ndarray, n: int, obj_x: float,
                            obj_y: float, obj_z: float, mount_x: float, mount_y: float,
                            engage_tau: float, reach: float, bounds: np.ndarray,
                            boxes: np.ndarray, radius: float, pitch: float,
                            lengths: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """`_arm_reaches_each` in one compiled call for an arm solved in closed form
    (`ArmModel`: `arm_reachable` at gripper pitch, lengths and limits): per edge whether
    it passes `engaged_in_reach`, the arm's joint limits and `arms_clear`."""
    ok, rows, targets, reach_from = engaged_in_reach(states, group, n, obj_x, obj_y, obj_z,
                                                     mount_x, mount_y, engage_tau, reach)
    if rows.size:
        arms_clear(ok, group, rows, arm_reachable(targets, pitch, lengths, limits),
                   reach_from, obj_x, obj_y, bounds, boxes, radius)
    return ok


@njit(_REACH_SIGNATURE + "float64, float64, float64, boolean[:, :], float64, float64, float64,"
      " boolean[:, :])", cache=True)
def two_arms_reach(states: np.ndarray, group: np.ndarray, n: int, obj_x: float,
                   obj_y: float, obj_z: float, mount_x: float, mount_y: float,
                   engage_tau: float, reach: float, bounds: np.ndarray, boxes: np.ndarray,
                   radius: float, left_x0: float, left_y0: float, left_step: float,
                   left_ok: np.ndarray, right_x0: float, right_y0: float,
                   right_step: float, right_ok: np.ndarray) -> np.ndarray:
    """`_arm_reaches_each` in one compiled call for a humanoid's two arms
    (`HumanoidArms`: `sided_reachable` on the grids' cells)."""
    ok, rows, targets, reach_from = engaged_in_reach(states, group, n, obj_x, obj_y, obj_z,
                                                     mount_x, mount_y, engage_tau, reach)
    if rows.size:
        reachable = sided_reachable(targets, left_x0, left_y0, left_step, left_ok, right_x0,
                                    right_y0, right_step, right_ok)
        arms_clear(ok, group, rows, reachable, reach_from, obj_x, obj_y, bounds, boxes,
                   radius)
    return ok


def arm_reach_kernel(arm: ArmModel | HumanoidArms) -> tuple[Callable[..., np.ndarray], tuple]:
    """The `_arm_reaches_each` kernel of an arm model and what it takes after the world:
    the arm's own reach check compiled with the others (its `reachable` at pitch 0)."""
    if isinstance(arm, HumanoidArms):
        return two_arms_reach, (*arm.grids["left"].cells, *arm.grids["right"].cells)
    return closed_form_arm_reaches, (0.0, *arm.compiled)
