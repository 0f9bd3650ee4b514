"""Capture stepping: the next footstep moved sideways against a push away from the stance."""

from __future__ import annotations

import math

import pytest

from controllers.walking.footsteps import Footstep
from controllers.walking.step_adjustment import CaptureStep
from models.g1_params import G1_WALK

OMEGA = G1_WALK.omega


def _steps() -> list[Footstep]:
    return [Footstep("left", 0.0, 0.1, 0.0), Footstep("right", 0.2, -0.1, 0.0),
            Footstep("left", 0.4, 0.1, 0.0)]


def _capture() -> CaptureStep:
    return CaptureStep(gain=0.5, threshold=0.02, clip=0.2)


def test_a_push_away_from_the_stance_moves_the_next_footstep_by_the_predicted_error():
    steps, capture = _steps(), _capture()
    # left stance, capture point 3 cm to the right of the plan, 0.2 s to touchdown
    assert capture.adjust(steps, 1, "left", 0.0, -0.03, 0.2, OMEGA)
    expected = -0.1 + 0.5 * -0.03 * math.exp(OMEGA * 0.2)
    assert (steps[1].x, steps[1].y) == pytest.approx((0.2, expected))
    assert steps[1].side == "right" and steps[2] == _steps()[2]


def test_small_errors_and_pushes_toward_the_stance_leave_the_footstep():
    steps, capture = _steps(), _capture()
    assert not capture.adjust(steps, 1, "left", 0.0, -0.01, 0.2, OMEGA)   # within the sway
    assert not capture.adjust(steps, 1, "left", 0.0, 0.10, 0.2, OMEGA)    # toward the stance
    assert not capture.adjust(steps, 1, "left", 0.0, -0.10, 0.05, OMEGA)  # too late
    assert steps == _steps()


def test_the_shift_follows_the_error_from_the_plan_not_cumulatively():
    steps, capture = _steps(), _capture()
    assert capture.adjust(steps, 1, "left", 0.0, -0.03, 0.3, OMEGA)
    assert not capture.adjust(steps, 1, "left", 0.0, -0.0301, 0.3, OMEGA)  # below resolution
    assert capture.adjust(steps, 1, "left", 0.0, -0.01, 0.3, OMEGA)       # eased back ...
    assert steps[1].y == pytest.approx(-0.1 + 0.5 * -0.01 * math.exp(OMEGA * 0.3))
    assert capture.adjust(steps, 1, "left", 0.0, 0.01, 0.3, OMEGA)        # ... to the plan
    assert steps[1].y == pytest.approx(-0.1)


def test_the_shift_is_clipped_and_turns_with_the_stance():
    steps, capture = _steps(), _capture()
    assert capture.adjust(steps, 1, "right", math.pi / 2, 0.5, 0.3, OMEGA)
    # right stance facing +y: its left (the swing side) is world -x
    assert (steps[1].x, steps[1].y) == pytest.approx((0.2 - 0.2, -0.1))


def test_a_footstep_replaced_by_someone_else_is_taken_as_the_new_plan():
    steps, capture = _steps(), _capture()
    assert capture.adjust(steps, 1, "left", 0.0, -0.03, 0.3, OMEGA)
    steps[1] = Footstep("right", 0.25, -0.12, 0.0)        # a new plan's footstep
    assert capture.adjust(steps, 1, "left", 0.0, -0.03, 0.3, OMEGA)
    assert steps[1].y == pytest.approx(-0.12 + 0.5 * -0.03 * math.exp(OMEGA * 0.3))
