"""The per-frame buffer of a run recording: poses and scalars copied into preallocated
numpy blocks at each frame and sent as one column per entity when the block is full.

Why: one Rerun logging call costs more than a MuJoCo step, a numpy row copy does not.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from sim.recording_layout import SIM_TIME


class FrameColumns:
    """`capacity` frames of world poses (``robot/<body>``, ``object``) and scalars
    (``signals/<name>``). A slot is added the first time a name appears; the positions of
    `base_entity` are kept (`base_path`, `base_times`) for the executed path."""

    def __init__(self, rec: rr.RecordingStream, capacity: int, base_entity: str,
                 axis_length: float) -> None:
        self._rec = rec
        self.capacity = cap = int(capacity)
        self.base_entity = base_entity
        self.axis_length = axis_length
        self._t = np.empty(cap, dtype=np.float64)
        self._n = 0  # frames in the current block
        self._pose_slot: dict[str, int] = {}
        self._pose_order: tuple[str, ...] = ()  # slot names in slot order, for the fast path
        self._pos = np.zeros((cap, 0, 3), dtype=np.float64)
        self._quat_wxyz = np.zeros((cap, 0, 4), dtype=np.float64)
        self._pose_seen = np.zeros((cap, 0), dtype=bool)
        self._scalar_slot: dict[str, int] = {}
        self._scalar_order: tuple[str, ...] = ()
        self._scalars = np.zeros((cap, 0), dtype=np.float64)
        self._scalar_seen = np.zeros((cap, 0), dtype=bool)
        self._axes_logged: set[str] = set()
        self.base_path: list[np.ndarray] = []  # (k, 2) blocks of flushed base positions
        self.base_times: list[np.ndarray] = []

    @property
    def scalar_names(self) -> list[str]:
        """The scalar names seen so far, in the order they first appeared."""
        return list(self._scalar_slot)

    def add(self, t: float, poses: dict[str, tuple[np.ndarray, np.ndarray]],
            scalars: dict[str, float]) -> bool:
        """Copy one frame in; True when the block is full (then `send()`)."""
        i = self._n
        self._t[i] = t
        if tuple(poses) == self._pose_order:  # the usual case: same keys as the slots
            if poses:
                values = list(poses.values())
                self._pos[i] = [v[0] for v in values]
                self._quat_wxyz[i] = [v[1] for v in values]
                self._pose_seen[i] = True
        else:
            slots = self._pose_slot
            for name, (p, q) in poses.items():
                j = slots.get(name)
                if j is None:
                    j = self._new_pose_slot(name)
                self._pos[i, j] = p
                self._quat_wxyz[i, j] = q
                self._pose_seen[i, j] = True
        if tuple(scalars) == self._scalar_order:
            if scalars:
                self._scalars[i] = list(scalars.values())
                self._scalar_seen[i] = True
        else:
            sslots = self._scalar_slot
            for name, v in scalars.items():
                j = sslots.get(name)
                if j is None:
                    j = self._new_scalar_slot(name)
                self._scalars[i, j] = v
                self._scalar_seen[i, j] = True
        self._n = i + 1
        return self._n == self.capacity

    def send(self) -> None:
        """Send frames [0, n) of the current block, one `send_columns` per entity."""
        n = self._n
        if n == 0:
            return
        t = self._t[:n]
        for name, j in self._pose_slot.items():
            seen = self._pose_seen[:n, j]
            if not seen.any():
                continue
            pos = self._pos[:n, j][seen]
            q = self._quat_wxyz[:n, j][seen]
            entity = name.strip("/")
            if entity not in self._axes_logged:
                self._rec.log(entity, rr.TransformAxes3D(self.axis_length), static=True)
                self._axes_logged.add(entity)
            self._rec.send_columns(
                entity,
                indexes=[rr.TimeColumn(SIM_TIME, duration=t[seen])],
                columns=rr.Transform3D.columns(
                    translation=pos,
                    quaternion=q[:, [1, 2, 3, 0]],  # wxyz -> xyzw
                ),
            )
            if entity == self.base_entity:
                self.base_path.append(pos[:, :2].copy())
                self.base_times.append(t[seen].copy())
        for name, j in self._scalar_slot.items():
            seen = self._scalar_seen[:n, j]
            if not seen.any():
                continue
            self._rec.send_columns(
                f"signals/{name.strip('/')}",
                indexes=[rr.TimeColumn(SIM_TIME, duration=t[seen])],
                columns=rr.Scalars.columns(scalars=self._scalars[:n, j][seen]),
            )
        self._pose_seen[:n] = False
        self._scalar_seen[:n] = False
        self._n = 0

    def _new_pose_slot(self, name: str) -> int:
        # Poses are world poses; Rerun composes transforms down the entity tree, so one
        # posed entity inside another would be placed twice.
        entity = name.strip("/")
        for other in self._pose_slot:
            o = other.strip("/")
            if entity.startswith(o + "/") or o.startswith(entity + "/"):
                raise ValueError(
                    f"pose entities {other!r} and {name!r} are nested; poses are world poses, "
                    "so give bodies sibling paths (robot/<body>)"
                )
        j = len(self._pose_slot)
        self._pose_slot[name] = j
        self._pose_order = tuple(self._pose_slot)
        cap = self.capacity
        self._pos = np.concatenate([self._pos, np.zeros((cap, 1, 3))], axis=1)
        self._quat_wxyz = np.concatenate([self._quat_wxyz, np.zeros((cap, 1, 4))], axis=1)
        self._pose_seen = np.concatenate([self._pose_seen, np.zeros((cap, 1), bool)], axis=1)
        return j

    def _new_scalar_slot(self, name: str) -> int:
        j = len(self._scalar_slot)
        self._scalar_slot[name] = j
        self._scalar_order = tuple(self._scalar_slot)
        cap = self.capacity
        self._scalars = np.concatenate([self._scalars, np.zeros((cap, 1))], axis=1)
        self._scalar_seen = np.concatenate([self._scalar_seen, np.zeros((cap, 1), bool)], axis=1)
        return j
