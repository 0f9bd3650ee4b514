"""The geometry read from the compiled model is where MuJoCo puts it, in MuJoCo's colours."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.model_geometry import cluster_vertices, model_geometry, vertex_normals

# A base with a cylinder, a tilted capsule arm with an (inline, convex) mesh hand, an
# invisible geom and one in a hidden group, plus a free object that is not the robot's.
ROBOT = """
<mujoco>
  <asset>
    <mesh name="wedge" vertex="0 0 0  0.1 0 0  0 0.05 0  0 0 0.08  0.1 0.05 0.08"/>
    <material name="blue" rgba="0.1 0.2 0.9 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="3 3 0.1"/>
    <body name="base" pos="0.3 0.2 0.1">
      <freejoint/>
      <geom name="shell" type="cylinder" size="0.17 0.04" rgba="0.3 0.3 0.35 1"/>
      <geom name="ghost" type="sphere" size="0.05" rgba="1 1 1 0"/>
      <geom name="collider" type="box" size="0.2 0.2 0.05" group="3"/>
      <body name="arm" pos="0 0 0.1" euler="0 40 20">
        <joint type="hinge" axis="0 0 1"/>
        <geom name="link" type="capsule" fromto="0 0 0 0.2 0 0.1" size="0.02" material="blue"/>
        <body name="hand" pos="0.2 0 0.1">
          <joint type="hinge" axis="0 1 0"/>
          <geom name="palm" type="mesh" mesh="wedge" pos="0.01 0 0" euler="10 0 0"
                rgba="0.8 0.1 0.1 1"/>
        </body>
      </body>
    </body>
    <body name="object" pos="1 0 0.2">
      <freejoint/>
      <geom type="box" size="0.02 0.02 0.03"/>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def robot():
    model = mujoco.MjModel.from_xml_string(ROBOT)
    data = mujoco.MjData(model)
    data.qpos[7:9] = [0.4, -0.7]
    mujoco.mj_forward(model, data)
    return model, data


def world(data, body_id, local):
    """Body-frame points in the world, by the body's pose."""
    rot = data.xmat[body_id].reshape(3, 3)
    return np.asarray(local) @ rot.T + data.xpos[body_id]


def test_the_robot_tree_with_its_visible_geoms_and_colours(robot):
    model, _ = robot
    geometry = model_geometry(model, "base")
    assert [b.name for b in geometry.bodies] == ["base", "arm", "hand"]
    base, arm, hand = geometry.bodies
    # neither the transparent geom nor the one in a hidden group
    assert [(g.name, g.kind) for g in base.geoms] == [("shell", "cylinder")]
    assert base.geoms[0].rgba.tolist() == [76, 76, 89, 255]
    assert arm.geoms[0].kind == "capsule"
    assert arm.geoms[0].rgba.tolist() == [26, 51, 230, 255]  # the material's colour
    assert hand.geoms[0].kind == "mesh" and geometry.triangles == len(hand.geoms[0].faces)
    assert geometry.body_ids.tolist() == [model.body(n).id for n in ("base", "arm", "hand")]
    every = model_geometry(model)
    assert [b.name for b in every.bodies] == ["base", "arm", "hand", "object"]  # no plane
    with pytest.raises(ValueError, match="no body named 'wheel'"):
        model_geometry(model, "wheel")


def test_shapes_sit_where_mujoco_puts_its_geoms(robot):
    model, data = robot
    for body in model_geometry(model, "base", mesh_cell=0).bodies:
        for g in body.geoms:
            gid = model.geom(g.name).id
            np.testing.assert_allclose(world(data, body.body_id, g.pos), data.geom_xpos[gid],
                                       atol=1e-9)
            if g.kind == "mesh":
                mesh = model.geom_dataid[gid]
                a, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
                local = model.mesh_vert[a:a + n]
                expected = local @ data.geom_xmat[gid].reshape(3, 3).T + data.geom_xpos[gid]
                np.testing.assert_allclose(world(data, body.body_id, g.vertices), expected,
                                           atol=1e-6)
                assert g.faces.max() < n and g.normals.shape == g.vertices.shape


def test_vertex_normals_point_out_of_a_closed_mesh():
    # a tetrahedron, faces wound counter-clockwise seen from outside
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    n = vertex_normals(v, f)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    centre = v.mean(axis=0)
    assert np.all(np.einsum("ij,ij->i", n, v - centre) > 0)
    assert vertex_normals(np.zeros((1, 3)), np.zeros((0, 3), int)).tolist() == [[0, 0, 1]]


def test_clustering_merges_close_vertices_and_drops_collapsed_triangles():
    # two triangles sharing an edge, plus a sliver whose corners fall in one cell
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0],
                  [2.0, 2.0, 0], [2.0004, 2.0, 0], [2.0, 2.0004, 0]])
    f = np.array([[0, 1, 2], [1, 3, 2], [4, 5, 6]])
    merged, faces = cluster_vertices(v, f, 0.001)
    assert len(merged) == 5 and faces.shape == (2, 3)
    np.testing.assert_allclose(merged[faces[0]], v[:3])  # winding kept
    np.testing.assert_allclose(merged.max(axis=0), [2 + 0.0004 / 3, 2 + 0.0004 / 3, 0],
                               atol=1e-9)  # the mean of the three


def test_g1_meshes_are_simplified_but_keep_their_extent():
    from models.g1_world import build_humanoid_world
    from scenarios.schema import load_scenario

    model = build_humanoid_world(load_scenario("humanoid_walk")).compile()
    full = model_geometry(model, "pelvis", mesh_cell=0)
    light = model_geometry(model, "pelvis")
    assert full.triangles > 200_000 and light.triangles < 0.5 * full.triangles
    for a, b in zip(full.bodies, light.bodies, strict=True):
        for ga, gb in zip(a.geoms, b.geoms, strict=True):
            if ga.kind == "mesh":
                np.testing.assert_allclose(gb.vertices.min(axis=0), ga.vertices.min(axis=0),
                                           atol=0.003)
                np.testing.assert_allclose(gb.vertices.max(axis=0), ga.vertices.max(axis=0),
                                           atol=0.003)
