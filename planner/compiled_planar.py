"""planar.py's formulas compiled for the kernels: the same functions, not copies, so a
kernel that wraps an angle or changes frames cannot drift from the rest of the project."""

from __future__ import annotations

from numba import njit

from planner.planar import to_local, to_world, wrap_angle

compiled_wrap_angle = njit("float64(float64)", cache=True)(wrap_angle)
compiled_to_local = njit("UniTuple(float64, 2)(UniTuple(float64, 3), float64, float64)",
                         cache=True)(to_local)
compiled_to_world = njit("UniTuple(float64, 2)(UniTuple(float64, 3), float64, float64)",
                         cache=True)(to_world)
