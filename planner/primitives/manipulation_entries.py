"""Where a manipulation can begin: entry states placed so that the whole task, run on
from them, succeeds by construction.

Biasing locomotion toward such entries is how the tree finds the manipulation at all
(see BiasSampler); the placement is its own concept beside the primitive's trigger,
steering and checks, which it uses through the primitive it serves.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from planner.collision import point_clear, point_in_bounds, polyline_free
from planner.compiled_planar import compiled_wrap_angle
from planner.primitives.arc import arc_chords, arc_samples, arc_step
from planner.primitives.manipulation_connections import completion_targets, connection_arcs
from planner.primitives.manipulation_trigger import trigger_holds
from planner.state import THETA, V, X, Y

if TYPE_CHECKING:
    from planner.primitives.manipulation import Manipulation

#: shares of a moving candidate's task run at which its arc must be free (a stop: none;
#: 0, the entry itself, is checked first anyway)
RUN_SHARES = np.linspace(0.0, 1.0, 7)[1:]
NO_RUN = np.zeros(0)
#: the draws `place` makes none of (an empty array)
NO_DRAWS = np.zeros(0)
#: how many candidates `first_completing` and `place` judge at a time before the rest
CHUNKS = (1, 2, 4)
#: how many candidates `place` draws at a time before the rest: one of the first few
#: most often completes, and drawing all of them at once cost more than the placement
DRAW_BLOCKS = (16, 64)


class EntryPlacement:
    """Entry samples of one `Manipulation` primitive."""

    def __init__(self, primitive: Manipulation, toward: tuple[float, float] | None,
                 stop_share: float):
        self.primitive = primitive
        #: where the robot heads after the manipulation (the goal), for entry samples
        self.toward = toward
        #: share of entry samples standing still (the rest split between the fastest
        #: trim speed and any speed below it)
        self.stop_share = stop_share
        #: RUN_SHARES nearest the engaged window's middle first, where the run passes the
        #: object and most runs that collide hit its support (the verdict is the same in
        #: any order; there, a point or two tell most of them)
        middle = (1.0 + primitive.task.engage_tau) / 2.0
        self._run_shares = RUN_SHARES[np.argsort(np.abs(RUN_SHARES - middle), kind="stable")]

    def sample(self, rng: np.random.Generator, tries: int = 400) -> np.ndarray:
        """A free base state where the trigger holds and from which the manipulation can
        succeed by construction: biasing locomotion toward these is how the tree finds
        the manipulation at all. The search reaches it exactly (see BiasSampler).

        A stop is placed with the arm's yaw axis anywhere on the reach disc. A moving
        entry works back from the grasp: the yaw axis passes the object at its closest
        halfway through the engaged window (tau from engage_tau to 1 at the full rate),
        so running on at the trim speed, straight or on a gentle arc, has the object
        within reach wherever the hand needs it. Candidates are drawn until that run is
        free and within the arm's reach."""
        m = self.primitive
        task = m.task
        stop = self.stop_share
        # the engaged window is a run of v (1 - engage_tau) duration metres past the
        # object: no faster than a straight one leaves a band of closest approaches (a tenth
        # of the reach) to draw from
        r_min = task.reach * math.sqrt(0.3)
        r_band = r_min + 0.1 * task.reach
        window = (1.0 - task.engage_tau) * task.duration
        fastest = min(m._speed_cap(), 2.0 * math.sqrt(task.reach ** 2 - r_band ** 2) / window)
        u = rng.random()  # stopped, at the fastest trim speed, or in between, drawn once
        v = fastest * (0.0 if u < stop else 1.0 if u < (1 + stop) / 2
                       else rng.random())  # (so rejections cannot skew the mix)
        # where no straight pass at this speed fits, try half of it, then a stop
        for speed in (v, v / 2.0, 0.0) if v > 0.0 else (0.0,):
            z, completes = self.place(rng, speed, r_min, tries)
            if completes:
                break
        return z

    def place(self, rng: np.random.Generator, v: float, r_min: float, tries: int
              ) -> tuple[np.ndarray, bool]:
        """An entry at speed v and whether its completion (`completion_target`) is free
        and in reach (else the last of `tries` candidates). A moving candidate runs a
        constant-curvature arc (a third straight, the rest bending either way up to the
        manipulation's limit), tangent to the reach circle in the engaged window's
        middle. The candidates' numbers are drawn a block at a time (`DRAW_BLOCKS`,
        then the rest; `_pass_draws`); within a block the trigger and points along
        each arc are tested in order only as far as the survivors asked for (`CHUNKS`:
        the first passing one is most often the first, else among the next few), the
        full check on them until one passes."""
        gx, gy = (math.nan, math.nan) if self.toward is None else \
            (self.toward[0] - self.primitive._obj[0], self.toward[1] - self.primitive._obj[1])
        k_max = self.primitive._max_curvature(v) if v > 0.0 else 0.0
        constants = self._placement_constants(v)
        survivors, last = np.zeros((tries, 5)), np.zeros(5)
        for size in draw_blocks(tries):
            draws = self._pass_draws(rng, v, size)
            start = 0
            for count in CHUNKS + (size,):
                found, start = surviving_candidates(survivors, last, start, count, v, r_min,
                                                    *draws, gx, gy, k_max, *constants)
                z = survivors[:found]
                passing = self._first_completing(z)
                if passing is not None:
                    return z[passing], True
                if start == size:
                    break
        return last, False

    def _pass_draws(self, rng: np.random.Generator, v: float, n: int) -> tuple:
        """`place`'s numbers for n candidates, (n,) arrays, in one uniform [0, 1) call,
        a row each: the yaw axis's angle from the object, the tangent's side (below
        half or not, `entry_pass`), whether to turn toward where the robot goes next (none
        without `toward`), a moving one's straight-or-bent and curvature draws, and the
        radius's; a stop's heading step (normal(0, 0.3)) after them. (numpy's integers
        costs 15 us a call, whatever the count, and `place` most often needs one of the
        first few candidates.)"""
        flips = int(self.toward is not None)
        moving = 2 if v > 0.0 else 0
        u = rng.random((3 + flips + moving) * n).reshape(3 + flips + moving, n)
        flip = u[2] if flips else NO_DRAWS
        if not moving:
            return u[0], u[1], flip, 0.0 + 0.3 * rng.standard_normal(n), NO_DRAWS, u[-1]
        return u[0], u[1], flip, u[2 + flips], u[3 + flips], u[-1]

    def candidates(self, v: float, r_min: float, a: np.ndarray, heading: np.ndarray,
                   k: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Candidates (N, 5) at speed v from their draws (yaw axis at angle a from the
        object, heading, curvature, u for the radius), and which of them survive the
        trigger and the free points along their arc (`entry_candidates`)."""
        return entry_candidates(v, r_min, a, heading, k, u, *self._placement_constants(v))

    def _placement_constants(self, v: float) -> tuple:
        """The constants a candidate at speed v is placed and tested with, as
        `place_candidate` takes them after its draws."""
        m = self.primitive
        task = m.task
        along = v * task.duration * self._run_shares if v > 0.0 else NO_RUN
        return (self.half_window(v), task.lead(v), along, task.reach, *m.trigger_constants,
                *m.space.world.arrays())

    def half_window(self, v: float) -> float:
        """How far the run at speed v goes from the engaged window's middle to its ends."""
        task = self.primitive.task
        return v * (1.0 - task.engage_tau) * task.duration / 2.0

    def widest_pass(self, v: float, k: np.ndarray) -> tuple[float, np.ndarray]:
        """`half_window` w, and the farthest the yaw axis may pass the object in the
        window's middle on arcs of curvature k (`pass_radius`)."""
        w = self.half_window(v)
        return w, pass_radii(self.primitive.task.reach, w, k)

    def first_completing(self, entries: np.ndarray) -> int | None:
        """The first of `entries` (M, 5), where the trigger holds, whose whole task straight
        on (`completion_target`, connected exactly) is free and within the arm's reach,
        or None (the balance, the dearest check, is left to the search). Judged a chunk
        at a time (`CHUNKS`, then the rest): the reach, checked on a whole chunk at
        once, costs per sample of each completion, and the first entry mostly passes."""
        start = 0
        for count in CHUNKS + (entries.shape[0],):
            passing = self._first_completing(entries[start:start + count])
            if passing is not None:
                return start + passing
            start += count
            if start >= entries.shape[0]:
                return None
        return None

    def _first_completing(self, entries: np.ndarray) -> int | None:
        """`first_completing` of one chunk: the reach checked on all of its entries at
        once, the swept path then in order."""
        if not entries.shape[0]:
            return None
        m = self.primitive
        arcs, samples, edge = completion_runs(np.ascontiguousarray(entries, dtype=float),
                                              *m.completion_constants, *m._arc_constants,
                                              m.check_step)
        if not samples.shape[0]:
            return None
        reaches = m._arm_reaches_each(samples, edge, entries.shape[0])
        j = first_free_arc(entries, arcs, reaches, m.max_sagitta, *m.space.world.arrays())
        return None if j < 0 else j


def draw_blocks(tries: int) -> list[int]:
    """The sizes of `place`'s blocks of `tries` candidates: DRAW_BLOCKS, then the rest."""
    sizes, left = [], tries
    for size in DRAW_BLOCKS + (tries,):
        if left <= 0:
            break
        sizes.append(min(size, left))
        left -= sizes[-1]
    return sizes


@njit("float64(float64, float64, float64)", cache=True)
def pass_radius(reach: float, w: float, k: float) -> float:
    """The farthest the arm's yaw axis may pass the object in the engaged window's middle
    on an arc of curvature k, w from the window's ends: there the axis is about
    sqrt((r + |k| w^2 / 2)^2 + w^2) from the object, which must stay within reach."""
    return math.sqrt(max(reach ** 2 - w * w, 0.0)) - abs(k) * w * w / 2.0


@njit("float64[:](float64, float64, float64[:])", cache=True)
def pass_radii(reach: float, w: float, k: np.ndarray) -> np.ndarray:
    """`pass_radius` on arcs of each curvature k (N,)."""
    out = np.empty(k.size)
    for i in range(k.size):
        out[i] = pass_radius(reach, w, k[i])
    return out


@njit("UniTuple(float64, 3)(float64, float64, float64, float64, float64, float64, float64,"
      " float64)", cache=True)
def entry_pass(a_draw: float, side: float, flip: float, bend: float, k_draw: float,
               gx: float, gy: float, k_max: float) -> tuple[float, float, float]:
    """One of `EntryPlacement.place`'s passes from its draws (`_pass_draws`): the yaw
    axis's angle a from the object, the heading (the tangent there on the drawn side;
    mostly the one that carries on toward (gx, gy) from the object, where `flip` was
    drawn, NaN: not) and the curvature (a stop, k_max 0: the heading moved by its
    `bend` step, straight; else straight where `bend` < 1/3, otherwise at most k_max
    either way). Each number is made as numpy's uniform makes it from its [0, 1)
    draw, low + (high - low) draw."""
    a = -math.pi + (math.pi - -math.pi) * a_draw
    heading = a + math.pi + (-0.5 if side < 0.5 else 0.5) * math.pi  # tangent there
    if flip < 0.8 and math.cos(heading) * gx + math.sin(heading) * gy < 0:
        heading = heading + math.pi
    k = 0.0
    if k_max == 0.0:
        heading = heading + bend
    elif bend >= 1 / 3:
        k = -k_max + (k_max - -k_max) * k_draw
    return a, heading, k


@njit("UniTuple(float64, 4)(float64, float64, float64, float64, float64, float64, float64,"
      " float64, float64[:], float64, float64, float64, float64, float64, float64, float64,"
      " float64, float64[:], float64[:, :], float64)", cache=True)
def place_candidate(v: float, r_min: float, a: float, heading: float, k: float, u: float,
                    w: float, lead: float, along: np.ndarray, reach: float, obj_x: float,
                    obj_y: float, mount_x: float, mount_y: float, trigger_reach: float,
                    lead_time: float, fastest: float, bounds: np.ndarray, boxes: np.ndarray,
                    radius: float) -> tuple[float, float, float, float]:
    """One of `EntryPlacement.candidates` from its draws, in plain floats: its x, y,
    heading and whether it survives (1.0, else 0.0) the trigger and the free points
    along its arc. w from the engaged window's middle to its ends, lead the entry's
    lead before the window (`ManipulationTask.lead`), along the distances from the
    entry at which its arc must be free; the rest of the trigger's constants as
    `trigger_holds` takes them, the world's as `points_free`."""
    r2 = radius * radius
    theta = compiled_wrap_angle(heading)
    r_max = pass_radius(reach, w, k)
    r = math.sqrt(r_min ** 2 + u * (max(r_max, r_min) ** 2 - r_min ** 2))
    c, sn = math.cos(theta), math.sin(theta)
    # the base where its yaw axis is in the window's middle, then back along the arc
    mid_x = obj_x + r * math.cos(a) - (c * mount_x - sn * mount_y)
    mid_y = obj_y + r * math.sin(a) - (sn * mount_x + c * mount_y)
    x, y, th = arc_step(mid_x, mid_y, theta, k, -(lead + w))
    th = compiled_wrap_angle(th)
    free = (r_max > r_min
            and trigger_holds(x, y, th, v, 0.0, obj_x, obj_y, mount_x, mount_y,
                              trigger_reach, lead_time, fastest)
            and point_in_bounds(x, y, bounds, 0.0) and point_clear(x, y, boxes, r2))
    for j in range(along.size):
        if not free:
            break
        px, py, _ = arc_step(x, y, th, k, along[j])
        free = point_in_bounds(px, py, bounds, 0.0) and point_clear(px, py, boxes, r2)
    return x, y, th, 1.0 if free else 0.0


@njit("Tuple((float64[:, :], boolean[:]))(float64, float64, float64[:], float64[:],"
      " float64[:], float64[:], float64, float64, float64[:], float64, float64, float64,"
      " float64, float64, float64, float64, float64, float64[:], float64[:, :], float64)",
      cache=True)
def entry_candidates(v: float, r_min: float, a: np.ndarray, heading: np.ndarray,
                     k: np.ndarray, u: np.ndarray, w: float, lead: float, along: np.ndarray,
                     reach: float, obj_x: float, obj_y: float, mount_x: float,
                     mount_y: float, trigger_reach: float, lead_time: float, fastest: float,
                     bounds: np.ndarray, boxes: np.ndarray, radius: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    """`EntryPlacement.candidates`, all of them (`place_candidate`; compiled: the
    informed search places a batch near the best plan's pass)."""
    z = np.zeros((a.size, 5))
    ok = np.empty(a.size, dtype=np.bool_)
    for i in range(a.size):
        x, y, th, free = place_candidate(v, r_min, a[i], heading[i], k[i], u[i], w, lead,
                                         along, reach, obj_x, obj_y, mount_x, mount_y,
                                         trigger_reach, lead_time, fastest, bounds, boxes,
                                         radius)
        z[i, X], z[i, Y], z[i, THETA], z[i, V] = x, y, th, v
        ok[i] = free > 0.0
    return z, ok


@njit("UniTuple(int64, 2)(float64[:, ::1], float64[::1], int64, int64, float64, float64,"
      " float64[:], float64[:], float64[:], float64[:], float64[:], float64[:], float64, float64,"
      " float64, float64, float64, float64[:], float64, float64, float64, float64, float64,"
      " float64, float64, float64, float64[:], float64[:, :], float64)", cache=True)
def surviving_candidates(z: np.ndarray, last: np.ndarray, start: int, count: int, v: float,
                         r_min: float, a_draws: np.ndarray, side: np.ndarray,
                         flip: np.ndarray, bend: np.ndarray, k_draws: np.ndarray,
                         u: np.ndarray, gx: float, gy: float, k_max: float, w: float,
                         lead: float, along: np.ndarray, reach: float, obj_x: float,
                         obj_y: float, mount_x: float, mount_y: float, trigger_reach: float,
                         lead_time: float, fastest: float, bounds: np.ndarray,
                         boxes: np.ndarray, radius: float) -> tuple[int, int]:
    """`EntryPlacement.place`'s candidates from their draws (`entry_pass`, then
    `place_candidate`; an empty `flip` or `k_draws`: none drawn), in order from candidate
    `start` on: the next `count` that survive, written to the first rows of z (>= count,
    5), and the last candidate tested to `last` (5,) (the caller's buffers: a compiled
    call returns its own arrays boxed); how many survived and the candidate after the
    last of them (or the end). `place` tests only as many as it checks in full."""
    found, i = 0, start
    while i < a_draws.size and found < count:
        a, heading, k = entry_pass(a_draws[i], side[i], flip[i] if flip.size > 0 else math.nan,
                                   bend[i], k_draws[i] if k_draws.size > 0 else 0.0, gx, gy,
                                   k_max)
        x, y, th, free = place_candidate(v, r_min, a, heading, k, u[i], w, lead, along,
                                         reach, obj_x, obj_y, mount_x, mount_y,
                                         trigger_reach, lead_time, fastest, bounds, boxes,
                                         radius)
        last[X], last[Y], last[THETA], last[V] = x, y, th, v
        if free > 0.0:
            z[found] = last
            found += 1
        i += 1
    return found, i


@njit("Tuple((float64[:, :], int64[:]))(float64[:, :], float64[:, ::1], float64)", cache=True)
def completion_samples(entries: np.ndarray, arcs: np.ndarray, check_step: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The states (`arc_samples`) along each entry's (M, 5) completion arc (rows (M, 4)
    of speed, curvature, duration and tau's rate; NaN where none exists: no samples)
    at the sample times Unfeasible checks an edge at, linspace(0, duration, n), end to
    end, and the entry each belongs to (a stopped base holds one pose: its start and
    end decide as all samples would)."""
    n = np.zeros(entries.shape[0], dtype=np.int64)
    for e in range(entries.shape[0]):
        v, duration = arcs[e, 0], arcs[e, 2]
        if not math.isnan(duration):
            n[e] = 2 if v == 0.0 else max(2, int(math.ceil(duration / check_step)) + 1)
    out = np.empty((n.sum(), 5))
    edge = np.empty(n.sum(), dtype=np.int64)
    row = 0
    for e in range(entries.shape[0]):
        if n[e]:
            out[row:row + n[e]] = arc_samples(entries[e], arcs[e, 0], arcs[e, 1], arcs[e, 3],
                                              arcs[e, 2], n[e])
            edge[row:row + n[e]] = e
            row += n[e]
    return out, edge


@njit("Tuple((float64[:, ::1], float64[:, :], int64[:]))(float64[:, ::1], float64, float64,"
      " float64, float64, float64, float64, float64, float64, float64, float64, float64)",
      cache=True)
def completion_runs(entries: np.ndarray, obj_x: float, obj_y: float, mount_x: float,
                    mount_y: float, engage_tau: float, duration: float, fastest: float,
                    rate: float, max_turn_rate: float, tightest: float, check_step: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each entry's (M, 5) completion arc, the exact connection (`connection_arcs`)
    onto its `completion_targets`, with `completion_samples` along them: what
    `first_completing` checks, in one compiled call (each call returns its arrays
    boxed, and every candidate placed asks)."""
    targets = np.ascontiguousarray(completion_targets(entries, obj_x, obj_y, mount_x,
                                                      mount_y, engage_tau, duration,
                                                      max_turn_rate, tightest))
    arcs = connection_arcs(entries, targets, fastest, rate, max_turn_rate, tightest)
    samples, edge = completion_samples(entries, arcs, check_step)
    return arcs, samples, edge


@njit("int64(float64[:, :], float64[:, ::1], boolean[::1], float64, float64[:],"
      " float64[:, :], float64)", cache=True)
def first_free_arc(starts: np.ndarray, arcs: np.ndarray, candidates: np.ndarray,
                   max_sagitta: float, bounds: np.ndarray, boxes: np.ndarray,
                   radius: float) -> int:
    """The first of the `candidates` (M,) with an arc from starts (M, 5) (rows (M, 4)
    of speed, curvature, duration and tau's rate; NaN where none exists) that the disc
    (the world's arrays) sweeps free, checked as Unfeasible checks an edge
    (`ArcEdge.geometry`'s chords, `DiscWorld.polyline_free` with their sagitta as the
    margin), else -1. (Compiled: `first_completing` asks for a whole chunk of
    entries.)"""
    for i in range(starts.shape[0]):
        if candidates[i] and not math.isnan(arcs[i, 2]):
            chords, sagitta = arc_chords(starts[i], arcs[i, 0], arcs[i, 1], arcs[i, 2],
                                         max_sagitta)
            if polyline_free(chords, bounds, boxes, radius + sagitta, sagitta):
                return i
    return -1
