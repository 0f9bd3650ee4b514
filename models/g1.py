"""The Unitree G1 (29 DoF) for MuJoCo and for placo, from one URDF text.

The URDF ships with the `example-robot-data` wheel, so nothing is downloaded at run
time. Both consumers get the same text: placo needs a few extra fixed frames (trunk,
feet on the sole plane, sole corners for the contact torques), MuJoCo needs absolute
mesh paths, a free joint, actuators, armature and damping. Having one loader keeps the
two kinematic models identical, which the walker relies on when it sends placo's joint
targets to the MuJoCo actuators.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco

from models.g1_params import G1_GAINS, G1_SOLE, G1_WALK, G1JointGains, G1SoleParams

if TYPE_CHECKING:
    import placo

_PREFIX = Path(mujoco.__file__).resolve().parents[1] / "cmeel.prefix"
ERD_SHARE = _PREFIX / "share" / "example-robot-data"
URDF_PATH = ERD_SHARE / "robots" / "g1_description" / "urdf" / "g1_29dof_rev_1_0.urdf"
_MESHES = ERD_SHARE / "robots" / "g1_description" / "meshes"

PELVIS = "pelvis"
TORSO = "torso_link"
FEET = {"left": "left_ankle_roll_link", "right": "right_ankle_roll_link"}
HANDS = {"left": "left_wrist_yaw_link", "right": "right_wrist_yaw_link"}
HAND_OFFSET = (0.10, 0.0, 0.0)   # palm centre in the wrist yaw link (rubber hand at 0.0415)
SOLE_SITES = {side: f"{side}_sole" for side in FEET}
HAND_SITES = {side: f"{side}_hand" for side in HANDS}
# The URDF's rubber hands have visuals only: without a collision geom a hand would pass
# through the object and the table. Each gets the convex hull of its own mesh, placed where
# the URDF's fixed palm joint puts it in the wrist yaw link.
HAND_GEOMS = {side: f"{side}_hand_geom" for side in HANDS}
_RUBBER_HAND = {"left": (0.0415, 0.003, 0.0), "right": (0.0415, -0.003, 0.0)}
# Collision bits, the same values as models/world.py's WORLD_BIT / ROBOT_BIT: obstacles
# (contype 1, conaffinity 2) touch every robot geom; the G1's own floor (1, 1) touches only
# the soles, so knees and hands never cost a floor test and robot geoms never touch each other.
WORLD_BIT = 1
ROBOT_BIT = 2


def _ankle_frames(sole: G1SoleParams) -> str:
    """Fixed frames placo needs: the feet on the sole plane and the four sole corners."""
    hx, hy = G1_WALK.foot_length / 2, G1_WALK.foot_width / 2
    corners = ((hx, hy), (hx, -hy), (-hx, -hy), (-hx, hy))
    out = []
    for side, link in FEET.items():
        x0, z0 = sole.center_x, sole.plane_z
        out.append(_fixed_frame(f"{side}_foot", link, (x0, 0.0, z0)))
        for k, (cx, cy) in enumerate(corners):
            out.append(_fixed_frame(f"{side}_ps_{k}", link, (x0 + cx, cy, z0)))
    for side, link in HANDS.items():
        out.append(_fixed_frame(f"{side}_hand", link, HAND_OFFSET))
    out.append(_fixed_frame("trunk", PELVIS, (0.0, 0.0, 0.0)))
    return "\n".join(out)


def _fixed_frame(name: str, parent: str, xyz: tuple[float, float, float]) -> str:
    x, y, z = xyz
    return (f'  <link name="{name}"/>\n'
            f'  <joint name="{name}_frame" type="fixed">\n'
            f'    <origin xyz="{x:.6f} {y:.6f} {z:.6f}" rpy="0 0 0"/>\n'
            f'    <parent link="{parent}"/>\n    <child link="{name}"/>\n  </joint>')


@lru_cache(maxsize=2)
def urdf_text(sole: G1SoleParams = G1_SOLE) -> str:
    """The G1 URDF with absolute mesh paths and placo's extra frames."""
    text = URDF_PATH.read_text()
    text = re.sub(r"package:/+example-robot-data/", str(ERD_SHARE) + "/", text)
    return text.replace("</robot>", _ankle_frames(sole) + "\n</robot>")


def mujoco_spec(floor: bool = True, gains: G1JointGains = G1_GAINS,
                sole: G1SoleParams = G1_SOLE) -> mujoco.MjSpec:
    """The G1 as an MjSpec: free pelvis, position actuators, sole boxes, optional floor.

    Robot geoms other than the soles touch nothing but obstacles, so self-collisions and
    knee-on-floor contacts cost nothing while any hit of an obstacle shows up as a contact
    the runner can count.
    """
    compiler = ('<mujoco><compiler strippath="false" discardvisual="true" '
                'fusestatic="true" balanceinertia="true"/></mujoco>')
    text = urdf_text(sole).replace('<robot name="g1_29dof_rev_1_0">',
                                   '<robot name="g1_29dof_rev_1_0">\n' + compiler, 1)
    spec = mujoco.MjSpec.from_string(text)
    spec.modelname = "g1"
    spec.option.timestep = G1_WALK.physics_dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC

    pelvis = spec.body(PELVIS)
    pelvis.add_freejoint(name="floating_base")
    pelvis.pos = [0.0, 0.0, 0.80]

    for geom in spec.geoms:
        geom.contype = ROBOT_BIT
        geom.conaffinity = 0
    for side, link in FEET.items():
        body = spec.body(link)
        for geom in list(body.geoms):
            if geom.type == mujoco.mjtGeom.mjGEOM_SPHERE:
                spec.delete(geom)
        body.add_geom(name=f"{side}_sole_geom", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=list(sole.half_size),
                      pos=[sole.center_x, 0.0, sole.plane_z + sole.half_size[2]],
                      friction=[sole.friction, 0.005, 0.0001],
                      contype=ROBOT_BIT | WORLD_BIT, conaffinity=WORLD_BIT, condim=3,
                      rgba=[0.2, 0.2, 0.2, 1])
        body.add_site(name=SOLE_SITES[side], pos=[sole.center_x, 0.0, sole.plane_z])
    for side, link in HANDS.items():
        spec.body(link).add_site(name=HAND_SITES[side], pos=list(HAND_OFFSET))
        mesh = spec.add_mesh(name=f"{side}_rubber_hand_hull",
                             file=str(_MESHES / f"{side}_rubber_hand.STL"))
        # mass 0: the link keeps the URDF's inertial (fusestatic already folded the hand in)
        spec.body(link).add_geom(name=HAND_GEOMS[side], type=mujoco.mjtGeom.mjGEOM_MESH,
                                 meshname=mesh.name, pos=list(_RUBBER_HAND[side]), mass=0.0,
                                 contype=ROBOT_BIT, conaffinity=0, friction=[1.0, 0.005, 1e-4],
                                 rgba=[0.9, 0.9, 0.9, 1])

    limits = _effort_limits()
    for joint in spec.joints:
        if joint.type != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        g = gains.group(joint.name)
        joint.armature = gains.armature[g]
        joint.damping = [gains.damping[g], 0.0, 0.0]
        act = spec.add_actuator(name=joint.name, target=joint.name,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=gains.kp[g], kv=gains.kv[g])
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-limits[joint.name], limits[joint.name]]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    if floor:
        add_floor(spec)
    return spec


def add_floor(spec: mujoco.MjSpec, friction: float = 1.0) -> None:
    """A plane at z = 0 the soles stand on (world builders may add their own instead)."""
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                            size=[0, 0, 0.05], friction=[friction, 0.005, 0.0001],
                            contype=WORLD_BIT, conaffinity=WORLD_BIT, rgba=[0.8, 0.8, 0.8, 1])


@lru_cache(maxsize=1)
def _effort_limits() -> dict[str, float]:
    text = URDF_PATH.read_text()
    limits = {}
    for m in re.finditer(r'<joint name="([^"]+)" type="revolute">(.*?)</joint>', text, re.S):
        effort = re.search(r'effort="([0-9.eE+-]+)"', m.group(2))
        limits[m.group(1)] = float(effort.group(1))
    return limits


def placo_robot(sole: G1SoleParams = G1_SOLE) -> placo.HumanoidRobot:
    """The same URDF as a placo HumanoidRobot (collisions ignored: the IK needs none)."""
    import placo

    # placo needs neither visuals nor collision meshes, so it is not made to load them
    text = re.sub(r"<(visual|collision)>.*?</\1>", "", urdf_text(sole), flags=re.S)
    with _placo_notices_filtered():
        return placo.HumanoidRobot(str(URDF_PATH.parent), int(placo.Flags.ignore_collisions),
                                   text)


# placo's HumanoidRobot looks for frames of its own robots ("trunk" with "left_hip_yaw",
# "head_base"/"head_pitch"/"camera") and warns on C++ stderr when they are missing. Neither
# value (leg spacing for its footstep planners, a camera look-at) is used here, so the two
# lines say nothing a user can act on; anything else placo prints still gets through.
_PLACO_NOTICES = ("WARNING: Can't find trunk frames in the model",
                  "WARNING: Can't find head frames in the model")


@contextmanager
def _placo_notices_filtered():
    """Capture file descriptor 2 (C++ writes there, below Python's sys.stderr) around the
    block and write back every line except `_PLACO_NOTICES`."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as capture:
        os.dup2(capture.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            capture.seek(0)
            kept = [line for line in capture.read().decode(errors="replace").splitlines(True)
                    if not line.startswith(_PLACO_NOTICES)]
            if kept:
                sys.stderr.write("".join(kept))
                sys.stderr.flush()


@dataclass
class G1:
    """Both views of the robot, built together so they cannot disagree."""

    spec: mujoco.MjSpec
    robot: placo.HumanoidRobot
    joint_names: tuple[str, ...]


def load_g1(floor: bool = True, gains: G1JointGains = G1_GAINS,
            sole: G1SoleParams = G1_SOLE) -> G1:
    """The one loader: MuJoCo spec and placo robot from the same URDF text."""
    spec = mujoco_spec(floor=floor, gains=gains, sole=sole)
    robot = placo_robot(sole)
    names = tuple(j.name for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE)
    return G1(spec=spec, robot=robot, joint_names=names)
