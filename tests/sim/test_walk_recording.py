"""A G1 walk's recording: the robot's meshes, CoM/ZMP/DCM in the world, the support
polygon and the footsteps planned and placed, all read back from the file."""

from __future__ import annotations

import numpy as np
import pytest
from test_humanoid_runner import ACCEL, SPEED, TURN_RATE, _scenario
from test_recorder import read_entity

from sim.episodes.hand_plans import unicycle_plan
from sim.humanoid_runner import run_humanoid
from sim.recorder import RunRecorder
from sim.rrd_inspect import inspect_recording
from sim.walk_recording import convex_hull


def test_convex_hull_of_two_soles():
    left = np.array([[0.1, 0.13], [0.1, 0.07], [-0.1, 0.07], [-0.1, 0.13]])
    right = left + (0.2, -0.2)
    hull = convex_hull(np.vstack([left, right, [[0.05, 0.0]]]))  # an inner point too
    assert len(hull) == 6  # two corners of each sole are inside the other's span
    corners = {tuple(p) for p in np.round(np.vstack([left, right]), 9)}
    assert {tuple(p) for p in np.round(hull, 9)} <= corners
    area = 0.5 * abs(np.dot(hull[:, 0], np.roll(hull[:, 1], 1))
                     - np.dot(hull[:, 1], np.roll(hull[:, 0], 1)))
    assert area > 2 * 0.2 * 0.06
    assert convex_hull(np.zeros((3, 2))).shape == (1, 2)


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    plan = unicycle_plan([("line", 0.6)], SPEED, ACCEL, TURN_RATE)
    path = tmp_path_factory.mktemp("walk") / "walk.rrd"
    rec = RunRecorder(path, "walk", base_entity="robot/pelvis")
    result = run_humanoid(_scenario(plan), plan, recorder=rec)
    rec.close(result.to_dict())
    return path, result


def test_the_g1_is_drawn_from_its_meshes(walk):
    path, result = walk
    assert result.success
    entities = inspect_recording(path)["entities"]
    meshes = [e for e, v in entities.items() if "Mesh3D:vertex_positions" in v["components"]]
    assert len(meshes) >= 25  # pelvis, legs, torso, arms, hands
    pelvis = entities["/model/pelvis"]
    assert pelvis["rows"] == entities["/robot/pelvis"]["rows"]
    _, tr = read_entity(path, "model/pelvis")["Transform3D:translation"]
    np.testing.assert_allclose(np.ravel(tr[-1])[:2], result.final_base[:2], atol=0.02)


def test_com_zmp_dcm_and_the_support_polygon_follow_the_walk(walk):
    path, result = walk
    _, com = read_entity(path, "markers/com")["Transform3D:translation"]
    com = np.reshape(com, (-1, 3))
    assert 0.5 < com[:, 2].min() and com[:, 2].max() < 0.9  # the CoM at the G1's waist
    assert com[-1, 0] - com[0, 0] > 0.4  # it walked forward
    _, zmp = read_entity(path, "markers/zmp_planned")["Transform3D:translation"]
    zmp = np.reshape(zmp, (-1, 3))
    zmp_times, _ = read_entity(path, "markers/zmp_planned")["Transform3D:translation"]
    times, polygons = read_entity(path, "outlines/support_polygon")["LineStrips3D:strips"]
    # logged when it changes (a foot lands or lifts), not every frame
    assert 10 < len(polygons) < len(zmp) / 2
    # the polygon the viewer shows at each ZMP sample: the latest one logged
    latest = np.searchsorted(times, zmp_times, side="right") - 1
    inside = [_inside(z[:2], np.array(polygons[k][0])[:, :2]) for z, k in zip(zmp, latest,
                                                                                strict=True)]
    assert np.mean(inside) > 0.9  # the planned ZMP stays in the measured support polygon


def test_footsteps_placed_near_where_they_were_planned(walk):
    path, _ = walk
    planned = read_entity(path, "footsteps/planned")["LineStrips3D:strips"][1][0]
    placed = read_entity(path, "footsteps/placed")["LineStrips3D:strips"][1][0]
    centres = {name: np.array([np.mean(np.array(s)[:4, :2], axis=0) for s in strips])
               for name, strips in (("planned", planned), ("placed", placed))}
    assert len(centres["placed"]) >= 4
    # every placed foot lies within 5 cm of a planned footstep
    gaps = np.linalg.norm(centres["placed"][:, None] - centres["planned"][None], axis=2)
    assert gaps.min(axis=1).max() < 0.05


def _inside(point: np.ndarray, polygon: np.ndarray, margin: float = 0.01) -> bool:
    """`point` inside the closed convex polygon (counter-clockwise), up to `margin` m."""
    a, b = polygon[:-1], polygon[1:]
    edge, rel = b - a, point - a
    cross = edge[:, 0] * rel[:, 1] - edge[:, 1] * rel[:, 0]
    return bool(np.all(cross / np.maximum(np.linalg.norm(edge, axis=1), 1e-9) >= -margin))
