"""Hand-made timed unicycle plans: lines and arcs with a trapezoidal speed profile.

Tests and benchmarks need walks whose geometry is known exactly (a 2 m line, a 90 degree
turn) without running the planner; these plans are unicycle-consistent (heading follows
the path tangent, v is the path speed) like the planner's own output.
"""

from __future__ import annotations

import math

import numpy as np

from planner.plan import Plan


def unicycle_plan(segments: list[tuple[str, float]], speed: float, accel: float,
                  turn_rate: float, start: tuple[float, float, float] = (0.0, 0.0, 0.0),
                  dt: float = 0.1, hold: float = 0.0) -> Plan:
    """A plan through `segments` from `start`, sampled every `dt` seconds.

    Segments: ("line", length_m), ("arc", signed_angle_rad with radius from speed and
    turn_rate, i.e. radius = speed / turn_rate) or ("turn", signed_angle_rad) on the spot.
    The path speed follows one trapezoid over the whole path (start and end at rest);
    a "turn" segment is executed at rest at `turn_rate`. `hold` seconds of standing still
    are appended at the end.
    """
    x, y, th = start
    pieces: list[tuple[str, float]] = []
    for kind, value in segments:
        if kind not in ("line", "arc", "turn"):
            raise ValueError(f"unknown segment kind {kind!r}")
        pieces.append((kind, float(value)))

    ts, xs, ys, ths, vs = [0.0], [x], [y], [th], [0.0]
    t = 0.0
    # split into moving runs (line/arc, share one trapezoid) and turns on the spot
    runs: list[list[tuple[str, float]]] = []
    for kind, value in pieces:
        if kind == "turn":
            runs.append([(kind, value)])
        elif runs and runs[-1][0][0] != "turn":
            runs[-1].append((kind, value))
        else:
            runs.append([(kind, value)])
    radius = speed / turn_rate if turn_rate > 0 else math.inf
    for run in runs:
        if run[0][0] == "turn":
            angle = run[0][1]
            n = max(1, int(math.ceil(abs(angle) / turn_rate / dt)))
            for k in range(1, n + 1):
                t += dt
                ts.append(t)
                xs.append(x)
                ys.append(y)
                ths.append(th + angle * k / n)
                vs.append(0.0)
            th += angle
            continue
        lengths = [v if k == "line" else abs(v) * radius for k, v in run]
        total = sum(lengths)
        s_samples = _trapezoid(total, speed, accel, dt)
        bounds = np.cumsum([0.0] + lengths)
        for s, v in s_samples[1:]:
            t += dt
            px, py, pth = _along(run, lengths, bounds, s, x, y, th, radius)
            ts.append(t)
            xs.append(px)
            ys.append(py)
            ths.append(pth)
            vs.append(v)
        x, y, th = xs[-1], ys[-1], ths[-1]
    if hold > 0:
        n = int(math.ceil(hold / dt))
        for _ in range(n):
            t += dt
            ts.append(t)
            xs.append(x)
            ys.append(y)
            ths.append(th)
            vs.append(0.0)
    n = len(ts)
    return Plan(np.array(ts), np.array(xs), np.array(ys), np.array(ths), np.array(vs),
                np.zeros(n), ["walk"] * n)


def _trapezoid(total: float, vmax: float, accel: float, dt: float) -> list[tuple[float, float]]:
    """(distance, speed) samples every dt of a rest-to-rest trapezoid covering `total`."""
    out = [(0.0, 0.0)]
    s, v = 0.0, 0.0
    while s < total - 1e-9:
        remaining = total - s
        v_new = min(vmax, v + accel * dt, math.sqrt(max(0.0, 2 * accel * remaining)))
        step = 0.5 * (v + v_new) * dt
        if step < 1e-6:
            step = min(remaining, 1e-3)
        s = min(total, s + step)
        v = v_new if s < total else 0.0
        out.append((s, v))
    return out


def _along(run, lengths, bounds, s, x, y, th, radius):
    """Pose at arc length s along a run of line/arc segments starting at (x, y, th)."""
    for (kind, value), length, b0 in zip(run, lengths, bounds[:-1], strict=True):
        ds = min(max(s - b0, 0.0), length)
        if kind == "line":
            px, py, pth = x + ds * math.cos(th), y + ds * math.sin(th), th
        else:
            sign = 1.0 if value >= 0 else -1.0
            dth = sign * ds / radius
            px = x + sign * radius * (math.sin(th + dth) - math.sin(th))
            py = y - sign * radius * (math.cos(th + dth) - math.cos(th))
            pth = th + dth
        if s <= b0 + length + 1e-12:
            return px, py, pth
        x, y, th = px, py, pth
    return x, y, th


def humanoid_walk_plan(speed: float = 0.15, accel: float = 0.3, turn_rate: float = 0.4) -> Plan:
    """A hand-made walk for scenarios/humanoid_walk.toml: left around the box, then right.

    Arcs of radius speed / turn_rate (0.375 m by default) keep the 0.35 m footprint at
    least 0.12 m from the box; the plan ends on the goal (2.2, 1.3) facing +x.
    """
    return unicycle_plan([("line", 0.3), ("arc", math.pi / 2), ("line", 0.55),
                          ("arc", -math.pi / 2), ("line", 1.15)], speed, accel, turn_rate)


def manipulation_walk_plan(length: float, x_tau: float, speed: float, manip_speed: float,
                           accel: float, duration: float, start: tuple[float, float] = (0.0, 0.0),
                           dt: float = 0.05, hold: float = 0.5) -> Plan:
    """A straight walk along +x with one manipulation: tau rises 0 -> 1 over `duration` s
    from the moment the pelvis passes `x_tau` (start-relative), like the planner's plans.

    The walk slows to `manip_speed` before x_tau and keeps it while tau rises (parallel
    mode); `manip_speed` = 0 stops at x_tau and stands while tau rises (sequential mode).
    Afterwards it speeds up again and stops at `length`, then stands for `hold` s.
    Primitives are "walking" and "manipulation", as in a planned plan.
    """
    if not 0.0 < x_tau < length:
        raise ValueError("x_tau must lie on the walk")
    x, v, t = 0.0, 0.0, 0.0
    t_ramp: float | None = None
    ts, xs, vs, taus, prims = [0.0], [0.0], [0.0], [0.0], ["walking"]
    while True:
        ramping = t_ramp is not None and t < t_ramp + duration
        if t_ramp is None:
            cap = math.sqrt(manip_speed ** 2 + 2 * accel * max(0.0, x_tau - x))
            want = min(speed, cap)
        elif ramping:
            want = manip_speed
        else:
            want = min(speed, math.sqrt(2 * accel * max(0.0, length - x)))
        v_new = min(want, v + accel * dt) if want >= v else max(want, v - accel * dt)
        x = min(length, x + 0.5 * (v + v_new) * dt)
        v = v_new
        t += dt
        if t_ramp is None and (x >= x_tau or (manip_speed == 0.0 and x >= x_tau - 1e-3
                                              and v < 1e-3)):
            t_ramp = t
        tau = 0.0 if t_ramp is None else min(1.0, (t - t_ramp) / duration)
        ts.append(t)
        xs.append(x)
        vs.append(v)
        taus.append(tau)
        prims.append("manipulation" if 0.0 < tau < 1.0 else "walking")
        if t_ramp is not None and tau >= 1.0 and x >= length - 1e-6 and v < 1e-6:
            break
        if t > 600.0:
            raise ValueError("the walk does not end: check speed and accel")
    for _ in range(int(math.ceil(hold / dt))):
        t += dt
        ts.append(t)
        xs.append(x)
        vs.append(0.0)
        taus.append(1.0)
        prims.append("walking")
    n = len(ts)
    return Plan(np.array(ts), start[0] + np.array(xs), np.full(n, start[1]), np.zeros(n),
                np.array(vs), np.array(taus), prims)
