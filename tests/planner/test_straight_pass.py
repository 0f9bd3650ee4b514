"""A straight pass by an object, whose optimal plans are known in closed form: the search
must find the moving grasp (parallel) and the stop (sequential), and its cost must fall
toward those optima with iterations."""

import math

import pytest

from models.mobile_manipulator_params import MOBILE_MANIPULATOR
from scenarios.problem import GOAL_SHARE, build_problem, plan_scenario
from scenarios.schema import parse_scenario

LENGTH = 3.0
TOLERANCE = 0.02
OBJECT_Y = 0.26
TRIM = MOBILE_MANIPULATOR.manipulation.max_base_speed  # m/s, the manipulation's speed cap
STRAIGHT_PASS = {
    "name": "straight_pass", "robot": "mobile_manipulator",
    "workspace": {"x": [-0.5, 3.5], "y": [-0.6, 0.8]},
    "start": {"x": 0.0, "y": 0.0},
    "goal": {"x": LENGTH, "y": 0.0, "tau": 1.0, "tolerance": TOLERANCE},
    # the object 0.26 m left of the straight line (in reach for 0.47 m of it, more than
    # the engaged window covers at any trim speed up to cruise, 0.39 m), on a table whose
    # edge the base clears
    "object": {"position": [1.5, OBJECT_Y, 0.33], "size": [0.04, 0.04, 0.06]},
    "obstacles": [{"min": [1.4, 0.235], "max": [1.6, 0.5], "height": 0.30}],
}


def optimal_time(length: float, trim: float) -> float:
    """Fastest straight run of `length` from rest to rest that manipulates for T seconds,
    at the trim speed v_m (parallel: covering v_m T meanwhile) or stopped (v_m = 0).

    A run at top speed V with acceleration a, entered at v0 and left at v1, takes
    d / V + (V - v0)^2 / (2 a V) + (V - v1)^2 / (2 a V) for its distance d: what it
    loses to the speed changes does not depend on where the grasp sits."""
    base, m = MOBILE_MANIPULATOR.base, MOBILE_MANIPULATOR.manipulation
    top, accel = base.max_speed, base.max_accel

    def loss(v: float) -> float:
        return (top - v) ** 2 / (2 * accel * top)

    return m.duration + (length - trim * m.duration) / top + 2 * loss(0.0) + 2 * loss(trim)


def test_ideal_saving_matches_its_closed_form():
    """v_m T / V seconds less driving, and a slow-down and speed-up instead of a stop and
    a start: (V^2 - (V - v_m)^2) / (a V) (benchmarks/convergence.py derives it)."""
    base, m = MOBILE_MANIPULATOR.base, MOBILE_MANIPULATOR.manipulation
    top, accel, trim = base.max_speed, base.max_accel, m.max_base_speed
    saving = optimal_time(LENGTH, 0.0) - optimal_time(LENGTH, trim)
    closed_form = trim * m.duration / top + (top**2 - (top - trim) ** 2) / (accel * top)
    assert saving == pytest.approx(closed_form, rel=1e-12) and saving > 0


@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_cost_falls_toward_the_known_optimum(mode):
    """At the robot's own speed cap: the hand needs the object only over the engaged
    window, which a straight pass at the cap keeps in reach."""
    scenario = parse_scenario(STRAIGHT_PASS)
    task = build_problem(scenario, mode=mode)[0].primitives[1].task
    lateral = OBJECT_Y - MOBILE_MANIPULATOR.arm.mount_xy[1]
    window = (1.0 - task.engage_tau) * task.duration
    assert TRIM * window <= 2 * math.sqrt(task.reach**2 - lateral**2)
    trim = TRIM if mode == "parallel" else 0.0
    plan, result = plan_scenario(scenario, seed=0, mode=mode, max_iterations=400)
    assert plan.found
    optimum = optimal_time(LENGTH, trim)
    # a plan may stop short of the goal by the tolerance it is given, and no more
    bound = optimal_time(LENGTH - GOAL_SHARE * TOLERANCE, trim)
    costs = [row[2] for row in result.cost_history]
    assert costs[0] > costs[-1]  # it keeps improving after the first solution
    assert bound - 1e-6 <= costs[-1] <= 1.02 * optimum
    manipulating = [v for v, p in zip(plan.v, plan.primitive, strict=True)
                    if p == "manipulation"]
    if mode == "parallel":
        assert min(manipulating) > 0.5 * TRIM  # grasped on the move, not stopped
    else:
        assert max(manipulating) == 0.0
