"""The planner's G1 arm model agrees with the MuJoCo model built from the same URDF,
and its pelvis height is the one the walker actually walks at."""

import mujoco
import numpy as np
import pytest

from models.g1 import HAND_SITES, mujoco_spec
from models.g1_arm import PELVIS_HEIGHT, arm_data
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
