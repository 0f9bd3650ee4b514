"""The humanoid's success, judged from MuJoCo state alone.

A per-step watch counts robot-obstacle contacts (each new touching pair once) and catches
divergence; `judge_humanoid` turns the final state into the result block. When several
things went wrong the reason reported is the first of

    diverged > timeout > fell > collision > object_dropped > goal_missed

(the same order as the mobile manipulator's metrics: a diverged or unfinished run says
nothing trustworthy about the rest, and a hit obstacle outranks a missed goal).

The object (goal.tau > 0) counts as taken when, at the end of the run, it is **held**
and **off its start**:

- held: a grasp weld is switched on in MuJoCo (it can only be switched on while the hand
  touches the object, controllers/humanoid_grasp.py) and the hand's geom is still within
  `HOLD_DISTANCE` of the object's (the weld has not been stretched away from the hand);
- off its start: its centre is >= `LIFT_THRESHOLD` above its initial height, or more than
  `CLEAR_DISTANCE` horizontally from its initial position and no longer above the top of
  its table (carried clear of the table at any height).

An object swept or knocked off the table without a grasp is not a success: on the floor
a sweep and a drop look the same, so both are `object_dropped`. Any contact between a
robot geom and an obstacle is a collision, the object's table included: the hand must
land on the object, not on the table beside it (the hand-object contact is of course
allowed, and so is the object touching anything).
"""

from __future__ import annotations

import math
from typing import Protocol

import mujoco
import numpy as np

from models.g1 import PELVIS
from models.scene import Box, Scenario
from models.world import OBJECT_BODY
from planner.planar import yaw_of_matrix
from sim.metrics import RunMonitor, verdict
from sim.result import ExecutionResult

LIFT_THRESHOLD = 0.02   # m above the object's initial height
CLEAR_DISTANCE = 0.15   # m horizontally from the initial position, and off the table
HOLD_DISTANCE = 0.01    # m between the hand's geom and the object's while held


class Grasp(Protocol):
    """What the judge asks of the grasp (controllers/humanoid_grasp.WeldGrasp)."""

    side: str | None

    def weld_active_in_physics(self, data: mujoco.MjData) -> bool: ...

    def hand_distance(self, data: mujoco.MjData, side: str, limit: float = 0.1) -> float: ...


def object_held(data: mujoco.MjData, grasp: Grasp | None) -> bool:
    """A weld is on in MuJoCo and the welded hand is still at the object."""
    if grasp is None or grasp.side is None or not grasp.weld_active_in_physics(data):
        return False
    return grasp.hand_distance(data, grasp.side) <= HOLD_DISTANCE


def object_off_start(table: Box | None, initial: np.ndarray, final: np.ndarray) -> bool:
    """Lifted from its surface, or carried clear of `table` (None: it stood on the floor)."""
    if final[2] >= initial[2] + LIFT_THRESHOLD:
        return True
    if math.hypot(final[0] - initial[0], final[1] - initial[1]) <= CLEAR_DISTANCE:
        return False
    if table is None:
        return True
    above = (table.min[0] <= final[0] <= table.max[0]) and (table.min[1] <= final[1]
                                                            <= table.max[1])
    return not above


def pelvis_pose(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """(x, y, yaw) of the pelvis: the humanoid's base pose."""
    b = model.body(PELVIS).id
    return np.array([data.xpos[b][0], data.xpos[b][1], yaw_of_matrix(data.xmat[b])])


def judge_humanoid(scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData,
                   monitor: RunMonitor, fell: bool, timed_out: bool,
                   wall_time_s: float, object_initial: np.ndarray | None = None,
                   grasp: Grasp | None = None) -> ExecutionResult:
    """The execution block of the result file, from the final MuJoCo state."""
    pose = pelvis_pose(model, data)
    error = float(np.hypot(pose[0] - scenario.goal.x, pose[1] - scenario.goal.y))
    manipulate = scenario.goal.tau > 0.0 and scenario.object is not None
    object_final, held, taken = None, False, False
    if object_initial is not None:
        object_final = data.xpos[model.body(OBJECT_BODY).id].copy()
        held = object_held(data, grasp)
        taken = held and object_off_start(scenario.support, object_initial, object_final)
    return verdict(scenario.goal.tolerance, data, monitor, pose, error, wall_time_s,
                   timed_out=timed_out, fell=fell, object_missed=manipulate and not taken,
                   held=held, object_initial=object_initial, object_final=object_final)
