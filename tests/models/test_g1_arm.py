"""The planner's G1 arm model agrees with the MuJoCo model built from the same URDF,
and its pelvis height is the one the walker actually walks at."""

import dataclasses

import mujoco
import numpy as np
import pytest

from models.g1 import HAND_SITES, mujoco_spec
from models.g1_arm import PELVIS_HEIGHT, arm_data, transform
from sim.robots.humanoid import humanoid_arms


@pytest.fixture(scope="module")
def g1():
    model = mujoco_spec(floor=False).compile()
    return model, mujoco.MjData(model)


@pytest.mark.parametrize("side", ["left", "right"])
def test_forward_kinematics_matches_mujoco(g1, side):
    model, data = g1
    arms = humanoid_arms(0.79)
    arm = arms.arms[side]
    joints = [j.name for j in arm_data(side).joints]
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = rng.uniform(arm.limits[:, 0], arm.limits[:, 1])
        data.qpos[:] = 0.0
        data.qpos[:7] = [0.0, 0.0, PELVIS_HEIGHT, 1.0, 0.0, 0.0, 0.0]
        for name, value in zip(joints, q, strict=True):
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
        mujoco.mj_kinematics(model, data)
        site = data.site_xpos[model.site(HAND_SITES[side]).id]
        assert np.allclose(arm.forward(q)[0], site, atol=1e-6)


def test_reach_grid_solutions_put_the_hand_on_the_grid_points():
    arms = humanoid_arms(0.79)
    grid = arms.grids["left"]
    ix, iy = np.nonzero(grid.ok)
    pts = grid.arm.forward(grid.q[ix, iy])
    assert np.allclose(pts[:, 2], 0.79, atol=0.005)
    assert np.allclose(pts[:, 0], grid.xs[ix], atol=0.005)
    assert grid.ok.sum() > 100  # a real workspace, not a sliver
    assert arms.horizontal_reach(0.79) > 0.4


def test_the_reach_grids_are_solved_where_the_hand_grips_the_box_from_above():
    """The G1's hand comes down onto the box's top, its grip point hand_depth above it:
    the planner's reach is that point's, the one the arm controller's descend_reach is
    measured to. A box 8 cm deeper on humanoid_remove_object's table (0.54 m beside a
    pelvis as close as the footprint lets it come) is then in the planner's reach where
    the hand controller goes down to it; at the box's centre height it was not."""
    from controllers.humanoid_arm import ARM_SETTINGS
    from models.g1_arm import G1_MANIPULATION
    from scenarios.schema import load_scenario
    from sim.robots.humanoid import GRID_QUANTUM, manipulation

    scenario = load_scenario("humanoid_remove_object")
    obj = scenario.object
    grip = obj.position[2] + obj.size[2] / 2 + G1_MANIPULATION.hand_depth
    arms = manipulation(scenario).arm
    assert arms.grip_height == pytest.approx(grip, abs=GRID_QUANTUM / 2)
    assert arms.height == obj.position[2]
    # a box measured a fraction of a millimetre off is looked up on the same grids
    nudged = dataclasses.replace(scenario, object=dataclasses.replace(
        obj, position=(obj.position[0], obj.position[1], obj.position[2] - 0.0004)))
    assert manipulation(nudged).arm.grids is arms.grids
    assert ARM_SETTINGS.hand_depth == G1_MANIPULATION.hand_depth
    grid = arms.grids["left"]
    ix, iy = np.nonzero(grid.ok)
    assert np.allclose(grid.arm.forward(grid.q[ix, iy])[:, 2], grip, atol=0.005)
    deep = np.array([[0.0, 0.54]])
    assert arms.reachable(np.array([[0.0, 0.54, grip]]))[0]
    assert not humanoid_arms(obj.position[2]).grids["left"].reachable(deep)[0]
    # the controller's check: the shoulder (pelvis frame, from the URDF chain) within
    # descend_reach of the grip point
    left = arm_data("left")
    shoulder = (left.mount @ transform(left.joints[0].xyz, left.joints[0].rpy))[:3, 3]
    shoulder[2] += PELVIS_HEIGHT
    assert np.linalg.norm(np.array([0.0, 0.54, grip]) - shoulder) < ARM_SETTINGS.descend_reach
    assert arms.horizontal_reach(obj.position[2]) > 0.55


def test_pelvis_height_is_the_walkers():
    from scenarios.schema import parse_scenario
    from sim.episodes.hand_plans import unicycle_plan
    from sim.humanoid_runner import simulate_humanoid

    scenario = parse_scenario({"name": "walk", "robot": "humanoid",
                               "workspace": {"x": [-1, 3], "y": [-1, 1]},
                               "start": {"x": 0, "y": 0},
                               "goal": {"x": 1.0, "y": 0, "tau": 0.0, "tolerance": 0.15}})
    heights = []

    class Probe:
        def frame(self, t, poses, scalars):
            heights.append(poses["robot/pelvis"][0][2])

    simulate_humanoid(scenario, unicycle_plan([("line", 1.0)], 0.15, 0.3, 0.4), Probe())
    assert abs(float(np.median(heights[50:])) - PELVIS_HEIGHT) < 0.02
