"""The robot's part of a run recording: the compiled MuJoCo model's geoms drawn once in
their bodies' frames (``model/<body>/<geom>``) and the bodies' world poses buffered per
frame and sent as columns, so the viewer moves the real robot.

Reads `sim.model_geometry.ModelGeometry` (numpy only) and anything shaped like
mujoco.MjData, so this module does not import mujoco either.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr

from sim.recording_layout import SIM_TIME, entity_name

if TYPE_CHECKING:
    from sim.model_geometry import ModelGeometry


class BodyPoses:
    """World poses of the logged model's bodies, in blocks of `capacity` frames."""

    def __init__(self, rec: rr.RecordingStream, capacity: int) -> None:
        self._rec = rec
        self.capacity = int(capacity)
        self.names: tuple[str, ...] = ()  # model/<body> entities, in body order
        self._rows: slice | np.ndarray = slice(0, 0)
        self._t = np.empty(self.capacity, dtype=np.float64)
        self.pos = np.zeros((self.capacity, 0, 3), dtype=np.float64)
        self._quat = np.zeros((self.capacity, 0, 4), dtype=np.float64)
        self.n = 0  # frames in the current block

    def log_geometry(self, geometry: ModelGeometry) -> None:
        """Static shapes under `model/<body>/<geom>` and the buffers for the poses."""
        names = []
        for body in geometry.bodies:
            entity = f"model/{entity_name(body.name)}"
            names.append(entity)
            used: set[str] = set()
            for geom in body.geoms:
                part = entity_name(geom.name)
                while part in used:
                    part += "_"
                used.add(part)
                self._rec.log(f"{entity}/{part}", geom_archetype(geom), static=True)
        cap = self.capacity
        self.names = tuple(names)
        ids = geometry.body_ids
        # a run of consecutive body ids (a robot's tree usually is one) is read as a slice
        contiguous = len(ids) > 0 and np.array_equal(ids, np.arange(ids[0], ids[0] + len(ids)))
        self._rows = slice(int(ids[0]), int(ids[0]) + len(ids)) if contiguous else ids
        # float32 is what Rerun stores; converting once per block is what makes it cheap
        self.pos = np.zeros((cap, len(names), 3), dtype=np.float32)
        self._quat = np.zeros((cap, len(names), 4), dtype=np.float32)

    def add(self, data: Any) -> bool:
        """Buffer the poses at `data.time`; True when the block is full (then `send()`)."""
        i = self.n
        rows = self._rows
        self._t[i] = data.time
        self.pos[i] = data.xpos[rows]
        self._quat[i] = data.xquat[rows]
        self.n = i + 1
        return self.n == self.capacity

    def send(self) -> None:
        """Send the buffered block, one `send_columns` per body."""
        n = self.n
        if n == 0:
            return
        index = [rr.TimeColumn(SIM_TIME, duration=self._t[:n].copy())]
        # one contiguous (frames, 3) block per body, quaternions as Rerun wants them (xyzw)
        pos = np.ascontiguousarray(self.pos[:n].transpose(1, 0, 2))
        quat = np.ascontiguousarray(self._quat[:n][:, :, [1, 2, 3, 0]].transpose(1, 0, 2))
        for j, entity in enumerate(self.names):
            self._rec.send_columns(
                entity,
                indexes=index,
                columns=rr.Transform3D.columns(translation=pos[j], quaternion=quat[j]),
            )
        self.n = 0


def geom_archetype(geom: Any) -> Any:
    """The Rerun archetype of one `sim.model_geometry.GeomShape`, in its body's frame."""
    color = [geom.rgba]
    xyzw = np.asarray(geom.quat_wxyz, dtype=np.float64)[[1, 2, 3, 0]]
    size = np.asarray(geom.size, dtype=np.float64)
    if geom.kind == "mesh":
        return rr.Mesh3D(vertex_positions=geom.vertices, triangle_indices=geom.faces,
                         vertex_normals=geom.normals, albedo_factor=geom.rgba)
    if geom.kind == "box":
        return rr.Boxes3D(half_sizes=[size], centers=[geom.pos], quaternions=[xyzw],
                          colors=color, fill_mode="solid")
    if geom.kind in ("sphere", "ellipsoid"):
        half = np.full(3, size[0]) if geom.kind == "sphere" else size
        return rr.Ellipsoids3D(half_sizes=[half], centers=[geom.pos], quaternions=[xyzw],
                               colors=color, fill_mode="solid")
    if geom.kind == "capsule":
        # Rerun's capsule runs from its origin along +z; MuJoCo's is centred on the geom.
        axis = _quat_rotate(geom.quat_wxyz, np.array([0.0, 0.0, 1.0]))
        start = np.asarray(geom.pos, dtype=np.float64) - size[1] * axis
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[start],
                             quaternions=[xyzw], colors=color, fill_mode="solid")
    if geom.kind == "cylinder":
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[geom.pos],
                              quaternions=[xyzw], colors=color, fill_mode="solid")
    raise ValueError(f"no Rerun shape for geom kind {geom.kind!r}")


def _quat_rotate(quat_wxyz: Any, v: np.ndarray) -> np.ndarray:
    w, x, y, z = (float(c) for c in quat_wxyz)
    u = np.array([x, y, z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)
