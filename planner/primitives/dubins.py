"""Shortest forward paths of bounded curvature between planar poses (Dubins curves).

A path is three segments, each a left arc (L), straight line (S) or right arc (R) of
radius R. Every candidate word is verified by integrating it to its end pose, so a
path returned here always lands exactly on the requested pose.

The word solvers and the landing check are compiled (numba, cached on disk): steering
runs them for every ChooseParent and Rewire candidate. `word_lengths` is the one
definition; the path objects are built from its rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from planner.compiled_planar import compiled_wrap_angle

TWO_PI = 2.0 * np.pi
WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_CURVATURE_SIGN = {"L": 1.0, "S": 0.0, "R": -1.0}
_SIGNS = np.array([[_CURVATURE_SIGN[c] for c in word] for word in WORDS])
_WORD_INDEX = {word: i for i, word in enumerate(WORDS)}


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
        return poses_along(np.array(self.start), np.array(self.curvatures()),
                           np.array(self.lengths), s)

    def end(self) -> tuple[float, float, float]:
        """The end pose, in scalar arithmetic (it is checked for every candidate word)."""
        return path_end(*self.start, self.radius, _WORD_INDEX[self.word], *self.lengths)

    def polyline(self, max_sagitta: float) -> tuple[np.ndarray, float]:
        """Chord vertices (M, 2) along the path and the largest sagitta of their arcs."""
        pts, sagitta = polyline_of(self.start[0], self.start[1], self.start[2], self.radius,
                                   WORDS.index(self.word), np.array(self.lengths), max_sagitta)
        return pts, float(sagitta)


@njit(cache=True)
def mod2pi(a: float) -> float:
    """a % TWO_PI, skipping the division where a is within a turn of [0, TWO_PI)."""
    if 0.0 <= a < TWO_PI:
        return a + 0.0  # (-0.0 % TWO_PI is +0.0)
    if -TWO_PI < a < 0.0:
        return a + TWO_PI
    return a % TWO_PI


@njit(cache=True)
def _advance(x: float, y: float, th: float, sin_th: float, cos_th: float, k: float,
             ds: float) -> tuple[float, float, float, float, float]:
    """The pose after arc length ds at curvature k (0: straight), in closed form, from a
    pose whose heading's sine and cosine are known; with the new heading's sine and
    cosine, which the next segment steps from (a path's segments pay one each)."""
    if k == 0.0:
        return x + ds * cos_th, y + ds * sin_th, th, sin_th, cos_th
    th1 = th + k * ds
    sin1, cos1 = math.sin(th1), math.cos(th1)
    return x + (sin1 - sin_th) / k, y - (cos1 - cos_th) / k, th1, sin1, cos1


@njit(cache=True)
def _step_from(x: float, y: float, th: float, sin_th: float, cos_th: float, k: float,
               ds: float) -> tuple[float, float, float]:
    """`_advance`'s pose."""
    x, y, th, _, _ = _advance(x, y, th, sin_th, cos_th, k, ds)
    return x, y, th


@njit("UniTuple(float64, 3)(float64, float64, float64, float64, int64, float64, float64,"
      " float64)", cache=True)
def path_end(x: float, y: float, th: float, radius: float, word: int, l0: float, l1: float,
             l2: float) -> tuple[float, float, float]:
    """The end pose of the path of WORDS[word] with segments l0, l1, l2 (metres)."""
    sin_th, cos_th = math.sin(th), math.cos(th)
    x, y, th, sin_th, cos_th = _advance(x, y, th, sin_th, cos_th, _SIGNS[word, 0] / radius, l0)
    x, y, th, sin_th, cos_th = _advance(x, y, th, sin_th, cos_th, _SIGNS[word, 1] / radius, l1)
    return _step_from(x, y, th, sin_th, cos_th, _SIGNS[word, 2] / radius, l2)


@njit(cache=True)
def _segment_starts_into(x: float, y: float, th: float, curvatures: np.ndarray,
                         lengths: np.ndarray, frames: np.ndarray) -> None:
    """Each segment's start pose and the sine and cosine of its heading, (n, 5) rows of
    frames: what every pose along the path steps from."""
    sin_th, cos_th = math.sin(th), math.cos(th)
    for k in range(lengths.size):
        frames[k, 0], frames[k, 1], frames[k, 2] = x, y, th
        frames[k, 3], frames[k, 4] = sin_th, cos_th
        x, y, th, sin_th, cos_th = _advance(x, y, th, sin_th, cos_th, curvatures[k],
                                            lengths[k])


@njit(cache=True)
def _pose_on(frames: np.ndarray, curvatures: np.ndarray, lengths: np.ndarray,
             s: float) -> tuple[float, float, float]:
    """The pose at arc length s in [0, total], from `_segment_starts_into`'s frames."""
    left = s
    n = lengths.size
    for k in range(n - 1):
        if left < lengths[k]:
            return _step_from(frames[k, 0], frames[k, 1], frames[k, 2], frames[k, 3],
                              frames[k, 4], curvatures[k], min(left, lengths[k]))
        left -= lengths[k]
    return _step_from(frames[n - 1, 0], frames[n - 1, 1], frames[n - 1, 2], frames[n - 1, 3],
                      frames[n - 1, 4], curvatures[n - 1], left)


@njit("float64[:, :](float64[:], float64[:], float64[:], float64[:])", cache=True)
def poses_along(start: np.ndarray, curvatures: np.ndarray, lengths: np.ndarray,
                s: np.ndarray) -> np.ndarray:
    """Poses (N, 3) at arc lengths s (N,) in [0, total] along consecutive segments of
    the given curvatures and lengths from `start`."""
    out = np.empty((s.size, 3))
    if lengths.size == 0:
        out[:] = start[:3]
        return out
    frames = np.empty((lengths.size, 5))
    _segment_starts_into(start[0], start[1], start[2], curvatures, lengths, frames)
    for i in range(s.size):
        out[i, 0], out[i, 1], out[i, 2] = _pose_on(frames, curvatures, lengths, s[i])
    return out


@njit(cache=True)
def _chord_pieces(length: float, curvature: float, step: float) -> int:
    """How many chords a segment is cut into: none if empty, one if straight."""
    return 0 if not length > 0 else int(math.ceil(length / step)) if curvature != 0.0 else 1


@njit(cache=True)
def polyline_frames(x: float, y: float, theta: float, radius: float, word: int,
                    lengths: np.ndarray, max_sagitta: float, frames: np.ndarray
                    ) -> tuple[int, float]:
    """What `polyline_of`'s vertices are computed from, without computing any: the
    path's frames (6, 5) (`_segment_starts_into`'s rows, then the curvatures, each
    segment's chord count and its start's arc length), the number of vertices M and
    the sagitta. Vertex i is `vertex_at(frames, lengths, chord_mark(frames, lengths, i))`,
    in any order: a sweep that stops after a few pays for those few alone."""
    step = 2.0 * radius * math.acos(max(1.0 - max_sagitta / radius, -1.0))
    curvatures = frames[3, :3]
    for k in range(3):
        curvatures[k] = _SIGNS[word, k] / radius
    _segment_starts_into(x, y, theta, curvatures, lengths, frames[:3])
    m, s0 = 1, 0.0
    for k in range(3):
        frames[4, k] = _chord_pieces(lengths[k], curvatures[k], step)
        frames[5, k] = s0
        m += int(frames[4, k])
        s0 += lengths[k]
    longest_arc = 0.0
    for k in range(3):
        if _SIGNS[word, k] != 0.0:
            longest_arc = max(longest_arc, lengths[k])
    chord_angle = min(step, longest_arc) / radius
    return m, radius * (1.0 - math.cos(chord_angle / 2.0))


@njit(cache=True)
def chord_mark(frames: np.ndarray, lengths: np.ndarray, i: int) -> float:
    """The arc length of vertex i in [0, M) of the path that `polyline_frames` described:
    the start, then each arc cut into equal chords no longer than its step of arc, each
    straight segment's end."""
    if i == 0:
        return 0.0
    left = i - 1
    k = 0
    while k < 2 and left >= frames[4, k]:
        left -= int(frames[4, k])
        k += 1
    return frames[5, k] + lengths[k] * (left + 1) / int(frames[4, k])


@njit(cache=True)
def vertex_at(frames: np.ndarray, lengths: np.ndarray, s: float) -> tuple[float, float]:
    """The (x, y) at arc length s of the path that `polyline_frames` described."""
    x, y, _ = _pose_on(frames[:3], frames[3, :3], lengths, s)
    return x, y


@njit("Tuple((float64[:, :], float64))(float64, float64, float64, float64, int64, float64[:],"
      " float64)", cache=True)
def polyline_of(x: float, y: float, theta: float, radius: float, word: int,
                lengths: np.ndarray, max_sagitta: float) -> tuple[np.ndarray, float]:
    """`DubinsPath.polyline` of the path of WORDS[word] from (x, y, theta): chord
    vertices (M, 2), each arc's chords spanning no more than leaves `max_sagitta`
    between chord and arc, and the largest sagitta they leave."""
    frames = np.empty((6, 5))
    m, sagitta = polyline_frames(x, y, theta, radius, word, lengths, max_sagitta, frames)
    pts = np.empty((m, 2))
    for i in range(m):
        pts[i, 0], pts[i, 1] = vertex_at(frames, lengths, chord_mark(frames, lengths, i))
    return pts, sagitta


@njit("void(float64[:], float64)", cache=True)
def cut_lengths(lengths: np.ndarray, total: float) -> None:
    """Segment lengths cut in place to the first `total` metres of the path."""
    left = total
    for k in range(lengths.size):
        take = min(lengths[k], max(left, 0.0))
        left -= take
        lengths[k] = take


NO_WORD = (math.nan, math.nan, math.nan)


@njit(cache=True)
def _lsl(a: float, b: float, d: float, sa: float, sb: float, ca: float, cb: float,
         c_ab: float) -> tuple[float, float, float]:
    p2 = 2 + d * d - 2 * c_ab + 2 * d * (sa - sb)
    if p2 < 0:
        return NO_WORD
    tmp = math.atan2(cb - ca, d + sa - sb)
    return mod2pi(-a + tmp), math.sqrt(p2), mod2pi(b - tmp)


@njit(cache=True)
def _rsr(a: float, b: float, d: float, sa: float, sb: float, ca: float, cb: float,
         c_ab: float) -> tuple[float, float, float]:
    p2 = 2 + d * d - 2 * c_ab + 2 * d * (sb - sa)
    if p2 < 0:
        return NO_WORD
    tmp = math.atan2(ca - cb, d - sa + sb)
    return mod2pi(a - tmp), math.sqrt(p2), mod2pi(-b + tmp)


@njit(cache=True)
def _lsr(a: float, b: float, d: float, sa: float, sb: float, ca: float, cb: float,
         c_ab: float) -> tuple[float, float, float]:
    p2 = -2 + d * d + 2 * c_ab + 2 * d * (sa + sb)
    if p2 < 0:
        return NO_WORD
    p = math.sqrt(p2)
    tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
    return mod2pi(-a + tmp), p, mod2pi(-mod2pi(b) + tmp)


@njit(cache=True)
def _rsl(a: float, b: float, d: float, sa: float, sb: float, ca: float, cb: float,
         c_ab: float) -> tuple[float, float, float]:
    p2 = -2 + d * d + 2 * c_ab - 2 * d * (sa + sb)
    if p2 < 0:
        return NO_WORD
    p = math.sqrt(p2)
    tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
    return mod2pi(a - tmp), p, mod2pi(b - tmp)


@njit(cache=True)
def _rlr(a: float, b: float, d: float, sa: float, sb: float, ca: float, cb: float,
         c_ab: float) -> tuple[float, float, float]:
    tmp = (6.0 - d * d + 2 * c_ab + 2 * d * (sa - sb)) / 8.0
    if abs(tmp) > 1:
        return NO_WORD
    p = mod2pi(TWO_PI - math.acos(tmp))
    t = mod2pi(a - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
    return t, p, mod2pi(a - b - t + p)


@njit(cache=True)
def _lrl(a: float, b: float, d: float, sa: float, sb: float, ca: float, cb: float,
         c_ab: float) -> tuple[float, float, float]:
    tmp = (6.0 - d * d + 2 * c_ab + 2 * d * (sb - sa)) / 8.0
    if abs(tmp) > 1:
        return NO_WORD
    p = mod2pi(TWO_PI - math.acos(tmp))
    t = mod2pi(-a - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
    return t, p, mod2pi(mod2pi(b) - a - t + p)



@njit("void(float64, float64, float64, float64, float64, float64, float64, float64[:, :])",
      cache=True)
def word_solutions_into(x0: float, y0: float, th0: float, x1: float, y1: float, th1: float,
                        radius: float, out: np.ndarray) -> None:
    """Each word's segment lengths for a unit radius (6, 3) into `out`, NaN rows for
    words with no solution, before the landing check (`word_lands`) and the scaling
    to metres that `word_lengths` applies."""
    dx, dy = (x1 - x0) / radius, (y1 - y0) / radius
    d = math.hypot(dx, dy)
    phi = math.atan2(dy, dx) if d > 1e-12 else 0.0
    a, b = mod2pi(th0 - phi), mod2pi(th1 - phi)
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    c_ab = math.cos(a - b)
    for w in range(6):
        if w == 0:
            t, p, q = _lsl(a, b, d, sa, sb, ca, cb, c_ab)
        elif w == 1:
            t, p, q = _rsr(a, b, d, sa, sb, ca, cb, c_ab)
        elif w == 2:
            t, p, q = _lsr(a, b, d, sa, sb, ca, cb, c_ab)
        elif w == 3:
            t, p, q = _rsl(a, b, d, sa, sb, ca, cb, c_ab)
        elif w == 4:
            t, p, q = _rlr(a, b, d, sa, sb, ca, cb, c_ab)
        else:
            t, p, q = _lrl(a, b, d, sa, sb, ca, cb, c_ab)
        out[w, 0], out[w, 1], out[w, 2] = t, p, q


@njit("boolean(float64, float64, float64, float64, float64, float64, float64, int64,"
      " float64[:])", cache=True)
def word_lands(x0: float, y0: float, th0: float, x1: float, y1: float, th1: float,
               radius: float, word: int, lengths: np.ndarray) -> bool:
    """Whether the word's solution (segment lengths for a unit radius), integrated at
    `radius`, lands on the goal."""
    x, y, th = path_end(x0, y0, th0, radius, word, radius * lengths[0], radius * lengths[1],
                        radius * lengths[2])
    err = math.hypot(x - x1, y - y1) + abs(compiled_wrap_angle(th - th1)) * radius
    return err < 1e-6 * max(1.0, radius)


@njit("void(float64, float64, float64, float64, float64, float64, float64, float64[:, :])",
      cache=True)
def word_lengths_into(x0: float, y0: float, th0: float, x1: float, y1: float, th1: float,
                      radius: float, out: np.ndarray) -> None:
    """`word_lengths` into a caller-owned (6, 3) array, for kernels that solve many."""
    word_solutions_into(x0, y0, th0, x1, y1, th1, radius, out)
    for w in range(6):
        if math.isnan(out[w, 0]) or not word_lands(x0, y0, th0, x1, y1, th1, radius, w,
                                                   out[w]):
            out[w] = np.nan
        else:
            out[w, 0], out[w, 1], out[w, 2] = radius * out[w, 0], radius * out[w, 1], \
                radius * out[w, 2]


@njit("float64[:, :](float64, float64, float64, float64, float64, float64, float64)",
      cache=True)
def word_lengths(x0: float, y0: float, th0: float, x1: float, y1: float, th1: float,
                 radius: float) -> np.ndarray:
    """(6, 3) segment lengths in metres of each word of WORDS from (x0, y0, th0) to
    (x1, y1, th1); NaN rows for words that have no solution or, integrated, miss."""
    out = np.empty((6, 3))
    word_lengths_into(x0, y0, th0, x1, y1, th1, radius, out)
    return out


def shortest_path(start: np.ndarray, goal: np.ndarray, radius: float) -> DubinsPath | None:
    """The shortest Dubins path from pose `start` to pose `goal` (x, y, theta)."""
    paths = all_paths(start, goal, radius)
    return min(paths, key=lambda p: p.length) if paths else None


def all_paths(start: np.ndarray, goal: np.ndarray, radius: float) -> list[DubinsPath]:
    """Every word's path that lands exactly on `goal`, in the order of WORDS."""
    rows = word_lengths(float(start[0]), float(start[1]), float(start[2]), float(goal[0]),
                        float(goal[1]), float(goal[2]), radius)
    return paths_from_rows(start, radius, rows)


def paths_from_rows(start: np.ndarray, radius: float, rows: np.ndarray) -> list[DubinsPath]:
    """DubinsPath objects for the landing rows of `word_lengths`."""
    origin = (float(start[0]), float(start[1]), float(start[2]))
    return [DubinsPath(origin, radius, word, (float(r[0]), float(r[1]), float(r[2])))
            for word, r in zip(WORDS, rows, strict=True) if not math.isnan(r[0])]
