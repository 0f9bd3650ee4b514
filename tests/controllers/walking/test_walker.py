"""The ZMP walker on placo and MuJoCo: the arm hook, the held upper body, the re-plan cadence.

These stand the G1 up and walk it; the walker's pure pieces are tested beside this file.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from walking_plans import constant_speed_plan

from controllers.zmp_walker import ZmpWalker
from models.g1 import HAND_SITES, load_g1
from models.g1_params import G1_WALK
from planner.plan import Plan


def _standing_walker(plan: Plan) -> tuple[mujoco.MjModel, mujoco.MjData, ZmpWalker]:
    """The G1 standing at the origin with `plan` started."""
    g = load_g1()
    model = g.spec.compile()
    data = mujoco.MjData(model)
    walker = ZmpWalker(model, data, g.robot)
    data.qpos[:] = walker.initial_qpos(0.0, 0.0, 0.0)
    mujoco.mj_forward(model, data)
    walker.start(plan)
    return model, data, walker


def _walk(model: mujoco.MjModel, data: mujoco.MjData, walker: ZmpWalker, until: float,
          each_tick=None) -> None:
    """Ticks at 100 Hz over 2 ms physics until `until` s or the walk's end."""
    t = 0.0
    while t < until and not walker.finished(t):
        walker.control(t)
        if each_tick is not None:
            each_tick(t)
        for _ in range(5):
            mujoco.mj_step(model, data)
        t += 0.01


def test_hand_target_hook_moves_the_hand_while_stepping():
    """The arm hook: a soft hand task, as controllers/humanoid_arm.py drives it."""
    model, data, walker = _standing_walker(constant_speed_plan(0.0, 3.0))
    site = model.site(HAND_SITES["left"]).id
    start = data.site_xpos[site].copy()
    target = start + np.array([0.15, 0.0, 0.10])
    walker.set_hand_target("left", target)
    _walk(model, data, walker, 2.0)
    assert not walker.fallen()
    moved = np.linalg.norm(data.site_xpos[site] - target)
    assert moved < 0.5 * np.linalg.norm(target - start)
    walker.clear_hand_target("left")
    assert ("left" not in walker.upper_body.hand_tasks
            and "left" in walker.upper_body.posture_tasks)


def test_idle_upper_body_is_held_rigidly_and_a_reaching_arm_is_freed():
    """While walking, waist and arms are masked at their posture (out of the QP); the
    arm a hand target addresses is unmasked, the others stay exactly where they were."""
    model, data, walker = _standing_walker(constant_speed_plan(0.1, 3.0))
    posture = {n: q for group in walker.upper_body.posture_targets.values()
               for n, q in group.items()}
    walker.set_hand_target("left", data.site_xpos[model.site(HAND_SITES["left"]).id]
                           + np.array([0.15, 0.0, 0.10]))
    _walk(model, data, walker, 1.5)
    moved = {n: abs(walker.robot.get_joint(n) - q) for n, q in posture.items()}
    assert all(moved[n] == 0.0 for n in posture if not n.startswith("left"))
    assert max(moved[n] for n in posture if n.startswith("left")) > 0.05


def test_footsteps_re_plan_every_second_step_and_at_once_on_drift():
    """The preview window slides every `replan_every` single supports; a measured drift
    beyond the threshold re-plans at the step it is seen."""
    model, data, walker = _standing_walker(constant_speed_plan(0.15, 6.0))
    codes: list[int] = []
    _walk(model, data, walker, 60.0, each_tick=lambda t: codes.append(walker.support_code(t)))
    assert not walker.fallen() and walker.finished(len(codes) * 0.01)
    supports = sum(1 for a, b in zip([0, *codes], codes, strict=False) if b != 0 and b != a)
    every = G1_WALK.replan_every
    assert every == 2 and supports >= 10
    scheduled = walker.replans - walker.push_replans   # capture steps re-plan too
    assert supports // every - 2 <= scheduled <= supports // every + walker.drift_corrections


def test_stepping_in_place_holds_its_ground():
    """A plan standing still: the walker steps in place and neither the soles nor the
    pelvis creep. Before the footsteps were re-anchored at every stance, the swing
    foot's touchdown errors (a few mm ahead each step) added up: 1.0 cm forward in 3 s."""
    model, data, walker = _standing_walker(constant_speed_plan(0.0, 6.0))
    pelvis = model.body("pelvis").id
    log: list[tuple[float, float, float, int]] = []

    def look(t: float) -> None:
        soles = 0.5 * (walker.body.sole("left")[0] + walker.body.sole("right")[0])
        log.append((t, soles, float(data.xpos[pelvis][0]), walker.support_code(t)))

    _walk(model, data, walker, 6.2, each_tick=look)
    t, soles, pelvis_x, support = (np.array(c) for c in zip(*log, strict=True))

    def mean_over_two_steps(x: np.ndarray, t0: float) -> float:
        """Averaged over one sway period (two step periods)."""
        return float(x[(t >= t0) & (t < t0 + 2 * G1_WALK.step_period)].mean())

    assert not walker.fallen() and set(support) == {0, 1, 2}
    for x in (soles, pelvis_x):
        assert abs(mean_over_two_steps(x, 4.0) - mean_over_two_steps(x, 1.0)) < 0.005
    assert walker.drift_corrections == 0   # no step drifted far enough to re-plan at once


def test_coarse_far_preview_is_never_walked():
    """Supports beyond the next re-plan are planned with fewer LIPM timesteps; the cadence
    must re-plan each of them at full resolution before it is walked."""
    model, data, walker = _standing_walker(constant_speed_plan(0.15, 6.0))
    ratios: list[float] = []
    coarse_planned: list[bool] = []

    def look(t: float) -> None:
        traj = walker.trajectory
        ratios.append(traj.get_support(walker.walk_time(t)).time_ratio)
        supports = traj.get_supports()
        coarse_planned.append(any(s.time_ratio > 1.0 for s in supports))

    _walk(model, data, walker, 60.0, each_tick=look)
    assert not walker.fallen() and walker.replans >= 4
    assert any(coarse_planned)           # the far preview was coarse ...
    assert set(ratios) == {1.0}          # ... and never walked


def test_walker_sustains_its_planner_speed_limit():
    """A straight walk at G1_WALK.max_speed (what the planner may ask): no fall, the walk
    finishes and the pelvis ends within a few cm of the plan's end."""
    plan = constant_speed_plan(G1_WALK.max_speed, 4.0)
    model, data, walker = _standing_walker(plan)
    _walk(model, data, walker, 30.0)
    assert not walker.fallen() and walker.finished(30.0)
    pelvis = data.xpos[model.body("pelvis").id]
    assert abs(pelvis[0] - plan.x[-1]) < 0.08 and abs(pelvis[1]) < 0.08


def test_a_stop_ends_the_gait_on_both_feet_and_a_new_plan_walks_on_without_a_jump():
    """stop(): the gait ends at a double support within two steps, the robot standing;
    switch_plan(): a new walk from where the feet stand, its CoM reference continuous."""
    model, data, walker = _standing_walker(constant_speed_plan(0.15, 8.0))
    _walk(model, data, walker, 2.0)
    t_stop = 2.0
    walker.stop(t_stop)
    t = t_stop
    while not walker.standing(t):
        walker.control(t)
        for _ in range(5):
            mujoco.mj_step(model, data)
        t = round(t + 0.01, 2)
        assert t < t_stop + 3.0, "the stop took more than two steps and an end support"
    assert not walker.fallen() and walker.support_code(t) == 0
    stopped_x = float(data.xpos[model.body("pelvis").id][0])
    assert 0.1 < stopped_x < 0.15 * (t_stop + 1.0)  # it walked, then stopped short
    left, right = (walker.footsteps[-2], walker.footsteps[-1])
    assert {left.side, right.side} == {"left", "right"}
    assert np.hypot(left.x - right.x, left.y - right.y) == pytest.approx(G1_WALK.feet_spacing)
    # stand a while: balanced, nothing moves
    for _ in range(100):
        walker.control(t)
        for _ in range(5):
            mujoco.mj_step(model, data)
        t = round(t + 0.01, 2)
    assert not walker.fallen()
    assert abs(float(data.xpos[model.body("pelvis").id][0]) - stopped_x) < 0.02
    # a new plan: on along +x, then a turn left, from the pelvis as it stands
    new = constant_speed_plan(0.12, 6.0, omega=0.15)
    new.x, new.y = new.x + stopped_x, new.y + float(data.xpos[model.body("pelvis").id][1])
    before = walker.telemetry
    walker.switch_plan(new, t, t_start=t + 0.5)
    walker.control(t)
    after = walker.telemetry
    assert np.hypot(after["com_planned_x"] - before["com_planned_x"],
                    after["com_planned_y"] - before["com_planned_y"]) < 0.005
    assert walker.footsteps[0].x == pytest.approx(walker.footsteps[1].x, abs=0.01)  # as stood
    start = t
    for _ in range(3000):
        if walker.finished(t):
            break
        walker.control(t)
        for _ in range(5):
            mujoco.mj_step(model, data)
        t = round(t + 0.01, 2)
    assert walker.finished(t) and not walker.fallen() and walker.plan_switches == 1
    pelvis = data.xpos[model.body("pelvis").id]
    assert np.hypot(pelvis[0] - new.x[-1], pelvis[1] - new.y[-1]) < 0.10
    assert t - start > new.duration  # it stood until t_start, then walked the new plan


def test_switch_plan_refuses_a_walking_robot():
    model, data, walker = _standing_walker(constant_speed_plan(0.15, 4.0))
    _walk(model, data, walker, 1.5)
    with pytest.raises(RuntimeError, match="standing"):
        walker.switch_plan(constant_speed_plan(0.1, 2.0), 1.5)
