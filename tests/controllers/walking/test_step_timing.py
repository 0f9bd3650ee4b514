"""Step timing against a push toward the stance foot: when the double support is held,
and how it reaches placo's supports."""

from __future__ import annotations

import placo
import pytest

from controllers.walking.feedback import dcm_error
from controllers.walking.footsteps import Footstep
from controllers.walking.placo_bridge import humanoid_parameters, make_supports, to_placo
from controllers.walking.step_timing import DoubleSupportHold, outward_error
from models.g1 import placo_robot
from models.g1_params import G1_WALK

OMEGA = G1_WALK.omega


def _hold() -> DoubleSupportHold:
    return DoubleSupportHold(threshold=0.03, stretch=3.0, min_remaining=0.08)


def test_outward_is_to_the_left_on_the_left_foot_and_to_the_right_on_the_right():
    assert outward_error("left", 0.04) == 0.04
    assert outward_error("right", 0.04) == -0.04


def test_a_push_toward_the_stance_foot_holds_the_next_double_support_once():
    hold = _hold()
    assert hold.stretch_for(5, "left", 0.02, remaining=0.3) is None     # within the sway
    assert hold.stretch_for(5, "left", 0.05, remaining=0.3) == 3.0
    assert hold.stretch_for(5, "left", 0.08, remaining=0.2) is None     # already held
    assert hold.stretch_for(6, "right", -0.05, remaining=0.3) == 3.0    # next stance


def test_a_push_away_from_the_stance_foot_or_too_late_is_not_held():
    hold = _hold()
    assert hold.stretch_for(5, "left", -0.10, remaining=0.3) is None    # the swing foot catches it
    assert hold.stretch_for(5, "right", 0.10, remaining=0.3) is None
    assert hold.stretch_for(5, "left", 0.10, remaining=0.05) is None    # no time to re-plan
    assert hold.stretch_for(5, "left", 0.10, remaining=0.10) == 3.0     # not spent by the above


def test_dcm_error_is_in_the_stance_axes_and_ignores_drift_between_worlds():
    # stance turned 90 degrees: a capture point 2 cm further along world -x is 2 cm to
    # the stance's left; the measured world is shifted 1 m (drift), which cancels
    planned = (0.0, 0.0, 1.5707963267948966)
    measured = (1.0, 0.0, planned[2])
    ex, ey = dcm_error(planned, measured, (0.0, 0.0, 0.6), (0.0, 0.0, 0.0),
                       (1.0, 0.0, 0.6), (-0.02 * OMEGA, 0.0, 0.0), OMEGA)
    assert (ex, ey) == pytest.approx((0.0, 0.02))


def _supports(stretch):
    stance = to_placo(Footstep("left", 0.0, 0.1, 0.0), G1_WALK)
    window = [Footstep("right", 0.15, -0.1, 0.0), Footstep("left", 0.3, 0.1, 0.0),
              Footstep("right", 0.45, -0.1, 0.0)]
    return make_supports([stance], window, G1_WALK, 0.0, False,
                         double_support_stretch=stretch)


def test_the_stretch_reaches_only_the_double_support_after_the_stance():
    plain, held = _supports(None), _supports(3.0)
    assert [s.is_both() for s in held] == [s.is_both() for s in plain]
    assert not held[0].is_both() and held[1].is_both()
    assert held[1].time_ratio == 3.0 and plain[1].time_ratio == 1.0
    assert [s.time_ratio for s in held[2:]] == [s.time_ratio for s in plain[2:]]


def test_a_stretch_without_a_single_support_first_is_refused():
    feet = [to_placo(Footstep("left", 0.0, 0.1, 0.0), G1_WALK),
            to_placo(Footstep("right", 0.0, -0.1, 0.0), G1_WALK)]
    with pytest.raises(ValueError, match="double support after a single support"):
        make_supports(feet, [Footstep("left", 0.1, 0.1, 0.0)], G1_WALK, 0.0, True,
                      double_support_stretch=3.0)


def test_placo_gives_the_held_double_support_stretch_times_its_duration():
    walk = placo.WalkPatternGenerator(placo_robot(), humanoid_parameters(G1_WALK))
    plain, held = _supports(None)[1], _supports(3.0)[1]
    nominal = walk.support_default_duration(plain) * plain.time_ratio
    assert nominal == pytest.approx(G1_WALK.double_support_duration)
    assert walk.support_default_duration(held) * held.time_ratio == pytest.approx(3 * nominal)
