"""Time-optimal speed along a fixed path under speed and acceleration limits.

The path is split into segments, each with its own speed limit (on an arc of radius R
the turn-rate limit caps v at omega_max * R). The fastest profile is the pointwise
minimum of a forward pass (accelerate as hard as allowed) and a backward pass (brake as
late as allowed). With piecewise-constant limits both passes have closed forms at the
segment boundaries, and inside a segment the profile is a trapezoid (or triangle)
between its boundary speeds, so the whole profile is a short list of
constant-acceleration phases: exact, and compiled (numba, cached on disk), since
steering computes one for every ChooseParent and Rewire candidate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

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
        n, duration, end_speed = truncation(self.s0, self.t0, self.v0, self.acc, float(s_max))
        return SpeedProfile(self.s0[:n], self.t0[:n], self.v0[:n], self.acc[:n], float(s_max),
                            duration, end_speed)


def time_optimal(lengths: list[float], limits: list[float], v_start: float, v_end: float | None,
                 accel: float) -> SpeedProfile | None:
    """Fastest profile over consecutive segments (metres, speed limits), from v_start to
    v_end (None: as fast as possible at the end). None when infeasible: v_start above the
    first limit, or v_end neither reachable nor brakeable to in the distance."""
    if len(lengths) != len(limits):
        raise ValueError("one speed limit per segment")
    ok, s0, t0, v0, acc, end_speed = phases(
        np.asarray(lengths, dtype=float), np.asarray(limits, dtype=float), float(v_start),
        math.nan if v_end is None else float(v_end), float(accel))
    if not ok:
        return None
    if s0.size == 0:
        return SpeedProfile(np.zeros(1), np.zeros(1), np.array([v_start]), np.zeros(1), 0.0, 0.0,
                            v_start)
    length, duration = s0[-1], t0[-1]
    return SpeedProfile(s0[:-1], t0[:-1], v0[:-1], acc[:-1], float(length), float(duration),
                        float(end_speed))


@njit(cache=True)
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
    return ((d_up * scale, v_in, accel, peak), (cruise * scale, peak, 0.0, peak),
            (d_down * scale, peak, -accel, v_out))



@njit("Tuple((boolean, int64, float64))(float64[:], float64[:], float64, float64, float64,"
      " float64[:, :], float64[:, :])", cache=True)
def phases_into(lengths: np.ndarray, limits: np.ndarray, v_start: float, v_end: float,
                accel: float, out: np.ndarray, work: np.ndarray) -> tuple[bool, int, float]:
    """`phases` into caller-owned arrays, for kernels that time many paths: the rows
    s0, t0, v0, acc of out (4, >= 3 n + 1) take the phases and the closing row.
    `work` (5, >= n + 1) is scratch. Returns feasible, the number of rows used (0: no
    phases) and the end speed."""
    if v_start > limits[0] + TOL:
        return False, 0, 0.0
    seg_len, seg_lim, cap, forward, backward = work[0], work[1], work[2], work[3], work[4]
    n = 0
    for k in range(lengths.size):
        if lengths[k] > TOL:
            seg_len[n], seg_lim[n] = lengths[k], limits[k]
            n += 1
    if n == 0:
        if not math.isnan(v_end) and abs(v_end - v_start) > TOL:
            return False, 0, 0.0
        return True, 0, v_start
    if v_start > seg_lim[0] + TOL:
        return False, 0, 0.0
    # boundary speed caps: a boundary obeys both neighbouring limits
    cap[0], cap[n] = seg_lim[0], seg_lim[n - 1]
    for k in range(n - 1):
        cap[k + 1] = min(seg_lim[k], seg_lim[k + 1])
    forward[0] = v_start
    for k in range(n):
        forward[k + 1] = min(cap[k + 1], math.sqrt(forward[k] ** 2 + 2 * accel * seg_len[k]))
    if math.isnan(v_end):
        v_end = forward[n]
    elif v_end > forward[n] + TOL:
        return False, 0, 0.0
    backward[n] = v_end
    for k in range(n - 1, -1, -1):
        backward[k] = min(cap[k], math.sqrt(backward[k + 1] ** 2 + 2 * accel * seg_len[k]))
    if backward[0] < v_start - TOL:
        return False, 0, 0.0
    # the profile's boundary speeds, kept in `backward`: the lower of the two passes
    for k in range(1, n):
        backward[k] = min(forward[k], backward[k])
    backward[0], backward[n] = v_start, min(min(forward[n], backward[n]), v_end)
    w = backward
    s0, t0, v0, acc = out[0], out[1], out[2], out[3]
    m = 0
    s = t = 0.0
    for k in range(n):
        trap = _trapezoid(w[k], w[k + 1], seg_lim[k], accel, seg_len[k])
        for j in range(3):
            ds, v, a, v_out = trap[j]
            if ds <= 0:
                continue
            s0[m], t0[m], v0[m], acc[m] = s, t, v, a
            m += 1
            t += (2 * ds / (v + v_out)) if v + v_out > 0 else 0.0
            s += ds
    s0[m], t0[m], v0[m], acc[m] = s, t, w[n], 0.0
    return True, m + 1, w[n]


@njit("Tuple((boolean, float64[:], float64[:], float64[:], float64[:], float64))"
      "(float64[:], float64[:], float64, float64, float64)", cache=True)
def phases(lengths: np.ndarray, limits: np.ndarray, v_start: float, v_end: float,
           accel: float) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """The compiled core of `time_optimal` (v_end NaN: free). Returns feasible, then the
    phases' start arc lengths, start times, start speeds and accelerations with one
    closing row (total length, total duration), and the end speed. No phases at all
    when every segment is empty (the robot stays where it is)."""
    n = lengths.size
    out, work = np.empty((4, 3 * n + 1)), np.empty((5, n + 1))
    ok, rows, end_speed = phases_into(lengths, limits, v_start, v_end, accel, out, work)
    return ok, out[0, :rows], out[1, :rows], out[2, :rows], out[3, :rows], end_speed


@njit("Tuple((int64, float64, float64))(float64[:], float64[:], float64[:], float64[:],"
      " float64)", cache=True)
def truncation(s0: np.ndarray, t0: np.ndarray, v0: np.ndarray, acc: np.ndarray,
               s_max: float) -> tuple[int, float, float]:
    """Where the phases (start arc lengths s0 from 0, start times t0, start speeds v0,
    accelerations acc) reach arc length s_max, short of their end: how many of them have
    begun, the time and the speed (`SpeedProfile.truncated`)."""
    k = 0
    while k + 1 < s0.size and s0[k + 1] <= s_max:
        k += 1
    ds, v, a = s_max - s0[k], v0[k], acc[k]
    if abs(a) < 1e-12:
        tau = ds / v
    else:
        tau = (-v + math.sqrt(max(v * v + 2 * a * ds, 0.0))) / a
    return k + 1, t0[k] + tau, max(v + a * tau, 0.0)


@njit("float64(float64, float64, float64, float64, float64)", cache=True)
def least_run_time(length: float, v0: float, v1: float, top: float, accel: float) -> float:
    """Least time to cover at least `length` from speed v0 to speed v1 under the top
    speed and acceleration: accelerate, cruise, brake, over no less than the distance
    the speed change itself takes (the time only grows with the distance from there).
    A lower bound on any profile's duration along a path of that length."""
    length = max(length, abs(v1 * v1 - v0 * v0) / (2 * accel))
    peak = math.sqrt((v0 * v0 + v1 * v1) / 2 + accel * length)
    if peak <= top:
        return (2 * peak - v0 - v1) / accel
    return length / top + ((top - v0) ** 2 + (top - v1) ** 2) / (2 * accel * top)
