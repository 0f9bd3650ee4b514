"""Footsteps from a plan and the preview window handed to placo: pure geometry, no placo."""

from __future__ import annotations

import math

import numpy as np
import pytest
from walking_plans import BODY_TO_FOOT, constant_speed_plan

from controllers.walking.footsteps import (
    Footstep,
    clip_step,
    first_swing_side,
    plan_footsteps,
    preview_window,
    square_up,
)
from controllers.walking.planar import frame, yaw_of
from models.g1_params import G1_WALK


@pytest.mark.parametrize("v", [0.08, 0.15, 0.20])
def test_step_length_is_plan_speed_times_step_period(v):
    plan = constant_speed_plan(v, 14.0)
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
    plan = constant_speed_plan(0.12, 8.0, omega=0.3)
    steps = plan_footsteps(plan, G1_WALK, "left", BODY_TO_FOOT)
    yaws = np.array([s.yaw for s in steps])
    assert np.all(np.diff(yaws) >= -1e-9)
    assert yaws[-1] == pytest.approx(plan.theta[-1], abs=1e-9)
    # the plan starts at full turn rate while the robot still stands: the first step is
    # clipped to one catch-up step, the others follow the plan's omega * step_period
    assert np.abs(np.diff(yaws)).max() <= G1_WALK.step_catchup * G1_WALK.max_step_turn + 1e-9
    np.testing.assert_allclose(np.diff(yaws)[4:-3], 0.3 * G1_WALK.step_period, atol=1e-6)



def _relative(prev: Footstep, step: Footstep) -> tuple[float, float, float]:
    rel = np.linalg.inv(prev.frame()) @ step.frame()
    return float(rel[0, 3]), float(rel[1, 3]), yaw_of(rel)


def test_a_step_within_reach_is_kept():
    prev = Footstep("right", 0.3, -0.1, 0.2)
    T = prev.frame() @ frame(0.05, G1_WALK.feet_spacing, 0.05)
    want = Footstep("left", float(T[0, 3]), float(T[1, 3]), yaw_of(T))
    got = clip_step(prev, want, G1_WALK)
    assert (got.x, got.y, got.yaw) == pytest.approx((want.x, want.y, want.yaw), abs=1e-12)


def test_a_leap_is_clipped_to_one_catch_up_step_and_the_feet_never_cross():
    reach = G1_WALK.step_catchup * G1_WALK.max_step_length
    turn = G1_WALK.step_catchup * G1_WALK.max_step_turn
    prev = Footstep("left", 1.0, 0.5, math.pi / 2)
    # the right foot wanted far ahead, on the left of the left foot, turned a lot
    T = prev.frame() @ frame(1.0, 0.3, 1.0)
    got = clip_step(prev, Footstep("right", float(T[0, 3]), float(T[1, 3]), yaw_of(T)),
                    G1_WALK)
    dx, dy, dyaw = _relative(prev, got)
    assert dx == pytest.approx(reach)
    assert dy == pytest.approx(-(G1_WALK.feet_spacing - 0.06))   # still on the right
    assert dyaw == pytest.approx(turn)
    assert got.side == "right"


def test_first_swing_opens_the_stance_into_the_turn():
    assert first_swing_side(constant_speed_plan(0.1, 6.0)) == "left"
    assert first_swing_side(constant_speed_plan(0.1, 6.0, omega=0.2)) == "left"
    assert first_swing_side(constant_speed_plan(0.1, 6.0, omega=-0.2)) == "right"


def test_the_preview_window_moves_into_placos_world_and_knows_the_end():
    steps = plan_footsteps(constant_speed_plan(0.15, 6.0), G1_WALK, "left", BODY_TO_FOOT)
    shift = frame(0.5, -0.2, 0.1)
    window, final = preview_window(steps, 2, G1_WALK, shift)
    assert len(window) == G1_WALK.preview_steps and not final
    for fs, want in zip(window, steps[2:], strict=False):
        T = shift @ want.frame()
        assert fs.side == want.side
        assert (fs.x, fs.y, fs.yaw) == pytest.approx((T[0, 3], T[1, 3], yaw_of(T)), abs=1e-12)
    tail, final = preview_window(steps, len(steps) - 3, G1_WALK, np.eye(4))
    assert final and len(tail) == 3


def test_a_re_anchored_window_is_clipped_step_by_step_from_the_stance():
    """A stance measured 0.3 m off the plan: the window closes the gap one catch-up step
    at a time instead of asking for a leap."""
    steps = plan_footsteps(constant_speed_plan(0.15, 8.0), G1_WALK, "left", BODY_TO_FOOT)
    stance = Footstep(steps[4].side, steps[4].x - 0.3, steps[4].y, steps[4].yaw)
    window, _ = preview_window(steps, 5, G1_WALK, np.eye(4), stance)
    reach = G1_WALK.step_catchup * G1_WALK.max_step_length
    prev = stance
    for fs in window:
        dx, dy, _ = _relative(prev, fs)
        assert abs(dx) <= reach + 1e-9
        assert G1_WALK.feet_spacing - 0.06 - 1e-9 <= abs(dy) <= G1_WALK.feet_spacing + 0.10 + 1e-9
        prev = fs
    assert window[0].x - stance.x == pytest.approx(reach)   # catching up at full stride


def test_a_plan_from_where_the_feet_stand_starts_at_them_and_catches_up_step_by_step():
    """A new plan begun by a robot standing off its first pose: the first two footsteps
    are the feet as they stand, the next ones never more than one catch-up step apart."""
    plan = constant_speed_plan(0.15, 6.0)
    feet = {"left": Footstep("left", -0.15, 0.20, 0.3),
            "right": Footstep("right", -0.10, 0.01, 0.3)}
    steps = plan_footsteps(plan, G1_WALK, "left", BODY_TO_FOOT, feet)
    assert steps[0] == feet["left"] and steps[1] == feet["right"]
    for prev, nxt in zip(steps, steps[1:], strict=False):
        kept = clip_step(prev, nxt, G1_WALK)
        assert (kept.x, kept.y, kept.yaw) == pytest.approx((nxt.x, nxt.y, nxt.yaw), abs=1e-9)
    # ... and they end on the plan's own footsteps
    free = plan_footsteps(plan, G1_WALK, "left", BODY_TO_FOOT)
    assert (steps[-1].x, steps[-1].y) == pytest.approx((free[-1].x, free[-1].y), abs=1e-6)


@pytest.mark.parametrize("side", ["left", "right"])
def test_squaring_up_puts_the_other_foot_beside_the_stance(side):
    stance = Footstep(side, 1.0, 2.0, math.pi / 2)
    other = square_up(stance, G1_WALK)
    assert other.side != side and other.yaw == stance.yaw
    # beside it (not ahead), on the other foot's side, feet_spacing apart
    rel = np.linalg.inv(stance.frame()) @ other.frame()
    assert rel[0, 3] == pytest.approx(0.0, abs=1e-12)
    assert rel[1, 3] == pytest.approx(G1_WALK.feet_spacing * (-1 if side == "left" else 1))
