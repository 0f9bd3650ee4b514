"""The G1 loader: one URDF text, two consistent models, a robot that stands."""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

from controllers.zmp_walker import ZmpWalker
from models.g1 import FEET, SOLE_SITES, URDF_PATH, load_g1, mujoco_spec, urdf_text
from models.g1_params import G1_GAINS, G1_WALK


@pytest.fixture(scope="module")
def g1():
    g = load_g1()
    return g, g.spec.compile()


def test_spec_has_free_pelvis_actuators_and_soles(g1):
    g, model = g1
    assert model.njnt == 30 and model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert model.body(model.jnt_bodyid[0]).name == "pelvis"
    assert model.nu == 29
    efforts = {m.group(1): float(m.group(2)) for m in re.finditer(
        r'<joint name="([^"]+)" type="revolute">.*?effort="([0-9.]+)"', URDF_PATH.read_text(),
        re.S)}
    for a in range(model.nu):
        name = model.actuator(a).name
        assert model.actuator_forcerange[a, 1] == pytest.approx(efforts[name])
        dof = model.jnt_dofadr[model.actuator_trnid[a, 0]]
        group = G1_GAINS.group(name)
        assert model.dof_armature[dof] == pytest.approx(G1_GAINS.armature[group])
        assert model.actuator_gainprm[a, 0] == pytest.approx(G1_GAINS.kp[group])
    for side in FEET:
        assert model.geom(f"{side}_sole_geom").type == mujoco.mjtGeom.mjGEOM_BOX
    assert model.geom("floor").type == mujoco.mjtGeom.mjGEOM_PLANE


def test_floor_is_optional():
    model = mujoco_spec(floor=False).compile()
    names = [model.geom(i).name for i in range(model.ngeom)]
    assert "floor" not in names


def test_urdf_text_is_offline_and_has_placo_frames():
    text = urdf_text()
    assert "package://" not in text
    for frame in ("trunk", "left_foot", "right_foot", *(f"left_ps_{k}" for k in range(4)),
                  *(f"right_ps_{k}" for k in range(4))):
        assert f'<link name="{frame}"/>' in text


def test_placo_and_mujoco_agree_on_the_feet(g1):
    """The same joint angles put placo's foot frames on MuJoCo's sole sites."""
    g, model = g1
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    robot = g.robot
    robot.reset()
    for name in robot.joint_names():
        lo, hi = model.jnt_range[model.joint(name).id]
        value = float(rng.uniform(lo, hi) * 0.3)
        robot.set_joint(name, value)
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
    data.qpos[:3] = robot.state.q[:3]
    x, y, z, w = robot.state.q[3:7]
    data.qpos[3:7] = [w, x, y, z]
    robot.update_kinematics()
    mujoco.mj_kinematics(model, data)
    for side in FEET:
        placo_pos = robot.get_T_world_frame(f"{side}_foot")[:3, 3]
        np.testing.assert_allclose(data.site(SOLE_SITES[side]).xpos, placo_pos, atol=1e-6)
    assert robot.total_mass() == pytest.approx(model.body_subtreemass[1], rel=1e-6)


def test_stands_for_three_seconds(g1):
    g, model = g1
    data = mujoco.MjData(model)
    walker = ZmpWalker(model, data, g.robot)
    data.qpos[:] = walker.initial_qpos(0.0, 0.0, 0.0)
    mujoco.mj_forward(model, data)
    data.ctrl[:] = [data.qpos[model.jnt_qposadr[model.actuator_trnid[a, 0]]]
                    for a in range(model.nu)]
    z0 = data.xpos[model.body("pelvis").id][2]
    for _ in range(int(3.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert not walker.fallen()
    assert data.xpos[model.body("pelvis").id][2] > z0 - 0.03
    assert walker.tilt() < 0.05
    assert np.linalg.norm(data.xpos[model.body("pelvis").id][:2]) < 0.03
    assert G1_WALK.fall_pelvis_height < z0


def test_building_placo_prints_no_notice_about_frames_it_does_not_use():
    """placo's trunk/head frame warnings are filtered at the constructor; other output of
    a child process writing to fd 2 in the same block still gets through."""
    import subprocess
    import sys
    from pathlib import Path

    code = ("import os\nfrom models import g1\nrobot = g1.placo_robot()\n"
            "with g1._placo_notices_filtered():\n    os.write(2, b'kept line\\n')\n")
    repo = Path(__file__).resolve().parents[2]
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=repo, env={"PYTHONPATH": str(repo), "PATH": "/usr/bin:/bin"},
                          check=True)
    assert "Can't find" not in proc.stderr
    assert "kept line" in proc.stderr
