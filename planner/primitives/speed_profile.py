"""Time-optimal speed along a fixed path under speed and acceleration limits.

The path is split into segments, each with its own speed limit (on an arc of radius R
the turn-rate limit caps v at omega_max * R). The fastest profile is the pointwise
minimum of a forward pass (accelerate as hard as allowed) and a backward pass (brake as
late as allowed). With piecewise-constant limits both passes have closed forms at the
segment boundaries, and inside a segment the profile is a trapezoid (or triangle)
between its boundary speeds, so the whole profile is a short list of
constant-acceleration phases: exact, and cheap enough for every ChooseParent candidate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TOL = 1e-9


@dataclass(frozen=True)
class SpeedProfile:
    """Phases of constant acceleration: start arc length, start time, start speed, accel."""

    s0: np.ndarray
    t0: np.ndarray
    v0: np.ndarray
    acc: np.ndarray
    length: float
    duration: float
    end_speed: float  # exact, not accumulated: a stop is 0.0, not 1e-9

    def at_time(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Arc length and speed at the given times."""
        tq = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        i = np.clip(np.searchsorted(self.t0, tq, side="right") - 1, 0, self.s0.size - 1)
        tau = tq - self.t0[i]
        s = self.s0[i] + self.v0[i] * tau + 0.5 * self.acc[i] * tau * tau
        v = np.where(tq >= self.duration, self.end_speed,
                     np.maximum(self.v0[i] + self.acc[i] * tau, 0.0))
        return np.minimum(s, self.length), v

    def truncated(self, s_max: float) -> SpeedProfile:
        """The same motion, stopped (in distance, not in speed) at arc length s_max."""
        if s_max >= self.length - TOL:
            return self
        k = int(np.searchsorted(self.s0, s_max, side="right") - 1)
        ds, v, a = s_max - self.s0[k], self.v0[k], self.acc[k]
        if abs(a) < 1e-12:
            tau = ds / v
        else:
            tau = (-v + math.sqrt(max(v * v + 2 * a * ds, 0.0))) / a
        return SpeedProfile(self.s0[: k + 1], self.t0[: k + 1], self.v0[: k + 1],
                            self.acc[: k + 1], float(s_max), float(self.t0[k] + tau),
                            float(max(v + a * tau, 0.0)))


def time_optimal(lengths: list[float], limits: list[float], v_start: float, v_end: float | None,
                 accel: float) -> SpeedProfile | None:
    """Fastest profile over consecutive segments (metres, speed limits), from v_start to
    v_end (None: as fast as possible at the end). None when infeasible: v_start above the
    first limit, or v_end neither reachable nor brakeable to in the distance."""
    segs = [(length, lim) for length, lim in zip(lengths, limits, strict=True) if length > TOL]
    if v_start > limits[0] + TOL:
        return None
    if not segs:
        if v_end is not None and abs(v_end - v_start) > TOL:
            return None
        return SpeedProfile(np.zeros(1), np.zeros(1), np.array([v_start]), np.zeros(1), 0.0, 0.0,
                            v_start)
    if v_start > segs[0][1] + TOL:
        return None
    n = len(segs)
    # boundary speed caps: a boundary obeys both neighbouring limits
    cap = [segs[0][1]] + [min(segs[k][1], segs[k + 1][1]) for k in range(n - 1)] + [segs[-1][1]]
    forward = [v_start]
    for k, (length, _) in enumerate(segs):
        forward.append(min(cap[k + 1], math.sqrt(forward[k] ** 2 + 2 * accel * length)))
    if v_end is None:
        v_end = forward[-1]
    elif v_end > forward[-1] + TOL:
        return None
    backward = [0.0] * (n + 1)
    backward[n] = v_end
    for k in range(n - 1, -1, -1):
        backward[k] = min(cap[k], math.sqrt(backward[k + 1] ** 2 + 2 * accel * segs[k][0]))
    if backward[0] < v_start - TOL:
        return None
    w = [min(f, b) for f, b in zip(forward, backward, strict=True)]
    w[0], w[-1] = v_start, min(w[-1], v_end)
    s0, t0, v0, acc = [], [], [], []
    s = t = 0.0
    for k, (length, lim) in enumerate(segs):
        for ds, v, a, v_out in _trapezoid(w[k], w[k + 1], lim, accel, length):
            if ds <= 0:
                continue
            s0.append(s)
            t0.append(t)
            v0.append(v)
            acc.append(a)
            t += (2 * ds / (v + v_out)) if v + v_out > 0 else 0.0
            s += ds
    return SpeedProfile(np.array(s0), np.array(t0), np.array(v0), np.array(acc), s, t, w[-1])


def _trapezoid(v_in: float, v_out: float, lim: float, accel: float, length: float):
    """Phases (distance, start speed, acceleration, end speed) of the fastest run over
    `length` from v_in to v_out under `lim`: accelerate, cruise, brake. The end speeds
    are the known ones, not sqrt(v^2 + 2 a ds): near a stop that square root cancels
    catastrophically (1e-17 under the root is 4e-9 m/s, and a phase time that is off)."""
    peak2 = (v_in * v_in + v_out * v_out) / 2 + accel * length
    peak = min(math.sqrt(peak2), lim)
    d_up = max((peak * peak - v_in * v_in) / (2 * accel), 0.0)
    d_down = max((peak * peak - v_out * v_out) / (2 * accel), 0.0)
    cruise = max(length - d_up - d_down, 0.0)
    scale = length / (d_up + d_down + cruise) if d_up + d_down + cruise > 0 else 0.0
    return [(d_up * scale, v_in, accel, peak), (cruise * scale, peak, 0.0, peak),
            (d_down * scale, peak, -accel, v_out)]
