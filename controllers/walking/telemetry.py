"""What the walker's last tick planned and measured, as the numbers a recording shows."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class Tick(NamedTuple):
    """One control tick's plan (placo's world) and measurements (MuJoCo's world)."""

    support: int                    # 0 double support, 1 left stance, 2 right stance
    com_planned: np.ndarray
    zmp_planned: tuple[float, float]
    dcm_shift: tuple[float, float]  # the CoM target shift of the DCM feedback
    com: np.ndarray
    com_velocity: np.ndarray


def telemetry(tick: Tick, world_to_placo: np.ndarray, omega: float) -> dict[str, float]:
    """CoM, ZMP and DCM against the plan, all in MuJoCo's world."""
    Dinv = np.linalg.inv(world_to_placo)
    ref_w = (Dinv @ np.append(tick.com_planned, 1.0))[:2]
    zmp_w = (Dinv @ np.array([tick.zmp_planned[0], tick.zmp_planned[1], 0.0, 1.0]))[:2]
    com_m, vel_m = tick.com, tick.com_velocity
    dcm = com_m[:2] + vel_m[:2] / omega
    return {
        "com_x": float(com_m[0]), "com_y": float(com_m[1]),
        "com_planned_x": float(ref_w[0]), "com_planned_y": float(ref_w[1]),
        "zmp_planned_x": float(zmp_w[0]), "zmp_planned_y": float(zmp_w[1]),
        "dcm_x": float(dcm[0]), "dcm_y": float(dcm[1]),
        "support": float(tick.support),
        "com_tracking_error": float(np.linalg.norm(com_m[:2] - ref_w)),
        "dcm_shift": float(math.hypot(*tick.dcm_shift)),
    }
