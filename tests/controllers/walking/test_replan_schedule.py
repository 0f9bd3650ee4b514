"""When the walker re-plans: once per single support, every few steps, at once on drift."""

from __future__ import annotations

import math

from controllers.walking.replan import Replan, ReplanSchedule


def test_nothing_is_due_inside_a_settled_part():
    schedule = ReplanSchedule(every=2)
    assert schedule.due(0.0) and schedule.settled_until == -math.inf
    schedule.settle(1.2)
    assert not schedule.due(0.0) and not schedule.due(1.19)
    assert schedule.due(1.2) and schedule.due(5.0)


def test_the_window_slides_every_few_single_supports():
    schedule = ReplanSchedule(every=3)
    decisions = [schedule.new_stance(drifted=False) for _ in range(7)]
    assert decisions == [Replan.KEEP, Replan.KEEP, Replan.SLIDE,
                         Replan.KEEP, Replan.KEEP, Replan.SLIDE, Replan.KEEP]


def test_a_drift_re_plans_at_once_and_restarts_the_count():
    schedule = ReplanSchedule(every=2)
    assert schedule.new_stance(drifted=True) is Replan.REANCHOR
    assert schedule.new_stance(drifted=False) is Replan.KEEP
    assert schedule.new_stance(drifted=True) is Replan.REANCHOR   # due anyway, but drifted
    assert schedule.new_stance(drifted=False) is Replan.KEEP
    assert schedule.new_stance(drifted=False) is Replan.SLIDE
    assert schedule.since_replan == 0
