"""The ZMP walker's pieces: footsteps from a plan, the walkability check, the arm hook."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from controllers.zmp_walker import (
    PlanNotWalkable,
    ZmpWalker,
    check_walkable,
    plan_footsteps,
)
from models.g1 import HAND_SITES, load_g1
from models.g1_params import G1_WALK
from planner.plan import Plan
from sim.hand_plans import unicycle_plan

BODY_TO_FOOT = {"left": np.array([0.04, 0.10, 0.0]), "right": np.array([0.04, -0.10, 0.0])}


def _constant_speed_plan(v: float, duration: float, omega: float = 0.0, dt: float = 0.1) -> Plan:
    t = np.arange(0.0, duration + 1e-9, dt)
    th = omega * t
    if omega == 0.0:
        x, y = v * t, np.zeros_like(t)
    else:
        r = v / omega
        x, y = r * np.sin(th), r * (1 - np.cos(th))
    n = t.size
    return Plan(t, x, y, th, np.full(n, v), np.zeros(n), ["walk"] * n)


@pytest.mark.parametrize("v", [0.08, 0.15, 0.20])
def test_step_length_is_plan_speed_times_step_period(v):
    plan = _constant_speed_plan(v, 14.0)
    steps = plan_footsteps(plan, G1_WALK, "left", BODY_TO_FOOT)
    sides = [s.side for s in steps]
    assert all(a != b for a, b in zip(sides, sides[1:-1], strict=False))
    xs = np.array([s.x for s in steps])
    steps_x = np.diff(xs)
    # the plan moves from t = 0 while the robot's first step waits for the start double
    # support: the first steps catch up, at most one catch-up step each
    assert steps_x.max() <= G1_WALK.step_catchup * G1_WALK.max_step_length + 1e-9
    interior = steps_x[-10:-3]
    np.testing.assert_allclose(interior, v * G1_WALK.step_period, atol=1e-6)
    # the last two footsteps stand side by side under the plan's final pose
    last, prev = steps[-1], steps[-2]
    assert last.side != prev.side
    assert last.x == pytest.approx(prev.x, abs=1e-9)
    assert last.x == pytest.approx(plan.x[-1] + 0.04, abs=1e-9)


def test_footsteps_turn_with_the_plan():
    plan = _constant_speed_plan(0.12, 8.0, omega=0.3)
    steps = plan_footsteps(plan, G1_WALK, "left", BODY_TO_FOOT)
    yaws = np.array([s.yaw for s in steps])
    assert np.all(np.diff(yaws) >= -1e-9)
    assert yaws[-1] == pytest.approx(plan.theta[-1], abs=1e-9)
    # the plan starts at full turn rate while the robot still stands: the first step is
    # clipped to one catch-up step, the others follow the plan's omega * step_period
    assert np.abs(np.diff(yaws)).max() <= G1_WALK.step_catchup * G1_WALK.max_step_turn + 1e-9
    np.testing.assert_allclose(np.diff(yaws)[4:-3], 0.3 * G1_WALK.step_period, atol=1e-6)


def test_nominal_plans_are_walkable():
    check_walkable(unicycle_plan([("line", 2.0)], 0.15, 0.3, 0.4))
    check_walkable(unicycle_plan([("line", 0.5), ("arc", math.pi / 2), ("turn", -1.0)],
                                 G1_WALK.max_speed, G1_WALK.max_accel, G1_WALK.max_turn_rate))


def test_too_fast_plan_is_refused_with_the_numbers():
    plan = _constant_speed_plan(0.5, 4.0)
    limit = f"{G1_WALK.max_speed:.3f}".replace(".", r"\.")
    with pytest.raises(PlanNotWalkable, match=rf"too fast.*0\.500 m/s.*max_speed {limit}"):
        check_walkable(plan)


def test_plan_faster_than_its_v_column_is_refused():
    plan = _constant_speed_plan(0.4, 4.0)
    plan.v[:] = 0.1
    with pytest.raises(PlanNotWalkable, match="too fast"):
        check_walkable(plan)


def test_too_fast_turn_is_refused():
    plan = unicycle_plan([("turn", math.pi)], 0.1, 0.3, 1.5)
    with pytest.raises(PlanNotWalkable, match=r"turns too fast.*max_turn_rate"):
        check_walkable(plan)


def test_too_tight_turn_is_refused_when_the_walker_has_a_radius():
    params = dataclasses.replace(G1_WALK, min_turn_radius=0.5)
    plan = _constant_speed_plan(0.1, 5.0, omega=0.4)   # radius 0.25 m
    with pytest.raises(PlanNotWalkable, match=r"turns too tightly.*radius 0\.250"):
        check_walkable(plan, params)


def test_hard_acceleration_is_refused():
    t = np.arange(0.0, 6.0, 0.1)
    v = np.where(t < 3.0, 0.0, 0.2)
    x = np.concatenate([[0.0], np.cumsum(v[1:] * 0.1)])
    x[t >= 3.0] += 0.0
    plan = Plan(t, x, np.zeros_like(t), np.zeros_like(t), v, np.zeros_like(t), ["walk"] * t.size)
    params = dataclasses.replace(G1_WALK, max_accel=0.1)
    with pytest.raises(PlanNotWalkable, match="accelerates too hard"):
        check_walkable(plan, params)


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
    """The arm hook: a soft hand task the reach controller of a later issue will drive."""
    model, data, walker = _standing_walker(_constant_speed_plan(0.0, 3.0))
    site = model.site(HAND_SITES["left"]).id
    start = data.site_xpos[site].copy()
    target = start + np.array([0.15, 0.0, 0.10])
    walker.set_hand_target("left", target)
    _walk(model, data, walker, 2.0)
    assert not walker.fallen()
    moved = np.linalg.norm(data.site_xpos[site] - target)
    assert moved < 0.5 * np.linalg.norm(target - start)
    walker.clear_hand_target("left")
    assert "left" not in walker.hand_tasks and "left" in walker.posture_tasks


def test_idle_upper_body_is_held_rigidly_and_a_reaching_arm_is_freed():
    """While walking, waist and arms are masked at their posture (out of the QP); the
    arm a hand target addresses is unmasked, the others stay exactly where they were."""
    model, data, walker = _standing_walker(_constant_speed_plan(0.1, 3.0))
    posture = {n: q for group in walker._posture_targets.values() for n, q in group.items()}
    walker.set_hand_target("left", data.site_xpos[model.site(HAND_SITES["left"]).id]
                           + np.array([0.15, 0.0, 0.10]))
    _walk(model, data, walker, 1.5)
    moved = {n: abs(walker.robot.get_joint(n) - q) for n, q in posture.items()}
    assert all(moved[n] == 0.0 for n in posture if not n.startswith("left"))
    assert max(moved[n] for n in posture if n.startswith("left")) > 0.05


def test_footsteps_re_plan_every_second_step_and_at_once_on_drift():
    """The preview window slides every `replan_every` single supports; a measured drift
    beyond the threshold re-plans at the step it is seen."""
    model, data, walker = _standing_walker(_constant_speed_plan(0.15, 6.0))
    codes: list[int] = []
    _walk(model, data, walker, 60.0, each_tick=lambda t: codes.append(walker.support_code(t)))
    assert not walker.fallen() and walker.finished(len(codes) * 0.01)
    supports = sum(1 for a, b in zip([0, *codes], codes, strict=False) if b != 0 and b != a)
    every = G1_WALK.replan_every
    assert every == 2 and supports >= 10
    assert supports // every - 2 <= walker.replans <= supports // every + walker.drift_corrections


def test_coarse_far_preview_is_never_walked():
    """Supports beyond the next re-plan are planned with fewer LIPM timesteps; the cadence
    must re-plan each of them at full resolution before it is walked."""
    model, data, walker = _standing_walker(_constant_speed_plan(0.15, 6.0))
    ratios: list[float] = []
    coarse_planned: list[bool] = []

    def look(t: float) -> None:
        traj = walker.trajectory
        tau = min(max(t - walker.t_walk, 0.0), traj.t_end - 1e-6)
        ratios.append(traj.get_support(tau).time_ratio)
        supports = traj.get_supports()
        coarse_planned.append(any(s.time_ratio > 1.0 for s in supports))

    _walk(model, data, walker, 60.0, each_tick=look)
    assert not walker.fallen() and walker.replans >= 4
    assert any(coarse_planned)           # the far preview was coarse ...
    assert set(ratios) == {1.0}          # ... and never walked
