"""`compiled_hypot` is math.hypot to the last bit: on millions of pairs of every scale
and on the edge cases (the kernels' arc durations, and so the plans, hang on it)."""

import math

import numpy as np
import pytest
from numba import njit

from planner.compiled_hypot import compiled_hypot


@njit(cache=True)
def _hypots(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = compiled_hypot(x[i], y[i])
    return out


def _pairs(kind: str, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    if kind == "planner":  # the gaps between states of a scene some metres across
        return rng.uniform(-3.0, 3.0, n), rng.uniform(-3.0, 3.0, n)
    if kind == "close":  # nearly equal sides, and one side far smaller than the other
        x = rng.uniform(-1.0, 1.0, n)
        return x, np.where(rng.random(n) < 0.5, x * (1 + rng.normal(0, 1e-8, n)),
                           x * 10.0 ** rng.uniform(-20, 0, n))
    exponents = {"wide": (-300, 300), "subnormal": (-323, -300)}[kind]
    scale = 10.0 ** rng.uniform(*exponents, (2, n))
    signs = rng.choice([-1.0, 1.0], (2, n))
    return signs[0] * scale[0] * rng.random(n), signs[1] * scale[1] * rng.random(n)


@pytest.mark.parametrize("kind", ["planner", "close", "wide", "subnormal"])
def test_compiled_hypot_is_math_hypot_bit_for_bit(kind):
    x, y = _pairs(kind, np.random.default_rng(len(kind)), 1_000_000)
    want = np.fromiter(map(math.hypot, x.tolist(), y.tolist()), float, x.size)
    np.testing.assert_array_equal(_hypots(x, y).view(np.int64), want.view(np.int64))


def test_compiled_hypot_edge_cases_are_math_hypot():
    tiny, huge = 5e-324, 1.7976931348623157e308
    values = [0.0, -0.0, 1.0, -3.0, tiny, -tiny, 2.2250738585072014e-308, huge, -huge,
              math.inf, -math.inf, math.nan]
    for x in values:
        for y in values:
            want, got = math.hypot(x, y), compiled_hypot(x, y)
            assert (math.isnan(want) and math.isnan(got)) or \
                (got == want and math.copysign(1, got) == math.copysign(1, want)), (x, y)
