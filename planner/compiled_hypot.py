"""math.hypot of two floats, compiled, to the last bit: the kernels measure the distances
the manipulation's arcs run (and so their durations and costs) as the Python-level code
did. libm's hypot, which numba and numpy call, is an ulp off math.hypot on about one
pair in 200, so plans would change with it.

CPython 3.11 (this project's interpreter) computes math.hypot(x, y) by scaling both to
[0.5, 1) by a power of two (lossless), summing their squares with Veltkamp-Dekker
splits and compensated sums, and refining the square root with one differential
correction; below the normal range it divides by the larger one instead. The steps
here are that computation in the same order (no fast-math: numba keeps every rounding
as written). tests/planner/test_compiled_hypot.py holds it to math.hypot on millions
of pairs and the edge cases; a newer interpreter (3.12 changed the algorithm) fails it.
"""

from __future__ import annotations

import math

from numba import njit

#: 2 ** 27 + 1: splits a double into halves whose products are exact (Veltkamp)
_SPLITTER = 134217729.0


@njit("UniTuple(float64, 2)(float64)", cache=True)
def _split(x: float) -> tuple[float, float]:
    """x as hi + lo with at most 26 significant bits each (hi * hi, hi * lo exact)."""
    t = x * _SPLITTER
    hi = t - (t - x)
    return hi, x - hi


@njit("UniTuple(float64, 2)(float64, float64)", cache=True)
def _compensated(total: float, x: float) -> tuple[float, float]:
    """total + x rounded, and what the rounding lost ((total - sum) + x, exact where
    |total| >= |x|)."""
    summed = total + x
    return summed, (total - summed) + x


@njit("float64(float64, float64)", cache=True)
def compiled_hypot(x: float, y: float) -> float:
    """math.hypot(x, y) exactly as CPython 3.11 rounds it."""
    x, y = abs(x), abs(y)
    largest = 0.0
    if x > largest:
        largest = x
    if y > largest:
        largest = y
    if math.isinf(largest):
        return largest
    if math.isnan(x) or math.isnan(y):
        return math.nan
    if largest == 0.0:
        return largest
    exponent = math.frexp(largest)[1]
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    if exponent < -1023:  # subnormal: a scale of 2 ** -exponent would overflow
        for value in (x, y):
            square = value / largest
            csum, lost = _compensated(csum, square * square)
            frac1 += lost
        return largest * math.sqrt(csum - 1.0 + frac1)
    scale = math.ldexp(1.0, -exponent)
    for value in (x, y):
        hi, lo = _split(value * scale)
        csum, lost = _compensated(csum, hi * hi)
        frac1 += lost
        csum, lost = _compensated(csum, 2.0 * hi * lo)
        frac2 += lost
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    hi, lo = _split(h)
    csum, lost = _compensated(csum, -hi * hi)
    frac1 += lost
    csum, lost = _compensated(csum, -2.0 * hi * lo)
    frac2 += lost
    csum, lost = _compensated(csum, -lo * lo)
    frac3 += lost
    correction = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + correction / (2.0 * h)) / scale
