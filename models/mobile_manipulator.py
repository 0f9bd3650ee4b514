"""The mobile manipulator as an MjSpec: a Create 2 sized base with an OWI-535-like arm.

Every number comes from models/mobile_manipulator_params.py, so this model and the
planner's numpy ArmModel agree by construction; tests/models checks they do (grip site
against ArmModel.forward). The base body's frame sits on the floor under the base centre,
x forward, y left, so its pose *is* the unicycle state (x, y, theta).

Collision filtering: robot geoms never collide with each other (contype ROBOT,
conaffinity WORLD); the world's static geoms collide with the robot only; the object
collides with everything. See models/world.py for the world's side of the bitmasks.
"""

from __future__ import annotations

import mujoco
import numpy as np

from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from planner.planar import yaw_of_matrix

# Collision bitmasks shared with models/world.py.
WORLD_BIT = 1
ROBOT_BIT = 2

BASE_BODY = "base"
BASE_SITE = "base_centre"
GRIP_SITE = "grip"
ARM_JOINTS = ("arm_yaw", "arm_shoulder", "arm_elbow", "arm_wrist")
ARM_BODIES = ("arm_turret", "upper_arm", "forearm", "hand")
FINGER_JOINTS = ("finger_left", "finger_right")
FINGER_PADS = ("finger_left_pad", "finger_right_pad")
WHEEL_JOINTS = ("wheel_left", "wheel_right")
WHEEL_ACTUATORS = ("wheel_left_motor", "wheel_right_motor")
ARM_ACTUATORS = tuple(f"{j}_servo" for j in ARM_JOINTS)
FINGER_ACTUATORS = tuple(f"{j}_servo" for j in FINGER_JOINTS)

_PITCH_AXIS = (0.0, -1.0, 0.0)  # positive pitch raises a link that points along +x
_PAD_HALF = (0.02, 0.004, 0.010)  # finger pad half extents (along, across, vertical)
_PALM_HALF = (0.03, 0.03, 0.012)


def build_mobile_manipulator(params: MobileManipulatorParams = MOBILE_MANIPULATOR
                             ) -> mujoco.MjSpec:
    """A standalone spec of the robot (no floor); world.py attaches it at the start pose."""
    spec = mujoco.MjSpec()
    spec.modelname = "mobile_manipulator"
    spec.compiler.degree = False  # joint ranges are radians
    add_mobile_manipulator(spec, spec.worldbody, params)
    return spec


def arm_ik_model(params: MobileManipulatorParams = MOBILE_MANIPULATOR) -> mujoco.MjModel:
    """The arm alone on a base fixed at the origin: the model the arm IK solves on.

    Same bodies, sites and joint limits as the simulated robot (built by the same code),
    but only the four arm joints move: in base-frame coordinates the base's DoFs are not
    variables of the IK at all (frozen), and the QP stays four-dimensional.
    """
    spec = build_mobile_manipulator(params)
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for joint in list(spec.joints):
        if joint.name not in ARM_JOINTS:
            spec.delete(joint)
    return spec.compile()


def add_mobile_manipulator(spec: mujoco.MjSpec, parent: mujoco.MjsBody,
                           params: MobileManipulatorParams = MOBILE_MANIPULATOR,
                           pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> mujoco.MjsBody:
    """Add the robot under `parent` at planar pose (x, y, theta); returns the base body.

    The spec must compile angles in radians (spec.compiler.degree = False)."""
    if spec.compiler.degree:
        raise ValueError("the robot's joint ranges are radians: set spec.compiler.degree = False")
    b = params.base
    x, y, theta = pose
    base = parent.add_body(name=BASE_BODY, pos=[x, y, 0.0],
                           quat=[np.cos(theta / 2), 0.0, 0.0, np.sin(theta / 2)])
    base.add_freejoint(name="base_free")
    _robot_geom(base, name="base_shell", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                size=[b.radius, (b.height - 0.02) / 2, 0], pos=[0, 0, (b.height + 0.02) / 2],
                mass=b.mass - 2 * b.wheel_mass - 0.02, rgba=[0.3, 0.3, 0.35, 1])
    base.add_site(name=BASE_SITE, pos=[0, 0, b.height / 2], size=[0.01, 0, 0])

    for side, sign in (("left", 1.0), ("right", -1.0)):
        wheel = base.add_body(name=f"wheel_{side}_link",
                              pos=[0, sign * b.wheel_separation / 2, b.wheel_radius])
        wheel.add_joint(name=f"wheel_{side}", type=mujoco.mjtJoint.mjJNT_HINGE,
                        axis=[0, 1, 0], armature=0.002, damping=0.0)
        # A sphere touches the floor in one point, so turning does not scrub (notes).
        _robot_geom(wheel, name=f"wheel_{side}_tyre", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                    size=[b.wheel_radius, 0, 0], mass=b.wheel_mass, friction=[1.0, 0.005, 1e-4],
                    rgba=[0.1, 0.1, 0.1, 1])
    for name, cx in (("caster_front", 0.7 * b.radius), ("caster_rear", -0.7 * b.radius)):
        _robot_geom(base, name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE,
                    size=[b.caster_radius, 0, 0], pos=[cx, 0, b.caster_radius], mass=0.01,
                    friction=[0, 0, 0], condim=1, priority=1, rgba=[0.6, 0.6, 0.6, 1])

    _add_arm(base, params)
    _add_actuators(spec, params)
    return base


def _add_arm(base: mujoco.MjsBody, params: MobileManipulatorParams) -> None:
    a = params.arm
    shoulder_above_mount = a.shoulder_height - a.mount_height
    turret = base.add_body(name="arm_turret", pos=[a.mount_xy[0], a.mount_xy[1], a.mount_height],
                           gravcomp=1.0)
    turret.add_joint(name="arm_yaw", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                     range=list(a.yaw_limits), armature=a.joint_armature, damping=0.05)
    _robot_geom(turret, name="arm_turret_housing", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                size=[0.03, shoulder_above_mount / 2, 0], pos=[0, 0, shoulder_above_mount / 2],
                mass=a.link_mass[0], rgba=[0.9, 0.6, 0.1, 1])

    links = (("upper_arm", "arm_shoulder", a.shoulder_limits, a.upper_arm, a.link_mass[1]),
             ("forearm", "arm_elbow", a.elbow_limits, a.forearm, a.link_mass[2]))
    parent, offset = turret, [0.0, 0.0, shoulder_above_mount]
    for body_name, joint, limits, length, mass in links:
        body = parent.add_body(name=body_name, pos=offset, gravcomp=1.0)
        body.add_joint(name=joint, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(_PITCH_AXIS),
                       range=list(limits), armature=a.joint_armature, damping=0.05)
        _robot_geom(body, name=f"{body_name}_link", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                    fromto=[0, 0, 0, length, 0, 0], size=[a.link_radius, 0, 0], mass=mass,
                    rgba=[0.9, 0.6, 0.1, 1])
        parent, offset = body, [length, 0.0, 0.0]

    hand = parent.add_body(name="hand", pos=offset, gravcomp=1.0)
    hand.add_joint(name="arm_wrist", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(_PITCH_AXIS),
                   range=list(a.wrist_limits), armature=a.joint_armature, damping=0.05)
    palm_front = a.hand - 0.035  # leaves room for a 6 cm box between the fingers
    _robot_geom(hand, name="hand_palm", type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[palm_front / 2, _PALM_HALF[1], _PALM_HALF[2]], pos=[palm_front / 2, 0, 0],
                mass=a.link_mass[3], rgba=[0.2, 0.2, 0.2, 1])
    hand.add_site(name=GRIP_SITE, pos=[a.hand, 0, 0], size=[0.006, 0, 0],
                  rgba=[1, 0, 0, 1])
    for joint, pad, sign in (("finger_left", "finger_left_pad", 1.0),
                             ("finger_right", "finger_right_pad", -1.0)):
        finger = hand.add_body(name=f"{joint}_link", pos=[a.hand, 0, 0], gravcomp=1.0)
        # q = 0: pads touch in the middle; q = finger_opening: fully open.
        finger.add_joint(name=joint, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, sign, 0],
                         range=[0.0, a.finger_opening], armature=0.005, damping=0.5)
        _robot_geom(finger, name=pad, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(_PAD_HALF),
                    pos=[0, sign * _PAD_HALF[1], 0], mass=a.finger_mass, condim=6,
                    friction=[1.2, 0.02, 0.002], rgba=[0.8, 0.1, 0.1, 1])


def _add_actuators(spec: mujoco.MjSpec, params: MobileManipulatorParams) -> None:
    b, a = params.base, params.arm
    for joint, name in zip(WHEEL_JOINTS, WHEEL_ACTUATORS, strict=True):
        act = spec.add_actuator(name=name, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=b.wheel_kv)
        act.ctrlrange = [-b.wheel_max_speed, b.wheel_max_speed]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-b.wheel_torque, b.wheel_torque]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    for joint, name, limits in zip(ARM_JOINTS, ARM_ACTUATORS, a.joint_limits, strict=True):
        act = spec.add_actuator(name=name, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=a.joint_kp, dampratio=1.0)
        act.ctrlrange = list(limits)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-a.joint_torque, a.joint_torque]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    for joint, name in zip(FINGER_JOINTS, FINGER_ACTUATORS, strict=True):
        act = spec.add_actuator(name=name, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=a.finger_kp, dampratio=1.0)
        act.ctrlrange = [-0.01, a.finger_opening]  # a target past closed keeps squeezing
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-a.finger_force, a.finger_force]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE


def _robot_geom(body: mujoco.MjsBody, **kwargs: object) -> mujoco.MjsGeom:
    kwargs.setdefault("contype", ROBOT_BIT)
    kwargs.setdefault("conaffinity", WORLD_BIT)
    return body.add_geom(**kwargs)


class BaseReader:
    """The measured base pose and twist, with the body and dof resolved once: controllers
    read them every tick."""

    def __init__(self, model: mujoco.MjModel):
        self.body = model.body(BASE_BODY).id
        self.dof = int(model.joint("base_free").dofadr[0])

    def pose(self, data: mujoco.MjData) -> tuple[float, float, float]:
        """Planar base pose (x, y, theta) from the base body's frame."""
        p, rot = data.xpos[self.body], data.xmat[self.body]
        return float(p[0]), float(p[1]), yaw_of_matrix(rot)

    def twist(self, data: mujoco.MjData) -> tuple[float, float, float]:
        """Planar base velocity (vx, vy, omega) in the world frame."""
        v = data.qvel
        d = self.dof
        return float(v[d]), float(v[d + 1]), float(v[d + 5])


def base_pose(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Measured planar base pose (x, y, theta) from the base body's frame."""
    return np.array(BaseReader(model).pose(data))


def base_twist(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Measured planar base velocity (vx, vy, omega) in the world frame."""
    return np.array(BaseReader(model).twist(data))


def stow_qpos(model: mujoco.MjModel, data: mujoco.MjData,
              params: MobileManipulatorParams = MOBILE_MANIPULATOR) -> None:
    """Put the arm in its stow pose with the fingers open, and its servos there too."""
    for joint, act, q in zip(ARM_JOINTS, ARM_ACTUATORS, params.arm.stow, strict=True):
        data.qpos[model.joint(joint).qposadr[0]] = q
        data.ctrl[model.actuator(act).id] = q
    for joint, act in zip(FINGER_JOINTS, FINGER_ACTUATORS, strict=True):
        data.qpos[model.joint(joint).qposadr[0]] = params.arm.finger_opening
        data.ctrl[model.actuator(act).id] = params.arm.finger_opening
