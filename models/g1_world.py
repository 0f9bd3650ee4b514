"""The humanoid's world for a scenario: the G1 with its floor plus the scenario's boxes.

The obstacles and the object come from models/world.py's `add_obstacles` / `add_object`
(same names and collision bits as the mobile manipulator's world, so metrics and the
recorder treat both alike); the floor is the G1's own, which only the soles touch (see
models/g1.py).

The G1's rubber hands have no fingers, so a grasp cannot be a squeeze. Each hand gets a
weld equality to the object, inactive at the start; controllers/humanoid_grasp.py may
switch it on only while that hand's geom touches the object, after writing the current
relative pose into it (so nothing jumps), which makes a grasp a physical event: no
contact, no grasp.
"""

from __future__ import annotations

import mujoco

from models.g1 import HANDS, PELVIS, mujoco_spec
from models.scene import Scenario
from models.world import (
    OBJECT_BODY,
    add_contact_sensors,
    add_event_boxes,
    add_object,
    add_obstacles,
)

GRASP_WELDS = {side: f"{side}_grasp_weld" for side in HANDS}


def build_humanoid_world(scenario: Scenario) -> mujoco.MjSpec:
    """G1 + floor + static obstacle boxes (+ the object and the two inactive grasp welds)."""
    spec = mujoco_spec(floor=True)
    spec.modelname = scenario.name
    spec.worldbody.add_light(name="sun", pos=[0, 0, 3], dir=[0, 0, -1])
    add_contact_sensors(spec, PELVIS, add_obstacles(spec, scenario.obstacles)
                        + add_event_boxes(spec, scenario.events))
    if scenario.object is not None:
        add_object(spec, scenario.object)
        for side, link in HANDS.items():
            weld = spec.add_equality(name=GRASP_WELDS[side], type=mujoco.mjtEq.mjEQ_WELD,
                                     objtype=mujoco.mjtObj.mjOBJ_BODY, name1=link,
                                     name2=OBJECT_BODY, active=False)
            # anchor 0 (the spec's default data is a joint polynomial, 0 1 0 ...), relpose
            # written at activation, torque scale 1
            weld.data = [0.0] * 10 + [1.0, 0.0]
    return spec
