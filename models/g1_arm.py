"""The G1's arms as plain data, read from the same URDF the simulator loads.

The planner's numpy arm model (planner/primitives/serial_arm.py) and its ZMP check are
built from this, so the reach and the masses the planner assumes are the robot's own.
The waist joints are held at zero (the walker keeps the trunk upright), so everything
from the pelvis to each shoulder folds into one fixed transform.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from models.g1 import HAND_OFFSET, HANDS, PELVIS, URDF_PATH

SIDES = ("left", "right")
#: pelvis height above the floor while walking, with the walker's crouch (measured in
#: MuJoCo with the walk recipe: 0.685-0.699 m, median 0.694; tests/models/test_g1_arm.py)
PELVIS_HEIGHT = 0.69


def _posture() -> dict[str, float]:
    out = {}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        out.update({f"{side}_shoulder_pitch_joint": 0.2, f"{side}_shoulder_roll_joint": 0.25 * sign,
                    f"{side}_shoulder_yaw_joint": 0.0, f"{side}_elbow_joint": 0.9,
                    f"{side}_wrist_roll_joint": 0.0, f"{side}_wrist_pitch_joint": 0.0,
                    f"{side}_wrist_yaw_joint": 0.0})
    return out


#: the arms' posture while walking (the walker holds it; the planner stows the arm there)
ARM_POSTURE: dict[str, float] = _posture()


@dataclass(frozen=True)
class G1ManipulationParams:
    """How a humanoid grasp unfolds in tau and what the planner allows while it does."""

    duration: float = 4.0          # s for tau 0 -> 1 at the full rate
    # m/s walking while manipulating. benchmarks/g1_grasp_speed_sweep.py, 2026-12-15, the
    # push-recovering 0.35 m/s gait, straight passes of humanoid_remove_object, tau timed to
    # the box +-5 cm, box +-2 cm (seeds 0-3 of the sweep pooled):
    #   0.10: 6/6 | 0.15: 24/26 (2 falls) | 0.18: 12/12 | 0.20: 26/26 | 0.22: 10/10 |
    #   0.25: 5/6 (1 dropped)
    # `batch humanoid_remove_object --seeds 10 --mode parallel` (done s; sequential 14.57):
    #   0.10: 10/10, 13.10 | 0.18: 10/10, 11.98 | 0.20: 9/10 (seed 4: grasp_failed, then
    #   replan_failed), 11.67. The limit stays below 0.20, where the planner's own passes
    #   lost a grasp that the hand-built ones never did.
    max_base_speed: float = 0.18
    engage_tau: float = 0.55       # from here on the hand must reach the object
    close_tau: float = 0.80        # the grasp closes between close_tau and 1
    lift_height: float = 0.08      # m the object rises as tau reaches 1 (balance check)
    # m from the hand's grip point (its site) down to its underside: the hand takes the
    # object from above, so the grip point stops this far above the object's top, the
    # height the planner's reach grids are solved at (sim/robots/humanoid.py)
    hand_depth: float = 0.045
    # share of the grid's reach the trigger trusts: at 0.95 (trusted 0.556 m) the plans pass
    # at the arm's very limit and humanoid_remove_object seed 0 parallel dropped the box
    # (object_dropped) once the informed sampler moved its pass; 0.92 took seeds 0-2 in
    # both modes (tests/sim/test_humanoid_grasp.py)
    reach_margin: float = 0.92
    min_turn_radius: float = 0.8   # m while manipulating
    zmp_margin: float = 0.01       # m inside the support polygon
    min_surface: float = 0.6       # m: manipulable objects stand on surfaces this high...
    max_surface: float = 0.9       # ... up to this
    max_object_mass: float = 2.0   # kg


G1_MANIPULATION = G1ManipulationParams()


@dataclass(frozen=True)
class ArmJointData:
    name: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    limits: tuple[float, float]
    link_mass: float                      # mass of the link the joint moves
    link_com: tuple[float, float, float]  # its centre of mass in the link frame


@dataclass(frozen=True)
class ArmData:
    side: str
    mount: np.ndarray                 # 4x4: pelvis frame -> frame of the first joint's parent
    joints: tuple[ArmJointData, ...]
    hand_offset: tuple[float, float, float]
    hand_mass: float                  # the rubber hand fixed on the last link
    hand_com: tuple[float, float, float]
    robot_mass: float


def _vec(text: str | None) -> tuple[float, float, float]:
    return tuple(float(v) for v in (text or "0 0 0").split())


def transform(xyz: tuple[float, ...], rpy: tuple[float, ...]) -> np.ndarray:
    """URDF origin as a 4x4 (rotation Rz(yaw) Ry(pitch) Rx(roll))."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    t = np.eye(4)
    t[:3, :3] = np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                          [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                          [-sp, cp * sr, cp * cr]])
    t[:3, 3] = xyz
    return t


@lru_cache(maxsize=2)
def arm_data(side: str) -> ArmData:
    """The chain pelvis -> shoulder pitch ... wrist yaw of one arm, from the URDF."""
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}")
    root = ET.parse(URDF_PATH).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    chain = []
    link = HANDS[side]
    while link != PELVIS:
        joint = by_child[link]
        chain.append(joint)
        link = joint.find("parent").get("link")
    chain.reverse()
    mount = np.eye(4)
    joints = []
    for joint in chain:
        origin = joint.find("origin")
        xyz, rpy = _vec(origin.get("xyz")), _vec(origin.get("rpy"))
        name = joint.get("name")
        if name.startswith("waist") or joint.get("type") == "fixed":
            mount = mount @ transform(xyz, rpy)  # held at zero: a fixed offset
            continue
        limit = joint.find("limit")
        inertial = links[joint.find("child").get("link")].find("inertial")
        joints.append(ArmJointData(
            name=name, xyz=xyz, rpy=rpy, axis=_vec(joint.find("axis").get("xyz")),
            limits=(float(limit.get("lower")), float(limit.get("upper"))),
            link_mass=float(inertial.find("mass").get("value")),
            link_com=_vec(inertial.find("origin").get("xyz"))))
    hand_joint = next(j for j in root.findall("joint")
                      if j.find("parent").get("link") == HANDS[side]
                      and "hand" in j.find("child").get("link"))
    hand_link = links[hand_joint.find("child").get("link")].find("inertial")
    hand_origin = transform(_vec(hand_joint.find("origin").get("xyz")),
                            _vec(hand_joint.find("origin").get("rpy")))
    hand_com = hand_origin @ np.array([*_vec(hand_link.find("origin").get("xyz")), 1.0])
    total = sum(float(lk.find("inertial/mass").get("value")) for lk in links.values()
                if lk.find("inertial") is not None)
    return ArmData(side=side, mount=mount, joints=tuple(joints), hand_offset=HAND_OFFSET,
                   hand_mass=float(hand_link.find("mass").get("value")),
                   hand_com=tuple(float(v) for v in hand_com[:3]), robot_mass=total)
