"""Easing of a controller's targets between two poses, shared by the arm controllers."""

from __future__ import annotations


def smoothstep(s: float) -> float:
    """3 s^2 - 2 s^3 on s clipped to [0, 1]: starts and ends with zero slope, so a target
    moved along it starts and stops without a jump in velocity."""
    s = min(1.0, max(0.0, float(s)))
    return s * s * (3.0 - 2.0 * s)
