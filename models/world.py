"""A scenario's world as an MjSpec: floor, obstacle and table boxes, the object, the robot.

The floor, obstacle and object helpers take a spec and know no robot, so the humanoid's
world can reuse them. Static world geoms collide with robots and the object but not with
each other (bitmasks from models/mobile_manipulator.py); the object collides with
everything. Contacts use an elliptic cone with a high impratio because the grasp is held by
friction alone (notes/mobile-manipulator.md: it slips 2 mm instead of 15 mm).
"""

from __future__ import annotations

from collections.abc import Iterable

import mujoco

from models.events import AddObstacle
from models.mobile_manipulator import BASE_BODY, ROBOT_BIT, WORLD_BIT, add_mobile_manipulator
from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from models.scene import Box, ObjectSpec, Scenario

FLOOR_GEOM = "floor"
OBSTACLE_PREFIX = "obstacle_"
OBJECT_BODY = "object"
OBJECT_GEOM = "object_box"
TIMESTEP = 0.002
CONTACT_SENSOR_PREFIX = "contact_"
EVENT_BOX_PREFIX = f"{OBSTACLE_PREFIX}event_"
EVENT_BODY_PREFIX = "event_box_"
PARKED_Z = -5.0  # m: where an event's box waits, below the floor, until it appears


def new_world_spec(name: str = "world", timestep: float = TIMESTEP) -> mujoco.MjSpec:
    """An empty spec with the physics options every robot's world shares."""
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.degree = False  # every angle in this project is in radians
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.worldbody.add_light(name="sun", pos=[0, 0, 3], dir=[0, 0, -1])
    return spec


def add_floor(spec: mujoco.MjSpec, size: float = 20.0) -> mujoco.MjsGeom:
    return spec.worldbody.add_geom(name=FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE,
                                   size=[size, size, 0.1], friction=[1.0, 0.005, 1e-4],
                                   contype=WORLD_BIT, conaffinity=ROBOT_BIT,
                                   rgba=[0.85, 0.85, 0.8, 1])


def add_obstacles(spec: mujoco.MjSpec, boxes: Iterable[Box]) -> list[mujoco.MjsGeom]:
    """Axis-aligned boxes standing on the floor, named obstacle_0, obstacle_1, ..."""
    geoms = []
    for i, box in enumerate(boxes):
        half = [(box.max[0] - box.min[0]) / 2, (box.max[1] - box.min[1]) / 2, box.height / 2]
        centre = [(box.max[0] + box.min[0]) / 2, (box.max[1] + box.min[1]) / 2, box.height / 2]
        geoms.append(spec.worldbody.add_geom(
            name=f"{OBSTACLE_PREFIX}{i}", type=mujoco.mjtGeom.mjGEOM_BOX, size=half, pos=centre,
            friction=[0.8, 0.005, 1e-4], contype=WORLD_BIT, conaffinity=ROBOT_BIT,
            rgba=[0.55, 0.4, 0.3, 1]))
    return geoms


def add_event_boxes(spec: mujoco.MjSpec, events: Iterable[object]) -> list[mujoco.MjsGeom]:
    """One box per `add_obstacle` event, allocated at build time because a compiled model
    cannot grow: a mocap body `event_box_<i>` (so it can move without a joint) holding the
    geom obstacle_event_<i> (so the run monitor counts a robot touching it as a collision),
    parked below the floor, colliding with nothing and invisible until
    sim/disturbances.py moves it into place and sets its collision bits."""
    geoms = []
    for i, event in enumerate(e for e in events if isinstance(e, AddObstacle)):
        half = [(event.max[0] - event.min[0]) / 2, (event.max[1] - event.min[1]) / 2,
                event.height / 2]
        body = spec.worldbody.add_body(name=f"{EVENT_BODY_PREFIX}{i}", mocap=True,
                                       pos=[0.0, 0.0, PARKED_Z])
        geoms.append(body.add_geom(
            name=f"{EVENT_BOX_PREFIX}{i}", type=mujoco.mjtGeom.mjGEOM_BOX, size=half,
            friction=[0.8, 0.005, 1e-4], contype=0, conaffinity=0,
            rgba=[0.8, 0.3, 0.3, 0.0]))
    return geoms


def contact_sensor_name(root: str, obstacle: str) -> str:
    return f"{CONTACT_SENSOR_PREFIX}{root}_{obstacle}"


def add_contact_sensors(spec: mujoco.MjSpec, root: str,
                        obstacles: Iterable[mujoco.MjsGeom]) -> None:
    """One contact sensor per obstacle counting its contacts with the robot below `root`.

    They cost almost nothing inside mj_step and let the run monitor (sim/metrics.py) see,
    on every physics step, whether any robot-obstacle contact exists at all without reading
    the contact list from Python; only when one does is the list read, pair by pair.
    """
    for geom in obstacles:
        spec.add_sensor(name=contact_sensor_name(root, geom.name),
                        type=mujoco.mjtSensor.mjSENS_CONTACT,
                        objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=root,
                        reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=geom.name,
                        intprm=[1, 0, 1])  # data "found", no reduction, one slot


def add_object(spec: mujoco.MjSpec, obj: ObjectSpec) -> mujoco.MjsBody:
    """The object: a free box with torsional and rolling friction (condim 6) for the grasp."""
    body = spec.worldbody.add_body(name=OBJECT_BODY, pos=list(obj.position))
    body.add_freejoint(name="object_free")
    body.add_geom(name=OBJECT_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=[s / 2 for s in obj.size], mass=obj.mass, condim=6,
                  friction=[1.0, 0.02, 0.002], contype=WORLD_BIT | ROBOT_BIT,
                  conaffinity=WORLD_BIT | ROBOT_BIT, rgba=[0.1, 0.5, 0.9, 1])
    return body


def build_world(scenario: Scenario, params: MobileManipulatorParams = MOBILE_MANIPULATOR
                ) -> mujoco.MjSpec:
    """The mobile manipulator's world for `scenario`; call .compile() for the MjModel."""
    spec = new_world_spec(scenario.name)
    add_floor(spec)
    add_contact_sensors(spec, BASE_BODY, add_obstacles(spec, scenario.obstacles)
                        + add_event_boxes(spec, scenario.events))
    if scenario.object is not None:
        add_object(spec, scenario.object)
    start = scenario.start
    add_mobile_manipulator(spec, spec.worldbody, params, (start.x, start.y, start.theta))
    return spec
