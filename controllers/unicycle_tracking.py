"""Base tracking: Kanayama's unicycle controller on the plan's timed (x, y, theta, v) reference.

The plan is a reference, not a command: each tick the error between the reference pose
and the base pose *measured* in MuJoCo is turned into (v, omega) by

    v     = v_r cos(e_theta) + k_x e_x
    omega = omega_r + v_r (k_y e_y + k_theta sin(e_theta)) + k_turn sin(e_theta)

with (e_x, e_y) the position error in the robot frame (along, cross) and e_theta the
heading error. The last term is an addition to Kanayama's law: it keeps turning the heading
onto the reference when v_r = 0 (at the goal, or while a sequential plan manipulates).
(v, omega) is saturated to the base's limits and mapped to wheel speeds, scaled together
so a saturated wheel never bends the commanded path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

from models.mobile_manipulator_params import MOBILE_MANIPULATOR, BaseParams, wheel_speeds
from planner.plan import Plan, Reference
from planner.planar import to_local, wrap_angle


@dataclass(frozen=True)
class UnicycleGains:
    k_x: float = 1.5       # 1/s, along-track
    k_y: float = 40.0      # 1/m^2, cross-track (times v_r)
    k_theta: float = 6.0   # 1/m, heading (times v_r)
    k_turn: float = 1.5    # 1/s, heading when the reference stands still
    # The plan uses the planner's limits in full; feedback needs a little room above them
    # (the wheels allow 0.5 m/s and 4 rad/s, the planner plans 0.3 m/s and 1 rad/s).
    authority: float = 1.3


class TrackingCommand(NamedTuple):
    """What one tick decided, with the errors that explain it (recorded as scalars); a
    named tuple, made every tick."""

    v: float
    omega: float
    wheel_left: float
    wheel_right: float
    along: float
    cross: float
    heading: float


class UnicycleTracker:
    """Tracks a Plan's base reference from measured base poses."""

    def __init__(self, plan: Plan, base: BaseParams = MOBILE_MANIPULATOR.base,
                 gains: UnicycleGains = UnicycleGains()):
        if not len(plan):
            raise ValueError("cannot track an empty plan")
        self.plan, self.base, self.gains = plan, base, gains

    def command(self, t: float, pose: Sequence[float], ref: Reference | None = None
                ) -> TrackingCommand:
        """(v, omega) and wheel speeds for measured pose (x, y, theta) at time t
        (pass `ref` when the caller already has plan.at(t))."""
        ref = self.plan.at(t) if ref is None else ref
        g = self.gains
        x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
        along, cross = to_local((x, y, theta), ref.x, ref.y)
        heading = wrap_angle(ref.theta - theta)
        v = ref.v * math.cos(heading) + g.k_x * along
        omega = (ref.omega + ref.v * (g.k_y * cross + g.k_theta * math.sin(heading))
                 + g.k_turn * math.sin(heading))
        v = _clamp(float(v), g.authority * self.base.max_speed)
        omega = _clamp(float(omega), g.authority * self.base.max_turn_rate)
        left, right = wheel_speeds(v, omega, self.base)
        peak = max(abs(left), abs(right))
        if peak > self.base.wheel_max_speed:
            scale = self.base.wheel_max_speed / peak
            v, omega, left, right = v * scale, omega * scale, left * scale, right * scale
        return TrackingCommand(v, omega, float(left), float(right), float(along), float(cross),
                               float(heading))


def _clamp(value: float, bound: float) -> float:
    return max(-bound, min(bound, value))
