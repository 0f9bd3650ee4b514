"""The walker's balance feedback on the floor plane, as pure functions of the tick's numbers.

Two of the walker's three feedback paths (the third, re-anchoring the footsteps, lives in
the walker's re-plan):

- DCM feedback: the CoM task target is shifted against the measured-minus-planned capture
  point, both taken relative to the stance foot, so the kinematic CoM leans into a push the
  way an ankle or hip strategy would;
- feed-forward contact forces: the planned ZMP splits the robot's weight over the sole
  corners; placo turns those forces into joint torques, so the position servos only correct
  errors instead of holding the robot up.

Poses are planar (x, y, yaw) triples; vectors are (x, y, ...) sequences of floats.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from controllers.walking.planar import Planar, to_local


def dcm_shift(planned_stance: Planar, measured_stance: Planar,
              planned_com: Sequence[float], planned_vel: Sequence[float],
              measured_com: Sequence[float], measured_vel: Sequence[float],
              omega: float, gain: float, clip: float) -> tuple[float, float]:
    """The CoM target shift (world axes) against the capture-point error.

    Each capture point (CoM + velocity / omega) is taken relative to its own stance:
    the planned one to the planned stance (placo's world), the measured one to the
    measured stance (MuJoCo's world), so drift between the two worlds is not mistaken for
    a fall. The shift is `-gain` times the error, at most `clip` long.
    """
    ex, ey = dcm_error(planned_stance, measured_stance, planned_com, planned_vel,
                       measured_com, measured_vel, omega)
    sx, sy = -gain * ex, -gain * ey
    n = math.hypot(sx, sy)
    if n > clip:
        sx, sy = sx * clip / n, sy * clip / n
    c, s = math.cos(planned_stance[2]), math.sin(planned_stance[2])
    return c * sx - s * sy, s * sx + c * sy


def dcm_error(planned_stance: Planar, measured_stance: Planar,
              planned_com: Sequence[float], planned_vel: Sequence[float],
              measured_com: Sequence[float], measured_vel: Sequence[float],
              omega: float) -> tuple[float, float]:
    """Measured minus planned capture point, each relative to its own stance, in the
    stance's axes (x forward, y to the left)."""
    w = 1.0 / omega
    M, P = measured_stance, planned_stance
    cm, vm, cp, vp = measured_com, measured_vel, planned_com, planned_vel
    mx, my = to_local(M, cm[0] + vm[0] * w - M[0], cm[1] + vm[1] * w - M[1])
    px, py = to_local(P, cp[0] + vp[0] * w - P[0], cp[1] + vp[1] * w - P[1])
    return mx - px, my - py


def lipm_zmp(com: Sequence[float], acc: Sequence[float], omega: float) -> tuple[float, float]:
    """The linear inverted pendulum's ZMP, c - c'' / omega^2 (placo's get_p_world_ZMP)."""
    w2 = omega * omega
    return float(com[0]) - acc[0] / w2, float(com[1]) - acc[1] / w2


def corner_forces(zmp: tuple[float, float], feet: dict[str, Planar], weight: float,
                  foot_length: float, foot_width: float) -> list[float]:
    """Vertical forces on the eight sole corners that put the centre of pressure on `zmp`.

    `feet` holds the feet carrying the robot (one in single support, both in double
    support). Between two feet the weight is shared by where the ZMP projects on the line
    joining them; on a foot, bilinearly over its corners. Corners are ordered as placo's
    `{side}_ps_0..3` frames: left foot then right foot, each toe-left, toe-right,
    heel-right, heel-left. A ZMP outside a sole loads its nearest edge.
    """
    zx, zy = zmp
    if len(feet) == 2:
        (ax, ay, _), (bx, by, _) = feet["left"], feet["right"]
        abx, aby = bx - ax, by - ay
        s = ((zx - ax) * abx + (zy - ay) * aby) / max(abx * abx + aby * aby, 1e-9)
        s = min(1.0, max(0.0, s))
        shares = (("left", 1.0 - s), ("right", s))
    else:
        shares = ((next(iter(feet)), 1.0),)
    forces = [0.0] * 8
    hx, hy = foot_length / 2, foot_width / 2
    for side, share in shares:
        if share <= 0:
            continue
        foot = feet[side]
        lx, ly = to_local(foot, zx - foot[0], zy - foot[1])
        u = min(1.0, max(0.0, (lx + hx) / (2 * hx)))   # 0 heel .. 1 toe
        v = min(1.0, max(0.0, (ly + hy) / (2 * hy)))   # 0 right .. 1 left
        base = 0 if side == "left" else 4
        f = share * weight
        forces[base:base + 4] = (f * u * v, f * u * (1 - v), f * (1 - u) * (1 - v),
                                 f * (1 - u) * v)
    return forces
