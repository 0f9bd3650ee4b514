"""The constant-curvature arc edge and its geometry: the motion of a base at a constant
speed and curvature, its states at any times on arrays (numpy), its pose in plain floats
(a compiled kernel, which other kernels call too), and its chords and evenly spaced
states, each in one compiled call (the checks of every manipulation edge ask for them).

The manipulation primitive drives on these arcs; its entry placement and completion
target build on the same formulas, so each lives once, here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from planner.compiled_planar import compiled_wrap_angle
from planner.planar import wrap_angles
from planner.primitive import Edge
from planner.state import TAU, THETA, V, X, Y, states


@dataclass
class ArcEdge(Edge):
    """Constant speed v and curvature k for `duration`, tau rising linearly."""

    v: float
    curvature: float
    tau_rate: float
    max_sagitta: float

    def geometry(self) -> tuple[np.ndarray, float]:
        return arc_chords(self.start, self.v, self.curvature, self.duration, self.max_sagitta)

    def sample(self, times: np.ndarray) -> np.ndarray:
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        return arc_states(self.start[None], self.v, self.curvature, self.tau_rate, t)

    def sample_evenly(self, n: int) -> np.ndarray:
        """`sample` at linspace(0, duration, n), in one compiled call (`arc_samples`)."""
        return arc_samples(self.start, self.v, self.curvature, self.tau_rate,
                           self.duration, n)

    def controls(self, times: np.ndarray) -> np.ndarray:
        n = np.asarray(times).size
        return np.tile([self.v, self.v * self.curvature], (n, 1))


def arc_states(starts: np.ndarray, v: np.ndarray | float, k: np.ndarray | float,
                tau_rate: np.ndarray | float, t: np.ndarray) -> np.ndarray:
    """`ArcEdge.sample` of many edges at once: the state (N, 5) t (N,) seconds along the
    arc of speed v, curvature k and tau rate from starts (N or 1, 5) (each broadcast)."""
    out = states(t.size)
    x, y, th = _arcs(starts[:, X], starts[:, Y], starts[:, THETA], k, v * t)
    out[:, X], out[:, Y], out[:, THETA] = x, y, wrap_angles(th)
    out[:, V] = v
    out[:, TAU] = np.minimum(starts[:, TAU] + tau_rate * t, 1.0)
    return out


def arc_end(start: np.ndarray, v: float, k: float, t: float) -> tuple[float, float, float]:
    """The pose x, y, heading (unwrapped) t seconds along the arc from start, in plain
    floats."""
    x, y, th = start[:THETA + 1].tolist()
    return arc_step(x, y, th, float(k), float(v * t))


@njit("UniTuple(float64, 3)(float64, float64, float64, float64, float64)", cache=True)
def arc_step(x: float, y: float, th: float, k: float, s: float) -> tuple[float, float, float]:
    """x, y, heading (unwrapped) s metres along an arc of curvature k from (x, y, th), in
    plain floats (compiled, for the kernels and `arc_end`; `_arcs` on arrays)."""
    if abs(k) < 1e-12:
        return x + s * math.cos(th), y + s * math.sin(th), th
    th1 = th + k * s
    return x + (math.sin(th1) - math.sin(th)) / k, y - (math.cos(th1) - math.cos(th)) / k, th1


@njit("Tuple((float64[:, ::1], float64))(float64[:], float64, float64, float64, float64)",
      cache=True)
def arc_chords(start: np.ndarray, v: float, k: float, duration: float, max_sagitta: float
               ) -> tuple[np.ndarray, float]:
    """`ArcEdge.geometry`: chord vertices (M, 2) of the arc, each chord at most
    max_sagitta from it, at times linspace(0, duration, M), and the chords' actual
    sagitta. (Compiled: every manipulation edge checked and every entry placed asks.)"""
    length = v * duration
    if length > 0 and abs(k) > 1e-12:
        step = 2.0 * math.acos(max(1.0 - max_sagitta * abs(k), -1.0)) / abs(k)
        n = max(1, int(math.ceil(length / step)))
        angle = min(length, step) * abs(k)
        sagitta = (1.0 - math.cos(angle / 2.0)) / abs(k)
    else:
        n, sagitta = 1, 0.0
    count = n + 1 if length > 0 else 1  # a base that stays put: its start alone
    out = np.empty((count, 2))
    for j in range(count):
        t = duration if j == n else j * (duration / n)
        out[j, 0], out[j, 1], _ = arc_step(start[X], start[Y], start[THETA], k, v * t)
    return out, sagitta


@njit("float64[:, ::1](float64[:], float64, float64, float64, float64, int64)", cache=True)
def arc_samples(start: np.ndarray, v: float, k: float, tau_rate: float, duration: float,
                n: int) -> np.ndarray:
    """`ArcEdge.sample` at times linspace(0, duration, n >= 2), the states (n, 5) in one
    compiled call (Unfeasible checks every manipulation edge at these, entry placement
    every completion arc)."""
    out = np.empty((n, 5))
    step = duration / (n - 1)
    for j in range(n):
        t = duration if j == n - 1 else min(max(j * step, 0.0), duration)
        x, y, th = arc_step(start[X], start[Y], start[THETA], k, v * t)
        out[j, X], out[j, Y], out[j, THETA] = x, y, compiled_wrap_angle(th)
        out[j, V], out[j, TAU] = v, min(start[TAU] + tau_rate * t, 1.0)
    return out


def _arcs(x: np.ndarray, y: np.ndarray, th: np.ndarray, k: np.ndarray, s: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`arc_step` element-wise over arrays (broadcast together), one curvature for all or
    each its own."""
    if np.ndim(k) == 0:
        if abs(k) < 1e-12:
            return x + s * np.cos(th), y + s * np.sin(th), th
        th1 = th + k * s
        return x + (np.sin(th1) - np.sin(th)) / k, y - (np.cos(th1) - np.cos(th)) / k, th1
    straight = np.abs(k) < 1e-12
    if straight.all():
        return x + s * np.cos(th), y + s * np.sin(th), th + 0.0 * s
    th1 = th + k * s
    if not straight.any():
        return x + (np.sin(th1) - np.sin(th)) / k, y - (np.cos(th1) - np.cos(th)) / k, th1
    kk = np.where(straight, 1.0, k)
    return (np.where(straight, x + s * np.cos(th), x + (np.sin(th1) - np.sin(th)) / kk),
            np.where(straight, y + s * np.sin(th), y - (np.cos(th1) - np.cos(th)) / kk),
            np.where(straight, th, th1))
