"""The robot's visible geometry, read once from the compiled MuJoCo model as plain arrays.

Why: a recording that shows coordinate triads where the robot should be tells a viewer
nothing. The compiled `MjModel` already holds every geom a MuJoCo viewer would draw (its
type, size, pose in its body, colour, and for meshes the vertices and faces after the
compiler re-centred them), so the recorder can draw the real robot with one static shape
per geom and one pose per body and frame, without knowing any robot. The result holds
numpy arrays only, so `sim/recorder.py` logs it without importing mujoco.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

MESH_CELL = 0.003  # m: meshes are simplified on this grid (cluster_vertices)
# MuJoCo's viewer shows geom groups 0, 1 and 2 by default; higher groups are hidden.
VISIBLE_GROUPS = 3
_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)  # "no colour given"
_KINDS = {
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
}


@dataclass(frozen=True)
class GeomShape:
    """One geom in its body's frame.

    `size` is MuJoCo's (half extents for a box and an ellipsoid, radius for a sphere,
    (radius, half length) for a capsule and a cylinder). A mesh carries `vertices` and
    `normals` already moved into the body frame, and `faces` (triangles, vertex indices).
    """

    name: str
    kind: str
    pos: np.ndarray          # (3,) in the body frame
    quat_wxyz: np.ndarray    # (4,) in the body frame
    size: np.ndarray         # (3,)
    rgba: np.ndarray         # (4,) uint8
    vertices: np.ndarray | None = None   # (V, 3) float32, body frame
    normals: np.ndarray | None = None    # (V, 3) float32, body frame
    faces: np.ndarray | None = None      # (F, 3) uint32


@dataclass(frozen=True)
class BodyGeometry:
    name: str
    body_id: int
    geoms: tuple[GeomShape, ...]


@dataclass(frozen=True)
class ModelGeometry:
    """The bodies to draw; `body_ids` are the rows of `data.xpos` / `data.xquat` that
    give their world poses, in the order of `bodies`."""

    bodies: tuple[BodyGeometry, ...]

    @property
    def body_ids(self) -> np.ndarray:
        return np.array([b.body_id for b in self.bodies], dtype=np.int64)

    @property
    def triangles(self) -> int:
        return sum(len(g.faces) for b in self.bodies for g in b.geoms if g.faces is not None)


def model_geometry(model: mujoco.MjModel, root: str | None = None, *,
                   mesh_cell: float = MESH_CELL) -> ModelGeometry:
    """Every body with a visible geom, or only the bodies of the kinematic tree whose root
    holds body `root` (the robot, without the world's obstacles and the object, which the
    recording draws from the scenario).

    Geoms of an unsupported type (plane, height field, SDF) and invisible ones (alpha 0, a
    group MuJoCo's viewer hides) are left out. Meshes are simplified on a `mesh_cell`
    grid (see `cluster_vertices`; 0 keeps them as compiled).
    """
    if root is not None:
        root_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root)
        if root_id < 0:
            raise ValueError(f"model_geometry: the model has no body named {root!r}")
        tree = int(model.body_rootid[root_id])
        wanted = [b for b in range(1, model.nbody) if int(model.body_rootid[b]) == tree]
    else:
        wanted = list(range(model.nbody))
    per_body: dict[int, list[GeomShape]] = {b: [] for b in wanted}
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        if body not in per_body:
            continue
        shape = _geom_shape(model, g, mesh_cell)
        if shape is not None:
            per_body[body].append(shape)
    bodies = tuple(BodyGeometry(model.body(b).name or f"body{b}", b, tuple(geoms))
                   for b, geoms in per_body.items() if geoms)
    return ModelGeometry(bodies)


def _geom_shape(model: mujoco.MjModel, g: int, mesh_cell: float) -> GeomShape | None:
    kind = _KINDS.get(int(model.geom_type[g]))
    if kind is None or int(model.geom_group[g]) >= VISIBLE_GROUPS:
        return None
    rgba = _geom_rgba(model, g)
    if rgba[3] == 0:
        return None
    pos = model.geom_pos[g].astype(np.float64).copy()
    quat = model.geom_quat[g].astype(np.float64).copy()
    name = model.geom(g).name or f"geom{g}"
    if kind != "mesh":
        return GeomShape(name, kind, pos, quat, model.geom_size[g].astype(np.float64).copy(),
                         rgba)
    mesh = int(model.geom_dataid[g])
    v0, nv = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    f0, nf = int(model.mesh_faceadr[mesh]), int(model.mesh_facenum[mesh])
    local = model.mesh_vert[v0:v0 + nv].astype(np.float64)
    faces = model.mesh_face[f0:f0 + nf].astype(np.uint32)
    rot = _rotation(quat)
    vertices = local @ rot.T + pos
    if mesh_cell > 0:
        vertices, faces = cluster_vertices(vertices, faces, mesh_cell)
    return GeomShape(name, kind, pos, quat, model.geom_size[g].astype(np.float64).copy(), rgba,
                     vertices=vertices.astype(np.float32),
                     normals=vertex_normals(vertices, faces).astype(np.float32), faces=faces)


def _geom_rgba(model: mujoco.MjModel, g: int) -> np.ndarray:
    """The geom's colour as MuJoCo draws it: a material's colour unless the geom sets one."""
    rgba = model.geom_rgba[g].astype(np.float32)
    mat = int(model.geom_matid[g])
    if mat >= 0 and np.allclose(rgba, _DEFAULT_RGBA):
        rgba = model.mat_rgba[mat].astype(np.float32)
    return np.round(np.clip(rgba, 0.0, 1.0) * 255).astype(np.uint8)


def cluster_vertices(vertices: np.ndarray, faces: np.ndarray, cell: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The mesh with its vertices merged per `cell`-sized grid cell (each at the mean of
    the vertices it replaces) and the triangles that collapsed dropped; windings are kept.

    Why: the G1's meshes hold 208k triangles, 5 MB in every recording; on a 3 mm grid they
    keep 86k and look the same at any distance a viewer shows a whole robot.
    """
    v = np.asarray(vertices, dtype=np.float64)
    cells = np.floor(v / cell).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]  # one int per cell
    _, cluster = np.unique(keys, return_inverse=True)
    cluster = cluster.reshape(-1)
    count = np.bincount(cluster)
    merged = np.column_stack([np.bincount(cluster, weights=v[:, k]) / count for k in range(3)])
    f = cluster[np.asarray(faces, dtype=np.int64)]
    keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    return merged, f[keep].astype(np.uint32)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (unit length; a vertex on no face gets +z), so a mesh
    is shaded smoothly instead of drawn as a flat silhouette."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    n = np.zeros_like(v)
    if len(f):
        face_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])  # |n| = 2 area
        for k in range(3):
            for axis in range(3):
                n[:, axis] += np.bincount(f[:, k], weights=face_n[:, axis], minlength=len(v))
    length = np.linalg.norm(n, axis=1)
    out = np.tile([0.0, 0.0, 1.0], (len(v), 1))
    ok = length > 1e-12
    out[ok] = n[ok] / length[ok, None]
    return out


def _rotation(quat_wxyz: np.ndarray) -> np.ndarray:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat_wxyz, dtype=np.float64))
    return mat.reshape(3, 3)


__all__ = ["MESH_CELL", "BodyGeometry", "GeomShape", "ModelGeometry", "cluster_vertices",
           "model_geometry", "vertex_normals"]
