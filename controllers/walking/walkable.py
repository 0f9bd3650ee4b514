"""The walker's limits, checked on a plan before any simulation."""

from __future__ import annotations

import numpy as np

from models.g1_params import G1_WALK, G1WalkParams
from planner.plan import Plan
from planner.planar import wrap_angles


class PlanNotWalkable(ValueError):
    """The plan asks for more speed, acceleration or turn than the walker can follow."""


def check_walkable(plan: Plan, params: G1WalkParams = G1_WALK, tolerance: float = 1.05) -> None:
    """Refuse a plan the walker cannot follow, before any simulation.

    Speeds are measured from the waypoints themselves (not only the v column), because
    footsteps are placed from the timed poses: a plan that moves faster than it claims
    would still ask for over-long steps.
    """
    if not plan.found or len(plan) < 2:
        raise PlanNotWalkable("the plan is empty: nothing to walk")
    dt = np.diff(plan.t)
    if np.any(dt <= 0):
        raise PlanNotWalkable("plan times must increase strictly")
    dist = np.hypot(np.diff(plan.x), np.diff(plan.y))
    speed = dist / dt
    dtheta = np.abs(wrap_angles(np.diff(plan.theta)))
    turn = dtheta / dt
    worst_v = float(max(speed.max(), np.abs(plan.v).max()))
    if worst_v > params.max_speed * tolerance:
        i = int(np.argmax(speed))
        raise PlanNotWalkable(
            f"plan too fast for the G1 walker: {worst_v:.3f} m/s (near t={plan.t[i]:.2f} s) "
            f"exceeds max_speed {params.max_speed:.3f} m/s")
    if float(turn.max()) > params.max_turn_rate * tolerance:
        i = int(np.argmax(turn))
        raise PlanNotWalkable(
            f"plan turns too fast for the G1 walker: {turn[i]:.3f} rad/s at t={plan.t[i]:.2f} s "
            f"exceeds max_turn_rate {params.max_turn_rate:.3f} rad/s")
    if params.min_turn_radius > 0:
        moving = dtheta > 1e-3
        if np.any(moving):
            radius = dist[moving] / dtheta[moving]
            if float(radius.min()) < params.min_turn_radius / tolerance:
                raise PlanNotWalkable(
                    f"plan turns too tightly: radius {radius.min():.3f} m is below "
                    f"min_turn_radius {params.min_turn_radius:.3f} m")
    # acceleration along the path, from the waypoint speeds smoothed over one step period
    window = max(1, int(round(params.step_period / float(np.median(dt)))))
    if speed.size > window:
        kernel = np.ones(window) / window
        smooth = np.convolve(speed, kernel, mode="valid")
        tc = np.convolve(plan.t[:-1] + dt / 2, kernel, mode="valid")
        accel = np.abs(np.diff(smooth) / np.diff(tc))
        if float(accel.max()) > params.max_accel * tolerance:
            i = int(np.argmax(accel))
            raise PlanNotWalkable(
                f"plan accelerates too hard for the G1 walker: {accel[i]:.3f} m/s^2 at "
                f"t={tc[i]:.2f} s exceeds max_accel {params.max_accel:.3f} m/s^2")
