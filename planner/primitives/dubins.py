"""Shortest forward paths of bounded curvature between planar poses (Dubins curves).

A path is three segments, each a left arc (L), straight line (S) or right arc (R) of
radius R. Every candidate word is verified by integrating it to its end pose, so a
path returned here always lands exactly on the requested pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.planar import wrap_angle

TWO_PI = 2.0 * np.pi
WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_CURVATURE_SIGN = {"L": 1.0, "S": 0.0, "R": -1.0}


def mod2pi(a: float) -> float:
    return a % TWO_PI


@dataclass(frozen=True)
class DubinsPath:
    start: tuple[float, float, float]
    radius: float
    word: str
    lengths: tuple[float, float, float]  # metres per segment

    @property
    def length(self) -> float:
        return float(sum(self.lengths))

    def curvatures(self) -> tuple[float, float, float]:
        return tuple(_CURVATURE_SIGN[c] / self.radius for c in self.word)

    def pose_at(self, s: np.ndarray) -> np.ndarray:
        """Poses (N, 3) at arc lengths s (N,), in closed form per segment."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        starts, k = self._segment_starts()
        bounds = np.cumsum(self.lengths)
        seg = np.minimum(np.searchsorted(bounds, s, side="right"), 2)
        ds = s - np.concatenate([[0.0], bounds[:2]])[seg]
        x0, y0, th0 = starts[seg, 0], starts[seg, 1], starts[seg, 2]
        kk = k[seg]
        th = th0 + kk * ds
        straight = kk == 0.0
        safe = np.where(straight, 1.0, kk)
        out = np.empty((s.size, 3))
        sin_d, cos_d = np.sin(th) - np.sin(th0), np.cos(th) - np.cos(th0)
        out[:, 0] = np.where(straight, x0 + ds * np.cos(th0), x0 + sin_d / safe)
        out[:, 1] = np.where(straight, y0 + ds * np.sin(th0), y0 - cos_d / safe)
        out[:, 2] = th
        return out

    def _segment_starts(self) -> tuple[np.ndarray, np.ndarray]:
        poses = [self.start]
        x, y, th = self.start
        for c, seg_len in zip(self.word[:2], self.lengths[:2], strict=True):
            x, y, th = _step(x, y, th, _CURVATURE_SIGN[c] / self.radius, seg_len)
            poses.append((x, y, th))
        return np.array(poses), np.array(self.curvatures())

    def end(self) -> tuple[float, float, float]:
        """The end pose, in scalar arithmetic (it is checked for every candidate word)."""
        x, y, th = self.start
        for c, seg_len in zip(self.word, self.lengths, strict=True):
            x, y, th = _step(x, y, th, _CURVATURE_SIGN[c] / self.radius, seg_len)
        return x, y, th

    def polyline(self, max_sagitta: float) -> tuple[np.ndarray, float]:
        """Chord vertices (M, 2) along the path and the largest sagitta of their arcs."""
        step = 2.0 * self.radius * np.arccos(max(1.0 - max_sagitta / self.radius, -1.0))
        marks = [0.0]
        s0 = 0.0
        for c, seg_len in zip(self.word, self.lengths, strict=True):
            if c != "S" and seg_len > 0:
                n = int(np.ceil(seg_len / step))
                marks.extend(s0 + seg_len * np.arange(1, n + 1) / n)
            elif seg_len > 0:
                marks.append(s0 + seg_len)
            s0 += seg_len
        pts = self.pose_at(np.array(marks))[:, :2]
        chord_angle = min(step, max((lg for c, lg in zip(self.word, self.lengths, strict=True)
                                     if c != "S"), default=0.0)) / self.radius
        sagitta = self.radius * (1.0 - np.cos(chord_angle / 2.0))
        return pts, float(sagitta)


def _step(x: float, y: float, th: float, k: float, ds: float) -> tuple[float, float, float]:
    if k == 0.0:
        return x + ds * math.cos(th), y + ds * math.sin(th), th
    th1 = th + k * ds
    return x + (math.sin(th1) - math.sin(th)) / k, y - (math.cos(th1) - math.cos(th)) / k, th1


def shortest_path(start: np.ndarray, goal: np.ndarray, radius: float) -> DubinsPath | None:
    """The shortest Dubins path from pose `start` to pose `goal` (x, y, theta); candidate
    words are verified shortest first, so usually one integration suffices."""
    for path in sorted(_candidates(start, goal, radius), key=lambda p: p.length):
        if _lands(path, goal):
            return path
    return None


def all_paths(start: np.ndarray, goal: np.ndarray, radius: float) -> list[DubinsPath]:
    """Every word's path that lands exactly on `goal`."""
    return [p for p in _candidates(start, goal, radius) if _lands(p, goal)]


def _lands(path: DubinsPath, goal: np.ndarray) -> bool:
    ex, ey, eth = path.end()
    err = math.hypot(ex - goal[0], ey - goal[1]) + abs(wrap_angle(eth - goal[2])) * path.radius
    return err < 1e-6 * max(1.0, path.radius)


def _candidates(start: np.ndarray, goal: np.ndarray, radius: float) -> list[DubinsPath]:
    x0, y0, th0 = (float(v) for v in start[:3])
    x1, y1, th1 = (float(v) for v in goal[:3])
    dx, dy = (x1 - x0) / radius, (y1 - y0) / radius
    d = math.hypot(dx, dy)
    phi = math.atan2(dy, dx) if d > 1e-12 else 0.0
    a, b = mod2pi(th0 - phi), mod2pi(th1 - phi)
    out = []
    for word in WORDS:
        tpq = _WORD_SOLVERS[word](a, b, d)
        if tpq is None:
            continue
        out.append(DubinsPath((x0, y0, th0), radius, word, tuple(radius * v for v in tpq)))
    return out


def _lsl(a: float, b: float, d: float):
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    p2 = 2 + d * d - 2 * math.cos(a - b) + 2 * d * (sa - sb)
    if p2 < 0:
        return None
    tmp = math.atan2(cb - ca, d + sa - sb)
    return mod2pi(-a + tmp), math.sqrt(p2), mod2pi(b - tmp)


def _rsr(a: float, b: float, d: float):
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    p2 = 2 + d * d - 2 * math.cos(a - b) + 2 * d * (sb - sa)
    if p2 < 0:
        return None
    tmp = math.atan2(ca - cb, d - sa + sb)
    return mod2pi(a - tmp), math.sqrt(p2), mod2pi(-b + tmp)


def _lsr(a: float, b: float, d: float):
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    p2 = -2 + d * d + 2 * math.cos(a - b) + 2 * d * (sa + sb)
    if p2 < 0:
        return None
    p = math.sqrt(p2)
    tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
    return mod2pi(-a + tmp), p, mod2pi(-mod2pi(b) + tmp)


def _rsl(a: float, b: float, d: float):
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    p2 = -2 + d * d + 2 * math.cos(a - b) - 2 * d * (sa + sb)
    if p2 < 0:
        return None
    p = math.sqrt(p2)
    tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
    return mod2pi(a - tmp), p, mod2pi(b - tmp)


def _rlr(a: float, b: float, d: float):
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    tmp = (6.0 - d * d + 2 * math.cos(a - b) + 2 * d * (sa - sb)) / 8.0
    if abs(tmp) > 1:
        return None
    p = mod2pi(TWO_PI - math.acos(tmp))
    t = mod2pi(a - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
    return t, p, mod2pi(a - b - t + p)


def _lrl(a: float, b: float, d: float):
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    tmp = (6.0 - d * d + 2 * math.cos(a - b) + 2 * d * (sb - sa)) / 8.0
    if abs(tmp) > 1:
        return None
    p = mod2pi(TWO_PI - math.acos(tmp))
    t = mod2pi(-a - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
    return t, p, mod2pi(mod2pi(b) - a - t + p)


_WORD_SOLVERS = {"LSL": _lsl, "RSR": _rsr, "LSR": _lsr, "RSL": _rsl, "RLR": _rlr, "LRL": _lrl}
