"""The arcs the manipulation primitive drives on, compiled: the exact connection onto
a state (one pair, or a whole Near set's pairs in one call, as ChooseParent and Rewire
ask, with the cost bounds that pick which pairs are worth it) and the completion arc an
entry's whole task runs on.

The primitive (planner/primitives/manipulation.py) steers, checks and builds edges;
the formulas of its arcs live once, here, for it and for the entry placement.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.compiled_hypot import compiled_hypot
from planner.compiled_planar import compiled_to_local, compiled_to_world, compiled_wrap_angle
from planner.primitives.arc import arc_step


@njit("float64(float64, float64, float64)", cache=True)
def max_curvature(v: float, max_turn_rate: float, tightest: float) -> float:
    """The tightest arc a base at speed v > 0 may drive while manipulating: its turn
    rate, and the turn radius the arm can follow at low speed."""
    return min(max_turn_rate / v, tightest)


@njit("UniTuple(float64, 4)(float64, float64, float64, float64, float64, float64, float64,"
      " float64, float64, float64, float64, float64)", cache=True)
def connection_arc(x0: float, y0: float, th0: float, v: float, tau0: float, x1: float,
                   y1: float, tau1: float, fastest: float, rate: float,
                   max_turn_rate: float, tightest: float) -> tuple[float, float, float, float]:
    """The exact arc from (x0, y0, th0) at speed v and progress tau0 onto (x1, y1) and
    tau1: v, curvature, duration and tau's rate; NaNs where none exists. Tau
    must rise (to at most 1) no faster than `rate`, the start be no faster than
    `fastest`, a standing base stay put, and a moving one reach x1, y1 on an arc at its
    speed no tighter than `max_curvature`."""
    none = (math.nan, math.nan, math.nan, math.nan)
    progress = tau1 - tau0
    if progress < 1e-9 or tau1 > 1.0 or v > fastest:
        return none
    d = compiled_hypot(x1 - x0, y1 - y0)  # (math.hypot's rounding: `compiled_hypot`)
    if v <= 1e-9:
        return none if d > 1e-9 else (0.0, 0.0, progress / rate, rate)
    if d < 1e-9:
        return none
    alpha = compiled_wrap_angle(math.atan2(y1 - y0, x1 - x0) - th0)
    k = 2.0 * math.sin(alpha) / d
    if abs(k) > max_curvature(v, max_turn_rate, tightest):
        return none
    arc = d * (alpha / math.sin(alpha)) if abs(alpha) > 1e-9 else d
    duration = arc / v
    if progress / duration > rate * (1 + 1e-9):
        return none  # tau cannot keep up with the base: the arm is too slow
    return v, k, duration, progress / duration


@njit("float64[:, ::1](float64[:, ::1], float64[:, ::1], float64, float64, float64, float64)",
      cache=True)
def connection_arcs(starts: np.ndarray, ends: np.ndarray, fastest: float, rate: float,
                    max_turn_rate: float, tightest: float) -> np.ndarray:
    """`connection_arc` from each start onto its end (N or 1, 5 each, broadcast), as rows
    (N, 4). (Compiled as a whole: ChooseParent and Rewire ask for every Near candidate.)"""
    n = max(starts.shape[0], ends.shape[0])
    out = np.empty((n, 4))
    for i in range(n):
        s, e = starts[min(i, starts.shape[0] - 1)], ends[min(i, ends.shape[0] - 1)]
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = connection_arc(
            s[0], s[1], s[2], s[3], s[4], e[0], e[1], e[4], fastest, rate, max_turn_rate,
            tightest)
    return out


@njit("UniTuple(float64, 5)(float64, float64, float64, float64, float64, float64, float64,"
      " float64, float64)", cache=True)
def connection_end(x0: float, y0: float, th0: float, v: float, k: float, duration: float,
                   x1: float, y1: float, tau1: float
                   ) -> tuple[float, float, float, float, float]:
    """The state (x, y, wrapped heading, v, tau) where the edge of `connection_arc`'s arc
    (v, curvature k, duration) from (x0, y0, th0) ends: exactly at x1, y1 when the base
    moves, and at tau1."""
    x, y, th = arc_step(x0, y0, th0, k, v * duration)
    if v > 1e-9:
        x, y = x1, y1
    return x, y, compiled_wrap_angle(th), v, tau1


@njit("boolean(float64[:], float64, float64, float64, float64[:], float64[:])", cache=True)
def reproduces(start: np.ndarray, v: float, k: float, duration: float, end: np.ndarray,
               tolerance: np.ndarray) -> bool:
    """Whether the edge of the arc (v, k, duration) from start ends at `end`
    (`connection_end`) within `tolerance` in each dimension, the heading's gap wrapped
    (`Primitive.same_state`, compiled: Rewire asks of every end whose arc is cheaper)."""
    x, y, th, v_end, tau = connection_end(start[0], start[1], start[2], v, k, duration,
                                          end[0], end[1], end[4])
    return abs(x - end[0]) <= tolerance[0] and abs(y - end[1]) <= tolerance[1] \
        and abs(compiled_wrap_angle(th - end[2])) <= tolerance[2] \
        and abs(v_end - end[3]) <= tolerance[3] and abs(tau - end[4]) <= tolerance[4]


@njit("float64(float64, float64, float64)", cache=True)
def progress_time(tau0: float, tau1: float, rate: float) -> float:
    """The least time any manipulation edge from progress tau0 to tau1 takes: tau's rise
    at the full `rate` (`Manipulation.cost_many`, the cost bound)."""
    return max(tau1 - tau0, 0.0) / rate


@njit("float64[::1](float64[:, :], float64[:, :], float64)", cache=True)
def progress_times(starts: np.ndarray, ends: np.ndarray, rate: float) -> np.ndarray:
    """`progress_time` from each start to its end (N or 1, 5 each, broadcast)."""
    n = max(starts.shape[0], ends.shape[0])
    out = np.empty(n)
    for i in range(n):
        out[i] = progress_time(starts[min(i, starts.shape[0] - 1), 4],
                               ends[min(i, ends.shape[0] - 1), 4], rate)
    return out


@njit("float64[:, ::1](float64[:, ::1], float64[:], float64[::1], float64, float64,"
      " float64, float64, float64, float64)", cache=True)
def parent_arcs(starts: np.ndarray, end: np.ndarray, costs: np.ndarray, bar: float,
                eps: float, fastest: float, rate: float, max_turn_rate: float,
                tightest: float) -> np.ndarray:
    """ChooseParent's Near set in one call: of the starts (N, 5) with costs-to-come
    `costs`, those whose bound (cost + `progress_time` onto `end`) beats `bar` by eps
    and whose `connection_arc` onto end does too (cost + duration; the bar only falls,
    so no other can win), in the order of their bounds (stable), as rows (M, 6): the
    start's position, its bound and the arc."""
    bound = np.empty(starts.shape[0])
    for i in range(starts.shape[0]):
        bound[i] = costs[i] + progress_time(starts[i, 4], end[4], rate)
    order = np.nonzero(bound < bar - eps)[0]
    order = order[np.argsort(bound[order], kind="mergesort")]
    out = np.empty((order.size, 6))
    m = 0
    for i in order:
        s = starts[i]
        v, k, duration, tau_rate = connection_arc(
            s[0], s[1], s[2], s[3], s[4], end[0], end[1], end[4], fastest, rate,
            max_turn_rate, tightest)
        if duration < bar - costs[i] - eps:  # (False where no arc: NaN)
            out[m, 0], out[m, 1] = i, bound[i]
            out[m, 2], out[m, 3], out[m, 4], out[m, 5] = v, k, duration, tau_rate
            m += 1
    return out[:m]


@njit("float64[:, ::1](float64[:], float64[:, ::1], float64, float64[::1], float64,"
      " float64[:], float64, float64, float64, float64)", cache=True)
def child_arcs(start: np.ndarray, ends: np.ndarray, cost_from: float, costs: np.ndarray,
               eps: float, tolerance: np.ndarray, fastest: float, rate: float,
               max_turn_rate: float, tightest: float) -> np.ndarray:
    """Rewire's Near set in one call: of the ends (N, 5) with costs-to-come `costs`, those
    whose bound through start (cost_from + `progress_time`) beats their cost by eps and
    which an edge can rewire: `connection_arc` from start cheaper than the end's budget
    (cost - cost_from - eps), at a speed within tolerance[V] of the end's, its edge
    `reproduces` the end; in order, as rows (M, 5): the end's position and the arc."""
    out = np.empty((ends.shape[0], 5))
    m = 0
    for j in range(ends.shape[0]):
        e = ends[j]
        if cost_from + progress_time(start[4], e[4], rate) >= costs[j] - eps \
                or abs(e[3] - start[3]) > tolerance[3]:
            continue
        v, k, duration, tau_rate = connection_arc(
            start[0], start[1], start[2], start[3], start[4], e[0], e[1], e[4], fastest,
            rate, max_turn_rate, tightest)
        if duration < costs[j] - cost_from - eps \
                and reproduces(start, v, k, duration, e, tolerance):
            out[m, 0], out[m, 1], out[m, 2], out[m, 3], out[m, 4] = j, v, k, duration, tau_rate
            m += 1
    return out[:m]


@njit("float64[:, :](float64[:, :], float64, float64, float64, float64, float64, float64,"
      " float64, float64)", cache=True)
def completion_arcs(entries: np.ndarray, obj_x: float, obj_y: float, mount_x: float,
                    mount_y: float, engage_tau: float, duration: float, max_turn_rate: float,
                    tightest: float) -> np.ndarray:
    """Per entry (N, 5), the arc its whole task runs on (`completion_target`): the
    curvature k and the end's x, y and wrapped heading after v duration metres, as rows
    (N, 4). k is the root nearest straight, within the manipulation's turn limits
    (max_turn_rate / v and tightest, shrunk by 1e-9), of the yaw axis's along-track
    offset from the object lead + w along the arc (lead = v engage_tau duration, w half
    the engaged window), found on 33 curvatures from -limit to limit by linear
    interpolation; 0 where none crosses, or the entry stands still. (Compiled: every
    fresh node where the trigger holds asks for it, entry sampling for each candidate.)"""
    m = 33  # an odd count: straight is one of them
    out = np.empty((entries.shape[0], 4))
    ks = np.empty(m)
    f = np.empty(m)
    for n in range(entries.shape[0]):
        x, y, th, v = entries[n, 0], entries[n, 1], entries[n, 2], entries[n, 3]
        k = 0.0
        if v > 1e-9:
            k_max = max_curvature(v, max_turn_rate, tightest) * (1.0 - 1e-9)
            step = (k_max - (-k_max)) / (m - 1)
            s = v * (engage_tau * duration) + v * (1.0 - engage_tau) * duration / 2.0
            for i in range(m):
                ks[i] = i * step + (-k_max) if i < m - 1 else k_max
                px, py, pth = arc_step(x, y, th, ks[i], s)
                pth = compiled_wrap_angle(pth)
                ax, ay = compiled_to_world((px, py, pth), mount_x, mount_y)
                f[i] = compiled_to_local((ax, ay, pth), obj_x, obj_y)[0]
            best = math.inf
            for i in range(m - 1):
                if f[i] * f[i + 1] <= 0.0:
                    df = f[i + 1] - f[i]
                    root = ks[i] - f[i] * (ks[i + 1] - ks[i]) / (1.0 if df == 0.0 else df)
                    if abs(root) < best:
                        best, k = abs(root), root
        ex, ey, eth = arc_step(x, y, th, k, v * duration)
        out[n, 0], out[n, 1], out[n, 2] = k, ex, ey
        out[n, 3] = compiled_wrap_angle(eth)
    return out


@njit("float64[:, :](float64[:, :], float64, float64, float64, float64, float64, float64,"
      " float64, float64)", cache=True)
def completion_targets(entries: np.ndarray, obj_x: float, obj_y: float, mount_x: float,
                       mount_y: float, engage_tau: float, duration: float,
                       max_turn_rate: float, tightest: float) -> np.ndarray:
    """Per entry (N, 5), the state its whole task ends in (`completion_target`): the end
    of its `completion_arcs` arc at its own speed, tau 1. (Compiled with the arcs: entry
    placement asks of every batch of candidates.)"""
    arcs = completion_arcs(entries, obj_x, obj_y, mount_x, mount_y, engage_tau, duration,
                           max_turn_rate, tightest)
    out = entries.copy()
    for n in range(entries.shape[0]):
        out[n, 0], out[n, 1], out[n, 2], out[n, 4] = arcs[n, 1], arcs[n, 2], arcs[n, 3], 1.0
    return out
