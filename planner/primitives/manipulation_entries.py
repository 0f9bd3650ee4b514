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
from planner.primitives.manipulation_trigger import trigger_holds
from planner.state import TAU, THETA, V, X, Y

if TYPE_CHECKING:
    from planner.primitives.manipulation import Manipulation

#: entry sampling checks this many candidates first, the rest only if none of them passes
ENTRY_PREFIX = 48
#: shares of a moving candidate's task run at which its arc must be free (a stop: none)
RUN_SHARES = np.linspace(0.0, 1.0, 7)
NO_RUN = np.zeros(0)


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
        middle. All candidates are drawn at once; the trigger and points along each
        arc are tested on many of them together (the first few dozen, then the rest),
        the full check on the survivors in order until one passes."""
        m = self.primitive
        a = rng.uniform(-math.pi, math.pi, tries)  # the yaw axis at angle a from the object
        side = rng.integers(0, 2, tries) - 0.5  # (as rng.choice([-0.5, 0.5]) draws it)
        heading = a + math.pi + side * math.pi  # tangent there
        if self.toward is not None:
            # mostly the tangent that carries on toward where the robot goes next
            gx, gy = self.toward[0] - m._obj[0], self.toward[1] - m._obj[1]
            flip = (rng.random(tries) < 0.8) & (np.cos(heading) * gx + np.sin(heading) * gy < 0)
            heading = heading + np.where(flip, math.pi, 0.0)
        if v == 0.0:  # a stop: any heading near the tangent
            k = np.zeros(tries)
            heading = heading + rng.normal(0.0, 0.3, tries)
        else:
            k_max = m._max_curvature(v)
            k = np.where(rng.random(tries) < 1 / 3, 0.0, rng.uniform(-k_max, k_max, tries))
        u = rng.random(tries)
        ends = sorted({0, min(ENTRY_PREFIX, tries), tries})
        for lo, hi in zip(ends[:-1], ends[1:], strict=True):
            z, ok = self.candidates(v, r_min, a[lo:hi], heading[lo:hi], k[lo:hi], u[lo:hi])
            survivors = np.flatnonzero(ok)
            # the first passing one is often early
            for chunk in (survivors[:1], survivors[1:16], survivors[16:]):
                passing = self.first_completing(z[chunk])
                if passing is not None:
                    return z[chunk[passing]], True
        return z[-1], False

    def candidates(self, v: float, r_min: float, a: np.ndarray, heading: np.ndarray,
                   k: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`place`'s candidates (N, 5) at speed v from their draws (yaw axis at
        angle a from the object, heading, curvature, u for the radius), and which of
        them survive the trigger and the free points along their arc (`entry_candidates`)."""
        m = self.primitive
        task = m.task
        w = self.half_window(v)
        along = v * task.duration * RUN_SHARES if v > 0.0 else NO_RUN
        bounds, boxes, radius = m.space.world.arrays()
        return entry_candidates(v, r_min, a, heading, k, u, w, task.lead(v), along,
                                task.reach, *m.trigger_constants, bounds, boxes, radius)

    def half_window(self, v: float) -> float:
        """How far the run at speed v goes from the engaged window's middle to its ends."""
        task = self.primitive.task
        return v * (1.0 - task.engage_tau) * task.duration / 2.0

    def widest_pass(self, v: float, k: np.ndarray) -> tuple[float, np.ndarray]:
        """`half_window` w, and the farthest the yaw axis may pass the object in the
        window's middle on arcs of curvature k (`pass_radius`)."""
        w, reach = self.half_window(v), self.primitive.task.reach
        return w, np.array([pass_radius(reach, w, float(c)) for c in np.ravel(k)]
                           ).reshape(np.shape(k))

    def first_completing(self, entries: np.ndarray) -> int | None:
        """The first of `entries` (M, 5), where the trigger holds, whose whole task straight
        on (`completion_target`, connected exactly) is free and within the arm's reach,
        or None (the balance, the dearest check, is left to the search). The reach is
        checked on all of them at once, the swept path then in order."""
        if not entries.shape[0]:
            return None
        m = self.primitive
        arcs = m._connections(entries, m._completion_targets(entries))
        index = np.flatnonzero(~np.isnan(arcs[:, 2]))
        if not index.size:
            return None
        v, k, duration, rate = arcs[index].T
        samples, edge = completion_samples(entries[index], v, k, duration, rate, m.check_step)
        reaches = m._arm_reaches_each(samples, edge, index.size)
        j = first_free_arc(entries[index], v, k, duration, reaches, m.max_sagitta,
                           *m.space.world.arrays())
        return None if j < 0 else int(index[j])


@njit("float64(float64, float64, float64)", cache=True)
def pass_radius(reach: float, w: float, k: float) -> float:
    """The farthest the arm's yaw axis may pass the object in the engaged window's middle
    on an arc of curvature k, w from the window's ends: there the axis is about
    sqrt((r + |k| w^2 / 2)^2 + w^2) from the object, which must stay within reach."""
    return math.sqrt(max(reach ** 2 - w * w, 0.0)) - abs(k) * w * w / 2.0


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
    """`EntryPlacement.candidates`, each candidate in plain floats (compiled: every entry
    sample places dozens): w from the engaged window's middle to its ends, lead the
    entry's lead before the window (`ManipulationTask.lead`), along the distances from
    the entry at which its arc must be free; the rest of the trigger's constants as
    `trigger_holds` takes them, the world's as `points_free`."""
    z = np.empty((a.size, 5))
    ok = np.empty(a.size, dtype=np.bool_)
    r2 = radius * radius
    for i in range(a.size):
        theta = compiled_wrap_angle(heading[i])
        r_max = pass_radius(reach, w, k[i])
        r = math.sqrt(r_min ** 2 + u[i] * (max(r_max, r_min) ** 2 - r_min ** 2))
        c, sn = math.cos(theta), math.sin(theta)
        # the base where its yaw axis is in the window's middle, then back along the arc
        mid_x = obj_x + r * math.cos(a[i]) - (c * mount_x - sn * mount_y)
        mid_y = obj_y + r * math.sin(a[i]) - (sn * mount_x + c * mount_y)
        x, y, th = arc_step(mid_x, mid_y, theta, k[i], -(lead + w))
        th = compiled_wrap_angle(th)
        z[i, X], z[i, Y], z[i, THETA], z[i, V], z[i, TAU] = x, y, th, v, 0.0
        free = (r_max > r_min
                and trigger_holds(x, y, th, v, 0.0, obj_x, obj_y, mount_x, mount_y,
                                  trigger_reach, lead_time, fastest)
                and point_in_bounds(x, y, bounds, 0.0) and point_clear(x, y, boxes, r2))
        for j in range(along.size):
            if not free:
                break
            px, py, _ = arc_step(x, y, th, k[i], along[j])
            free = point_in_bounds(px, py, bounds, 0.0) and point_clear(px, py, boxes, r2)
        ok[i] = free
    return z, ok


@njit("Tuple((float64[:, :], int64[:]))(float64[:, :], float64[:], float64[:], float64[:],"
      " float64[:], float64)", cache=True)
def completion_samples(entries: np.ndarray, v: np.ndarray, k: np.ndarray,
                       duration: np.ndarray, rate: np.ndarray, check_step: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The states (`arc_samples`) along each entry's (M, 5) completion arc (speed v,
    curvature k, duration and tau's rate, (M,) each) at the sample times Unfeasible
    checks an edge at, linspace(0, duration, n), end to end, and the arc each belongs
    to (a stopped base holds one pose: its start and end decide as all samples would)."""
    n = np.empty(entries.shape[0], dtype=np.int64)
    for e in range(entries.shape[0]):
        n[e] = 2 if v[e] == 0.0 else max(2, int(math.ceil(duration[e] / check_step)) + 1)
    out = np.empty((n.sum(), 5))
    edge = np.empty(n.sum(), dtype=np.int64)
    row = 0
    for e in range(entries.shape[0]):
        out[row:row + n[e]] = arc_samples(entries[e], v[e], k[e], rate[e], duration[e], n[e])
        edge[row:row + n[e]] = e
        row += n[e]
    return out, edge


@njit("int64(float64[:, :], float64[:], float64[:], float64[:], boolean[::1], float64,"
      " float64[:], float64[:, :], float64)", cache=True)
def first_free_arc(starts: np.ndarray, v: np.ndarray, k: np.ndarray, duration: np.ndarray,
                   candidates: np.ndarray, max_sagitta: float, bounds: np.ndarray,
                   boxes: np.ndarray, radius: float) -> int:
    """The first of the `candidates` (M,) whose arc from starts (M, 5) (speed v, curvature
    k for duration, (M,) each) the disc (the world's arrays) sweeps free, checked as
    Unfeasible checks an edge (`ArcEdge.geometry`'s chords, `DiscWorld.polyline_free`
    with their sagitta as the margin), else -1. (Compiled: `first_completing` asks for
    a whole chunk of entries.)"""
    for i in range(starts.shape[0]):
        if candidates[i]:
            chords, sagitta = arc_chords(starts[i], v[i], k[i], duration[i], max_sagitta)
            if polyline_free(chords, bounds, boxes, radius + sagitta, sagitta):
                return i
    return -1
