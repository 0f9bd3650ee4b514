"""Hand-made plans and stance geometry the walker's tests share."""

from __future__ import annotations

import numpy as np

from planner.plan import Plan

# sole centres in the pelvis' floor frame, close to the G1's
BODY_TO_FOOT = {"left": np.array([0.04, 0.10, 0.0]), "right": np.array([0.04, -0.10, 0.0])}


def constant_speed_plan(v: float, duration: float, omega: float = 0.0, dt: float = 0.1) -> Plan:
    """A plan at speed v from the origin: a straight line, or an arc at turn rate omega."""
    t = np.arange(0.0, duration + 1e-9, dt)
    th = omega * t
    if omega == 0.0:
        x, y = v * t, np.zeros_like(t)
    else:
        r = v / omega
        x, y = r * np.sin(th), r * (1 - np.cos(th))
    n = t.size
    return Plan(t, x, y, th, np.full(n, v), np.zeros(n), ["walk"] * n)
