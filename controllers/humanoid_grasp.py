"""The G1's grasp: a weld between hand and object that only contact can switch on.

The G1's rubber hands have no fingers, so the mobile manipulator's friction squeeze is not
available. A grasp is modelled as a weld equality (models/g1_world.py adds one per hand,
inactive) with two physical guards, so that it cannot hold what the hand does not hold:

- `activate` refuses unless that hand's collision geom is in contact with the object right
  now (MuJoCo's contact list after the last step, penetration or a gap under
  `touch_distance`); it then writes the current hand-to-object pose into the weld's
  relpose, so switching it on moves nothing;
- `update`, called after the physics steps, breaks the weld when the object has been pulled
  more than `break_distance` away from where the weld holds it (a soft constraint under a
  load it cannot bear), like a real adhesive or suction grip giving way, or when the
  hand's geom is more than `break_distance` from the object's (it slipped out of the
  hand: a weld holds only what the hand touches).

The alternative, sweeping the object off the table with the hand, leaves it on the floor
where a sweep and a drop look alike to any judge; a weld that needs contact makes "held"
a state the physics can confirm (see sim/humanoid_metrics.py).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from models.g1 import HAND_GEOMS, HANDS
from models.g1_world import GRASP_WELDS
from models.world import OBJECT_BODY, OBJECT_GEOM

SIDES = tuple(HANDS)


class WeldGrasp:
    """Contact-gated weld between one hand and the object; `side` is the welded hand."""

    def __init__(self, model: mujoco.MjModel, touch_distance: float = 0.002,
                 break_distance: float = 0.02, hold_gap: float = 0.001):
        self.model = model
        self.touch_distance, self.break_distance = touch_distance, break_distance
        self.hold_gap = hold_gap
        self._eq = {s: model.equality(GRASP_WELDS[s]).id for s in SIDES}
        self._hand_body = {s: model.body(HANDS[s]).id for s in SIDES}
        self._hand_geom = {s: model.geom(HAND_GEOMS[s]).id for s in SIDES}
        self._obj_body = model.body(OBJECT_BODY).id
        self._obj_geom = model.geom(OBJECT_GEOM).id
        self.side: str | None = None
        self.activations = 0
        self.refusals = 0      # activate() calls refused for lack of contact
        self.breaks = 0
        self.activation_distance = math.nan  # hand-object geom distance when welded, m
        self.activation_time = math.nan

    @property
    def active(self) -> bool:
        return self.side is not None

    def touching(self, data: mujoco.MjData, side: str) -> bool:
        """The hand's geom and the object's are in contact (from the last step's contacts)."""
        hand, obj = self._hand_geom[side], self._obj_geom
        for i in range(data.ncon):
            g = data.contact.geom[i]
            if ((g[0] == hand and g[1] == obj) or (g[0] == obj and g[1] == hand)) \
                    and data.contact.dist[i] <= self.touch_distance:
                return True
        return False

    def activate(self, data: mujoco.MjData, side: str) -> bool:
        """Weld the object to `side`'s hand where it is now; False (and no weld) without
        contact. The weld's relpose is the object's current pose in the hand link frame."""
        if self.active:
            return self.side == side
        if not self.touching(data, side):
            self.refusals += 1
            return False
        eq = self._eq[side]
        pos, quat = self._relative_pose(data, side)
        # Weld it just clear of the hand: a weld holding a penetrating contact makes the
        # two constraints fight (the contact pushes, the weld pulls) and the grip shakes
        # loose. Move the held pose out along the contact normal to `hold_gap`.
        fromto = np.zeros(6)
        dist = mujoco.mj_geomDistance(self.model, data, self._hand_geom[side], self._obj_geom,
                                      0.05, fromto)
        normal = fromto[3:] - fromto[:3]
        n = float(np.linalg.norm(normal))
        if n > 1e-9:
            normal /= n
            if dist < 0.0:
                normal = -normal   # fromto points from hand into the object's far side
            R1 = data.xmat[self._hand_body[side]].reshape(3, 3)
            pos = pos + R1.T @ normal * (self.hold_gap - dist)
        self.model.eq_data[eq, 3:6] = pos
        self.model.eq_data[eq, 6:10] = quat
        data.eq_active[eq] = 1
        self.activation_distance = self.hand_distance(data, side)
        self.activation_time = float(data.time)
        self.side = side
        self.activations += 1
        return True

    def release(self, data: mujoco.MjData) -> None:
        if self.side is not None:
            data.eq_active[self._eq[self.side]] = 0
            self.side = None

    def update(self, data: mujoco.MjData) -> None:
        """After the physics steps: break a weld stretched beyond `break_distance`, or one
        whose hand is that far from the object."""
        if self.side is not None and (
                self.stretch(data) > self.break_distance
                or self.hand_distance(data, self.side) > self.break_distance):
            self.release(data)
            self.breaks += 1

    def stretch(self, data: mujoco.MjData) -> float:
        """How far (m) the object is from the pose the active weld holds it at."""
        if self.side is None:
            return 0.0
        pos, _ = self._relative_pose(data, self.side)
        return float(np.linalg.norm(pos - self.model.eq_data[self._eq[self.side], 3:6]))

    def hand_distance(self, data: mujoco.MjData, side: str, limit: float = 0.1) -> float:
        """Signed distance between the hand's geom and the object's (negative: penetrating),
        `limit` when farther than that."""
        return float(mujoco.mj_geomDistance(self.model, data, self._hand_geom[side],
                                            self._obj_geom, limit, None))

    def weld_active_in_physics(self, data: mujoco.MjData) -> bool:
        """What MuJoCo itself has switched on (the judge reads this, not `side`)."""
        return bool(any(data.eq_active[e] for e in self._eq.values()))

    def _relative_pose(self, data: mujoco.MjData, side: str) -> tuple[np.ndarray, np.ndarray]:
        b1, b2 = self._hand_body[side], self._obj_body
        R1 = data.xmat[b1].reshape(3, 3)
        pos = R1.T @ (data.xpos[b2] - data.xpos[b1])
        inv, quat = np.zeros(4), np.zeros(4)
        mujoco.mju_negQuat(inv, data.xquat[b1])
        mujoco.mju_mulQuat(quat, inv, data.xquat[b2])
        return pos, quat
