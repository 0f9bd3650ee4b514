"""Confidence intervals for success rates measured over a handful of seeds."""

from __future__ import annotations

import math


def wilson_interval(successes: int, runs: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval (95% by default) for a binomial proportion.

    Unlike the normal approximation it stays inside [0, 1] and is not a point at 0 or n
    successes: 20 of 20 gives about [0.84, 1.0], not [1.0, 1.0].
    """
    if runs <= 0:
        raise ValueError("a success rate needs at least one run")
    if not 0 <= successes <= runs:
        raise ValueError(f"{successes} successes out of {runs} runs")
    p = successes / runs
    z2 = z * z
    centre = (p + z2 / (2 * runs)) / (1 + z2 / runs)
    half = z * math.sqrt(p * (1 - p) / runs + z2 / (4 * runs * runs)) / (1 + z2 / runs)
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == runs else min(1.0, centre + half)
    return lo, hi
