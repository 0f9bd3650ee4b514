"""Disturbances applied by the run loop (sim/run_loop.py `events`), in MuJoCo.

`scenario_disturbances` turns a scenario's declared `[[events]]` (models/events.py) into
appliers: each fires once, at its sim time or on the first tick the robot's centre is
within `near_object` of the object (`due`). The robot is not told: its controllers see a
disturbance only through the measured state (a replanner reads the world the same way).

An object slip displaces the object in the frame of the hand nearest to it. A grasp
held by friction (the mobile manipulator's fingers) squeezes it where it now is; a grasp
held by a weld equality (the G1's) would pull it straight back to where it was welded,
so every active weld on the object moves with it: the object stays where it slipped to,
and whether the hand still holds it there is the grasp's to judge (contact).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from models.events import AddObstacle, MoveObject, ObjectSlip, Push, ScenarioEvent
from models.mobile_manipulator import ROBOT_BIT, WORLD_BIT
from models.world import EVENT_BODY_PREFIX, EVENT_BOX_PREFIX, OBJECT_BODY


@dataclass(frozen=True)
class Impulse:
    """An instantaneous impulse (N s, world frame) on a body, through its centre of mass.

    Applied as the velocity change it causes, M^-1 J^T p: a rigid-body response that
    ignores the contacts of that instant (they act on the following steps).
    """

    at_time: float
    body: str
    impulse: tuple[float, float, float]

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        mujoco.mj_forward(model, data)  # the mass matrix and Jacobians of this state
        b = model.body(self.body).id
        generalized = np.zeros(model.nv)
        mujoco.mj_applyFT(model, data, np.asarray(self.impulse, float), np.zeros(3),
                          data.xipos[b].copy(), b, generalized)
        dqvel = np.zeros((1, model.nv))
        mujoco.mj_solveM(model, data, dqvel, generalized[None, :])
        data.qvel += dqvel[0]
        return {"kind": "push", "body": self.body, "impulse": [float(v) for v in self.impulse]}


class Disturbance:
    """One declared event bound to a compiled world: when it is due and what it does.

    `at_time` is the event's sim time, or infinity for one triggered by nearness (the run
    loop then asks `due` every tick). `root` is the robot's root body, `hands` the bodies
    whose frame an object slip is expressed in. Every apply returns the record that goes
    into the result file: the kind, the trigger and the values applied.
    """

    def __init__(self, event: ScenarioEvent, model: mujoco.MjModel, root: str,
                 hands: tuple[str, ...] = (), box_index: int | None = None):
        self.event, self.root, self.hands = event, root, hands
        trig = event.trigger
        self.at_time = math.inf if trig.at_time is None else float(trig.at_time)
        self.near = trig.near_object
        self._root = model.body(root).id
        obj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        self._obj = obj if obj >= 0 else None
        self.box_index = box_index

    def due(self, model: mujoco.MjModel, data: mujoco.MjData) -> bool:
        """A nearness trigger holds: the robot's centre is within `near_object` (in the
        plane) of the object."""
        if self.near is None or self._obj is None:
            return False
        return self._distance(data) <= self.near

    def _distance(self, data: mujoco.MjData) -> float:
        d = data.xpos[self._root][:2] - data.xpos[self._obj][:2]
        return float(math.hypot(d[0], d[1]))

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        e = self.event
        record = {"kind": e.kind, **e.trigger.describe()}
        if self.near is not None:
            record["distance"] = self._distance(data)
        if isinstance(e, MoveObject):
            record |= {"dx": e.dx, "dy": e.dy, "dyaw": e.dyaw,
                       "object": _move_object(model, data, self._obj, (e.dx, e.dy, 0.0), e.dyaw)}
        elif isinstance(e, Push):
            record |= Impulse(0.0, self.root, e.impulse).apply(model, data)
        elif isinstance(e, AddObstacle):
            record |= {"min": list(e.min), "max": list(e.max), "height": e.height,
                       "geom": _show_box(model, data, self.box_index, e)}
        elif isinstance(e, ObjectSlip):
            hand = self._nearest_hand(model, data)
            shift = data.xmat[hand].reshape(3, 3) @ np.array([e.dx, e.dy, e.dz])
            record |= {"dx": e.dx, "dy": e.dy, "dz": e.dz, "hand": model.body(hand).name,
                       "object": _move_object(model, data, self._obj, tuple(shift), 0.0),
                       "welds_moved": _move_welds(model, data, self._obj, shift)}
        mujoco.mj_forward(model, data)
        return record

    def _nearest_hand(self, model: mujoco.MjModel, data: mujoco.MjData) -> int:
        ids = [model.body(h).id for h in self.hands] or [self._root]
        obj = data.xpos[self._obj]
        return min(ids, key=lambda b: float(np.linalg.norm(data.xpos[b] - obj)))


def scenario_disturbances(events: tuple[ScenarioEvent, ...], model: mujoco.MjModel,
                          root: str, hands: tuple[str, ...] = ()) -> list[Disturbance]:
    """The scenario's events bound to `model` (built with models/world.add_event_boxes)."""
    out, boxes = [], 0
    for event in events:
        index = None
        if isinstance(event, AddObstacle):
            index, boxes = boxes, boxes + 1
        out.append(Disturbance(event, model, root, hands, index))
    return out


def _move_object(model: mujoco.MjModel, data: mujoco.MjData, obj: int,
                 shift: tuple[float, float, float], dyaw: float) -> list[float]:
    """Displace the object's free joint by `shift` (world) and turn it by `dyaw` about the
    vertical, at rest; returns its new position."""
    joint = int(model.body_jntadr[obj])
    q, dof = int(model.jnt_qposadr[joint]), int(model.jnt_dofadr[joint])
    data.qpos[q:q + 3] += np.asarray(shift, dtype=float)
    if dyaw:
        turn = np.array([math.cos(dyaw / 2), 0.0, 0.0, math.sin(dyaw / 2)])
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, turn, data.qpos[q + 3:q + 7].copy())
        data.qpos[q + 3:q + 7] = quat
    data.qvel[dof:dof + 6] = 0.0
    return [float(v) for v in data.qpos[q:q + 3]]


def _move_welds(model: mujoco.MjModel, data: mujoco.MjData, obj: int, shift: np.ndarray
                ) -> int:
    """Shift the held pose of every active weld on body `obj` by its world displacement
    `shift` (so the weld holds it where it slipped to); returns how many moved."""
    moved = 0
    for eq in np.flatnonzero(data.eq_active):
        b1, b2 = int(model.eq_obj1id[eq]), int(model.eq_obj2id[eq])
        if model.eq_type[eq] != mujoco.mjtEq.mjEQ_WELD or obj not in (b1, b2):
            continue
        # the weld's relpose is body2's position in body1's frame
        delta = (shift if b2 == obj else 0.0) - (shift if b1 == obj else 0.0)
        model.eq_data[eq, 3:6] += data.xmat[b1].reshape(3, 3).T @ delta
        moved += 1
    return moved


def _show_box(model: mujoco.MjModel, data: mujoco.MjData, index: int, e: AddObstacle) -> str:
    """Move the pre-allocated box `index` into place and make it collide (the geom's bits
    and its body's, which the broad phase reads) and show."""
    body = model.body(f"{EVENT_BODY_PREFIX}{index}")
    geom = model.geom(f"{EVENT_BOX_PREFIX}{index}").id
    mocap = int(model.body_mocapid[body.id])
    data.mocap_pos[mocap] = [(e.min[0] + e.max[0]) / 2, (e.min[1] + e.max[1]) / 2, e.height / 2]
    model.geom_contype[geom] = model.body_contype[body.id] = WORLD_BIT
    model.geom_conaffinity[geom] = model.body_conaffinity[body.id] = ROBOT_BIT
    model.geom_rgba[geom, 3] = 1.0
    return model.geom(geom).name
