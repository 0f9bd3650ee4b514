"""The G1's reaching arm and its contact-gated grasp weld, without a full walk.

The weld must never switch on without hand-object contact (MuJoCo's own contact list),
must not move anything when it does, and the arm must pick the planner's side.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from controllers.humanoid_arm import HumanoidArm
from controllers.humanoid_grasp import WeldGrasp
from controllers.zmp_walker import ZmpWalker
from models.g1 import HAND_GEOMS, HANDS, placo_robot
from models.g1_arm import ARM_POSTURE
from models.g1_world import GRASP_WELDS, build_humanoid_world
from models.world import OBJECT_BODY
from scenarios.schema import load_scenario
from sim.episodes.hand_plans import manipulation_walk_plan


@pytest.fixture(scope="module")
def world():
    scenario = load_scenario("humanoid_remove_object")
    model = build_humanoid_world(scenario).compile()
    return scenario, model


def _standing(model):
    data = mujoco.MjData(model)
    walker = ZmpWalker(model, data, placo_robot())
    data.qpos[:] = walker.initial_qpos(0.0, 0.0, 0.0)
    mujoco.mj_forward(model, data)
    return data, walker


def _object_qpos(model, data, pos):
    adr = model.jnt_qposadr[model.body_jntadr[model.body(OBJECT_BODY).id]]
    data.qpos[adr:adr + 3] = pos
    data.qpos[adr + 3:adr + 7] = [1.0, 0.0, 0.0, 0.0]
    mujoco.mj_forward(model, data)


def test_the_world_has_inactive_welds_and_colliding_rubber_hands(world):
    _, model = world
    for side in HANDS:
        eq = model.equality(GRASP_WELDS[side]).id
        assert model.eq_type[eq] == mujoco.mjtEq.mjEQ_WELD
        assert not model.eq_active0[eq]
        geom = model.geom(HAND_GEOMS[side])
        assert geom.contype[0] != 0   # the hand collides (the URDF's hand has no collision)


def test_weld_is_refused_without_contact_and_holds_in_place_with_it(world):
    scenario, _ = world
    model = build_humanoid_world(scenario).compile()   # its own: the weld writes eq_data
    data, _ = _standing(model)
    grasp = WeldGrasp(model)
    # the object on its table, 1.7 m away: no contact, no weld
    assert not grasp.touching(data, "left")
    assert not grasp.activate(data, "left")
    assert grasp.refusals == 1 and not grasp.active
    assert not data.eq_active.any()
    # put the object just inside the left hand's geom: MuJoCo reports the contact
    hand = model.geom(HAND_GEOMS["left"]).id
    centre = data.geom_xpos[hand]
    R = data.geom_xmat[hand].reshape(3, 3)
    extent = model.geom_aabb[hand][3:]
    # along the hand's local -z, 2.5 cm box half-width plus the hull's half-extent, 2 mm deep
    normal = -R[:, 2]
    for depth in (0.02, -0.002):   # first 2 cm apart, then 2 mm of penetration
        _object_qpos(model, data, centre + normal * (extent[2] + 0.04 + depth))
        mujoco.mj_collision(model, data)
        if depth > 0:
            assert grasp.hand_distance(data, "left") > grasp.touch_distance
            assert not grasp.touching(data, "left") and not grasp.activate(data, "left")
    assert grasp.hand_distance(data, "left") < grasp.touch_distance
    assert grasp.touching(data, "left")
    assert grasp.activate(data, "left")
    assert data.eq_active[model.equality(GRASP_WELDS["left"]).id]
    assert grasp.side == "left" and grasp.activations == 1
    # switching it on moved nothing: the weld's own residual is the hold gap at most
    mujoco.mj_forward(model, data)
    rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert rows.sum() == 6
    assert np.abs(data.efc_pos[rows][:3]).max() < 0.01
    assert grasp.stretch(data) < 0.01
    grasp.update(data)
    assert grasp.active and grasp.breaks == 0  # held where it is
    # the object slips 3 cm out of the hand and the weld's pose with it (sim/disturbances'
    # object_slip): not stretched, but the hand no longer touches it, so it lets go
    eq = model.equality(GRASP_WELDS["left"]).id
    _object_qpos(model, data, centre + normal * (extent[2] + 0.04 + 0.03))
    model.eq_data[eq, 3:6] = grasp._relative_pose(data, "left")[0]
    assert grasp.stretch(data) < 1e-9 and grasp.hand_distance(data, "left") > 0.02
    grasp.update(data)
    assert not grasp.active and grasp.breaks == 1 and not data.eq_active.any()
    _object_qpos(model, data, centre + normal * (extent[2] + 0.04 - 0.002))
    mujoco.mj_collision(model, data)
    assert grasp.activate(data, "left")
    grasp.release(data)
    assert not data.eq_active.any() and not grasp.active


@pytest.mark.parametrize("y, side", [(0.46, "left"), (-0.46, "right")])
def test_the_arm_on_the_objects_side_reaches(world, y, side):
    scenario, model = world
    data, _ = _standing(model)
    _object_qpos(model, data, (1.7, y, 0.74))
    plan = manipulation_walk_plan(3.4, 1.45, 0.15, 0.08, 0.3, 4.0)
    arm = HumanoidArm(model, data, plan, WeldGrasp(model))
    assert arm.side == side


def test_walker_posture_is_the_one_defined_for_the_planner(world):
    _, model = world
    _, walker = _standing(model)
    targets = walker.upper_body.posture_targets
    held = {**targets["left"], **targets["right"]}
    for name, q in ARM_POSTURE.items():
        assert held[name] == pytest.approx(q)


def test_hand_targets_follow_the_measured_pelvis_roll(world):
    """A push that rolls the robot over its stance foot (placo's pelvis stays upright)
    drops a hand 0.5 m out to the side by 0.5 sin(roll): the target sent to placo rises by
    as much, so the hand stays where the arm means it to be."""
    scenario, model = world
    data, walker = _standing(model)
    _object_qpos(model, data, (1.7, 0.46, 0.74))
    plan = manipulation_walk_plan(3.4, 1.45, 0.15, 0.08, 0.3, 4.0)
    arm = HumanoidArm(model, data, plan, WeldGrasp(model))
    pelvis = data.xpos[model.body("pelvis").id].copy()
    target = np.append(pelvis + [0.0, 0.5, 0.0], 1.0)
    upright = arm._base_error(walker) @ target
    roll = 0.15
    data.qpos[3:7] = [np.cos(-roll / 2), np.sin(-roll / 2), 0.0, 0.0]   # left side down
    mujoco.mj_forward(model, data)
    rolled = arm._base_error(walker) @ target
    assert rolled[2] - upright[2] == pytest.approx(0.5 * np.sin(roll), abs=1e-6)
    assert rolled[1] - upright[1] == pytest.approx(0.5 * (np.cos(roll) - 1.0), abs=1e-6)


def test_a_hand_that_touched_the_box_presses_where_it_touched(world):
    """Once the hand touches the box it holds that spot until the weld closes, and the
    box counts as reached: a box pushed along by the pressing hand (the gait's sway) is
    not chased, which dragged it off its table, nor given up as out of reach."""
    scenario, model = world
    data, _ = _standing(model)
    _object_qpos(model, data, (1.7, 0.46, 0.74))   # 1.7 m ahead: far out of reach
    plan = manipulation_walk_plan(3.4, 1.45, 0.15, 0.08, 0.3, 4.0)
    arm = HumanoidArm(model, data, plan, WeldGrasp(model))
    hand = data.site_xpos[arm._site[arm.side]].copy()
    arm.phase, arm.tau = "descend", 0.6
    arm._advance(1.0, 0.6, 0.01)
    assert arm._far_since == 1.0                     # untouched: out of reach
    arm._touch_z, arm._touch_xy = 0.83, np.array([1.7, 0.46])
    _object_qpos(model, data, (1.68, 0.43, 0.74))    # the pressed box slides 3.6 cm
    arm._advance(1.01, 0.61, 0.01)
    assert arm._far_since is None                    # touched: reached
    target = arm._target(1.01, hand)
    assert target[:2] == pytest.approx([1.7, 0.46])
    assert target[2] >= 0.83 - arm.s.press          # no deeper than the press
