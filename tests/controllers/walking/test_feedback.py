"""DCM feedback, the LIPM's ZMP and its split over the soles, as pure functions."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from controllers.walking.feedback import corner_forces, dcm_shift, lipm_zmp
from models.g1_params import G1_WALK

OMEGA = G1_WALK.omega
GAIN, CLIP = 1.0, 0.05
L, W = G1_WALK.foot_length, G1_WALK.foot_width


def _shift(planned_stance, measured_stance, com_error=(0.0, 0.0), vel_error=(0.0, 0.0),
           offset=(0.0, 0.0)):
    """The shift for a planned CoM at rest over the planned stance, and a measured CoM
    off by com_error (+ vel_error / omega at the capture point), both measured things
    moved by `offset` (drift between placo's world and MuJoCo's)."""
    px, py, _ = planned_stance
    measured = (measured_stance[0] + offset[0], measured_stance[1] + offset[1],
                measured_stance[2])
    com_m = (px + com_error[0] + offset[0], py + com_error[1] + offset[1], 0.6)
    return dcm_shift(planned_stance, measured, (px, py, 0.6), (0.0, 0.0, 0.0),
                     com_m, (*vel_error, 0.0), OMEGA, GAIN, CLIP)


def test_no_capture_point_error_no_shift():
    assert _shift((1.0, 2.0, 0.3), (1.0, 2.0, 0.3)) == pytest.approx((0.0, 0.0), abs=1e-15)


def test_the_shift_leans_against_the_capture_point_error():
    sx, sy = _shift((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), com_error=(0.01, 0.0),
                    vel_error=(0.0, 0.02 * OMEGA))
    assert (sx, sy) == pytest.approx((-GAIN * 0.01, -GAIN * 0.02))


def test_drift_between_the_worlds_is_not_a_fall():
    """Stance and CoM measured 0.3 m away from placo's world, consistently: no shift."""
    assert _shift((0.5, 0.1, 0.4), (0.5, 0.1, 0.4), offset=(0.3, -0.2)) == pytest.approx(
        (0.0, 0.0), abs=1e-12)


def test_the_error_is_read_in_the_stance_axes():
    """The same error relative to a stance turned 90 degrees in MuJoCo's world but not in
    placo's is a sideways error, shifted along placo's stance axes."""
    sx, sy = _shift((0.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2), com_error=(0.0, 0.01))
    assert (sx, sy) == pytest.approx((-GAIN * 0.01, 0.0), abs=1e-12)


def test_the_shift_is_clipped():
    sx, sy = _shift((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), com_error=(0.3, -0.4))
    assert math.hypot(sx, sy) == pytest.approx(CLIP)
    assert sy / sx == pytest.approx(-0.4 / 0.3)


def test_lipm_zmp_is_com_minus_acceleration_over_omega_squared():
    zx, zy = lipm_zmp((1.0, 2.0, 0.6), (0.1 * OMEGA**2, -0.2 * OMEGA**2, 0.0), OMEGA)
    assert (zx, zy) == pytest.approx((0.9, 2.2))


def _centre_of_pressure(forces, feet):
    """Where the eight corner forces put the centre of pressure (placo's corner order)."""
    corners = ((L / 2, W / 2), (L / 2, -W / 2), (-L / 2, -W / 2), (-L / 2, W / 2))
    total = sx = sy = 0.0
    for base, side in ((0, "left"), (4, "right")):
        if side not in feet:
            continue
        x, y, yaw = feet[side]
        c, s = math.cos(yaw), math.sin(yaw)
        for k, (cx, cy) in enumerate(corners):
            f = forces[base + k]
            total += f
            sx += f * (x + c * cx - s * cy)
            sy += f * (y + s * cx + c * cy)
    return total, sx / total, sy / total


@pytest.mark.parametrize("zmp", [(0.31, 0.105), (0.25, 0.09), (0.3, 0.1)])
def test_single_support_puts_the_centre_of_pressure_on_the_zmp(zmp):
    feet = {"left": (0.3, 0.1, 0.4)}
    forces = corner_forces(zmp, feet, 300.0, L, W)
    assert forces[4:] == [0.0] * 4 and min(forces) >= 0.0
    total, cx, cy = _centre_of_pressure(forces, feet)
    assert total == pytest.approx(300.0)
    assert (cx, cy) == pytest.approx(zmp, abs=1e-12)


def test_double_support_shares_the_weight_by_where_the_zmp_lies():
    """Between the feet, the weight is shared by the ZMP's place on the line joining
    them; each foot's share presses on its sole's point nearest the ZMP (the inner edge)."""
    feet = {"left": (0.0, 0.1, 0.0), "right": (0.0, -0.1, 0.0)}
    forces = corner_forces((0.0, 0.05), feet, 300.0, L, W)
    assert sum(forces[:4]) == pytest.approx(0.75 * 300.0)
    assert sum(forces[4:]) == pytest.approx(0.25 * 300.0)
    total, cx, cy = _centre_of_pressure(forces, feet)
    inner = 0.1 - W / 2
    assert (total, cx, cy) == pytest.approx((300.0, 0.0, 0.75 * inner - 0.25 * inner))


def test_double_support_with_the_zmp_on_a_sole_loads_that_foot_only():
    feet = {"left": (0.0, 0.1, 0.2), "right": (0.05, -0.1, 0.2)}
    forces = corner_forces((0.01, 0.11), feet, 300.0, L, W)
    assert forces[4:] == [0.0] * 4
    total, cx, cy = _centre_of_pressure(forces, {"left": feet["left"]})
    assert (total, cx, cy) == pytest.approx((300.0, 0.01, 0.11), abs=1e-12)


def test_a_zmp_outside_the_soles_loads_the_nearest_edge():
    feet = {"left": (0.0, 0.1, 0.0), "right": (0.0, -0.1, 0.0)}
    forces = corner_forces((0.5, 0.4), feet, 300.0, L, W)
    assert forces[4:] == [0.0] * 4 and min(forces) >= 0.0
    assert forces[0] == pytest.approx(300.0)          # all on the left toe-left corner


def test_the_pure_pieces_import_without_placo_or_mujoco():
    """Footsteps, walkability, feedback, the re-plan schedule, planar poses and the
    telemetry need neither engine."""
    code = ("import sys\n"
            "import controllers.walking.feedback, controllers.walking.footsteps\n"
            "import controllers.walking.replan, controllers.walking.walkable\n"
            "import controllers.walking.planar, controllers.walking.telemetry\n"
            "print(sorted(m for m in ('placo', 'mujoco', 'pinocchio') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"
