"""The run monitor's contact-sensor gate sees exactly what reading every contact sees."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from models.g1 import PELVIS
from models.g1_world import build_humanoid_world
from models.mobile_manipulator import BASE_BODY, WHEEL_ACTUATORS, stow_qpos
from models.world import CONTACT_SENSOR_PREFIX, build_world
from scenarios.schema import Box
from sim.episodes.mm_hand_cases import table_scenario
from sim.metrics import RunMonitor


def _contact_sensors(model: mujoco.MjModel) -> list[str]:
    names = [model.sensor(i).name for i in range(model.nsensor)]
    return [n for n in names if n.startswith(CONTACT_SENSOR_PREFIX)]


def test_both_worlds_carry_one_contact_sensor_per_obstacle() -> None:
    scenario = table_scenario(extra_obstacles=(Box((0.5, -0.1), (0.6, 0.3), 0.2),))
    n = len(scenario.obstacles)
    assert len(_contact_sensors(build_world(scenario).compile())) == n
    g1 = dataclasses.replace(scenario, robot="humanoid", object=None)
    sensors = _contact_sensors(build_humanoid_world(g1).compile())
    assert len(sensors) == n and all(PELVIS in s for s in sensors)


def test_gated_monitor_counts_the_same_collisions_as_reading_every_contact() -> None:
    """Drive the base into a box, then back off and into it again: two onsets."""
    scenario = table_scenario(extra_obstacles=(Box((0.5, -0.1), (0.6, 0.3), 0.2),))
    gated_model = build_world(scenario).compile()
    spec = build_world(scenario)
    for sensor in list(spec.sensors):
        spec.delete(sensor)
    plain_model = spec.compile()
    assert plain_model.nsensor == 0
    runs = []
    for model in (gated_model, plain_model):
        data = mujoco.MjData(model)
        stow_qpos(model, data)
        monitor = RunMonitor(model, BASE_BODY)
        wheels = [model.actuator(a).id for a in WHEEL_ACTUATORS]
        touching_steps = 0
        for step in range(3000):
            speed = 6.0 if step < 1200 or step >= 1800 else -6.0
            data.ctrl[wheels] = speed
            mujoco.mj_step(model, data)
            monitor.after_step(data)
            touching_steps += bool(monitor.touching)
        runs.append((monitor.collisions, sorted(monitor.contact_pairs), touching_steps,
                     data.qpos.copy()))
    (gated, gated_pairs, gated_steps, q_gated), (plain, plain_pairs, plain_steps, q_plain) = runs
    np.testing.assert_array_equal(q_gated, q_plain)  # the sensors change no physics
    assert gated == plain >= 2
    assert gated_pairs == plain_pairs and gated_steps == plain_steps > 0
