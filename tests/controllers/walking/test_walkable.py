"""The walkability check: plans refused with the numbers, before any simulation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from walking_plans import constant_speed_plan

from controllers.walking.walkable import PlanNotWalkable, check_walkable
from models.g1_params import G1_WALK
from planner.plan import Plan
from sim.episodes.hand_plans import unicycle_plan


def test_nominal_plans_are_walkable():
    check_walkable(unicycle_plan([("line", 2.0)], 0.15, 0.3, 0.4))
    # at 0.6 of max_accel: the hand-made trapezoid brakes late (its last sample drops
    # ~0.2 m/s to rest), which the check's step-period smoothing reads as 0.70 m/s^2 at
    # 0.35 m/s whatever the trapezoid's own deceleration from 0.7 of the limit up
    check_walkable(unicycle_plan([("line", 0.5), ("arc", math.pi / 2), ("turn", -1.0)],
                                 G1_WALK.max_speed, 0.6 * G1_WALK.max_accel,
                                 G1_WALK.max_turn_rate))


def test_too_fast_plan_is_refused_with_the_numbers():
    plan = constant_speed_plan(0.5, 4.0)
    limit = f"{G1_WALK.max_speed:.3f}".replace(".", r"\.")
    with pytest.raises(PlanNotWalkable, match=rf"too fast.*0\.500 m/s.*max_speed {limit}"):
        check_walkable(plan)


def test_plan_faster_than_its_v_column_is_refused():
    plan = constant_speed_plan(0.4, 4.0)
    plan.v[:] = 0.1
    with pytest.raises(PlanNotWalkable, match="too fast"):
        check_walkable(plan)


def test_too_fast_turn_is_refused():
    plan = unicycle_plan([("turn", math.pi)], 0.1, 0.3, 1.5)
    with pytest.raises(PlanNotWalkable, match=r"turns too fast.*max_turn_rate"):
        check_walkable(plan)


def test_too_tight_turn_is_refused_when_the_walker_has_a_radius():
    params = dataclasses.replace(G1_WALK, min_turn_radius=0.5)
    plan = constant_speed_plan(0.1, 5.0, omega=0.4)   # radius 0.25 m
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


