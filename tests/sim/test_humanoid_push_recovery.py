"""The G1's push recovery, re-measured at the planner's speed limit so it cannot rot.

Points of benchmarks/g1_push_scan.py (10 N s sideways on the pelvis for 0.1 s, a 3 m
straight walk, pushed at a phase of the step period mid-walk):
the cases each recovery path exists for, with their ablations.
"""

from __future__ import annotations

import dataclasses

import pytest

from benchmarks.g1_push_scan import PUSH_DURATION, WALK_LENGTH, push_times
from benchmarks.g1_speed_sweep import gait, straight_scenario
from controllers.zmp_walker import FEEDBACK_PATHS
from models.g1_params import G1_WALK, G1WalkParams
from sim.episodes.hand_plans import unicycle_plan
from sim.humanoid_runner import Push, simulate_humanoid

IMPULSE = 10.0   # N s


def _pushed_walk(v: float, phase: int, side: float, feedback=FEEDBACK_PATHS,
                 base: G1WalkParams = G1_WALK):
    """A walk at v (the benchmark's gait from `base`) pushed at phase/8 of a step period,
    from side (+1: toward +y)."""
    p = gait(v, base=base)
    plan = unicycle_plan([("line", WALK_LENGTH)], v, 0.75 * p.max_accel, p.max_turn_rate)
    t = push_times(v, p, 8, WALK_LENGTH)[phase]
    push = (Push(t=t, force=(0.0, side * IMPULSE / PUSH_DURATION, 0.0),
                 duration=PUSH_DURATION),)
    return simulate_humanoid(straight_scenario(WALK_LENGTH), plan, params=p, pushes=push,
                             feedback=feedback)


@pytest.mark.slow
def test_a_push_toward_the_stance_foot_is_waited_out_in_double_support():
    """At the planner's speed limit, toward the left stance foot as its single support
    begins: held by stretching the next double support; without that path the trunk
    rolls over the foot's outer edge."""
    v = G1_WALK.max_speed
    run = _pushed_walk(v, 0, 1.0)
    assert run.result.success and run.walker.holds >= 1, run.result
    blind = _pushed_walk(v, 0, 1.0, tuple(f for f in FEEDBACK_PATHS if f != "timing"))
    assert blind.result.fell


@pytest.mark.slow
def test_a_push_away_from_the_stance_foot_is_caught_by_a_wider_step():
    """0.30 m/s with the gentler start of 0.156 m steps (the benchmark's gait from the
    old 0.10 m limit), away from the right stance foot as its single support begins:
    the next footstep moves out and the walk holds; without capture stepping it falls."""
    base = dataclasses.replace(G1_WALK, max_step_length=0.10, max_accel=0.40)
    run = _pushed_walk(0.30, 0, 1.0, base=base)
    assert run.result.success and run.walker.capture_steps >= 1, run.result
    blind = _pushed_walk(0.30, 0, 1.0, tuple(f for f in FEEDBACK_PATHS if f != "stepping"),
                         base=base)
    assert blind.result.fell
