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

from planner.planar import wrap_angles
from planner.primitives.arc import arc_chords, arc_points, arc_states
from planner.state import TAU, THETA, XY, V, X, Y, states

if TYPE_CHECKING:
    from planner.primitives.manipulation import Manipulation

#: entry sampling checks this many candidates first, the rest only if none of them passes
ENTRY_PREFIX = 48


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
        heading = a + math.pi + rng.choice([-0.5, 0.5], tries) * math.pi  # tangent there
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
            for chunk in np.split(survivors, [1, 16]):  # the first passing one is often early
                passing = self.first_completing(z[chunk])
                if passing is not None:
                    return z[chunk[passing]], True
        return z[-1], False

    def candidates(self, v: float, r_min: float, a: np.ndarray, heading: np.ndarray,
                   k: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`place`'s candidates (N, 5) at speed v from their draws (yaw axis at
        angle a from the object, heading, curvature, u for the radius), and which of
        them survive the trigger and the free points along their arc."""
        m = self.primitive
        task = m.task
        mx, my = task.arm.mount_xy
        theta = wrap_angles(heading)
        w, r_max = self.widest_pass(v, k)
        r = np.sqrt(r_min ** 2 + u * (np.maximum(r_max, r_min) ** 2 - r_min ** 2))
        c, sn = np.cos(theta), np.sin(theta)
        mid = states(a.size)  # the base where its yaw axis is in the window's middle
        mid[:, X] = m._obj[0] + r * np.cos(a) - (c * mx - sn * my)
        mid[:, Y] = m._obj[1] + r * np.sin(a) - (sn * mx + c * my)
        mid[:, THETA] = theta
        # back along the arc from the window's middle to the entry
        z = arc_points(mid, k, np.array([-(task.lead(v) + w)]))[:, 0]
        z[:, V] = v
        z[:, TAU] = 0.0
        ok = (r_max > r_min) & m.trigger(z) & m.space.world.points_free(z[:, XY])
        if v > 0.0:
            along = arc_points(z, k, v * task.duration * np.linspace(0.0, 1.0, 7))
            ok &= m.space.world.points_free(along[:, :, :2].reshape(-1, 2)
                                            ).reshape(a.size, -1).all(axis=1)
        return z, ok

    def widest_pass(self, v: float, k: np.ndarray) -> tuple[float, np.ndarray]:
        """How far the run at speed v goes from the engaged window's middle to its ends
        (w), and the farthest the yaw axis may pass the object in the middle on arcs of
        curvature k: at the ends it is about sqrt((r + |k| w^2 / 2)^2 + w^2) from the
        object, which must stay within reach."""
        task = self.primitive.task
        w = v * (1.0 - task.engage_tau) * task.duration / 2.0
        return w, np.sqrt(max(task.reach ** 2 - w * w, 0.0)) - np.abs(k) * w * w / 2.0

    def first_completing(self, entries: np.ndarray) -> int | None:
        """The first of `entries` (M, 5), where the trigger holds, whose whole task straight
        on (`completion_target`, connected exactly) is free and within the arm's reach,
        or None (the balance, the dearest check, is left to the search). The reach is
        checked on all of them at once, the swept path then in order."""
        if not entries.shape[0]:
            return None
        m = self.primitive
        targets = m._completion_targets(entries)
        found = [(i, arc) for i, (a, b) in enumerate(zip(entries, targets, strict=True))
                 if (arc := m._connection(a, b)) is not None]
        if not found:
            return None
        index = np.array([i for i, _ in found])
        v, k, duration, rate = np.array([arc for _, arc in found]).T
        # the checks' sample times of each edge, end to end: linspace(0, duration, n) (a
        # stopped base holds one pose: its start and end decide as all samples would)
        n = np.where(v == 0.0, 2, np.maximum(2, np.ceil(duration / m.check_step
                                                        ).astype(int) + 1))
        edge = np.repeat(np.arange(index.size), n)
        first = np.cumsum(n) - n
        step = np.arange(edge.size) - first[edge]
        t = step * (duration / (n - 1))[edge]
        t[first + n - 1] = duration
        samples = arc_states(entries[index][edge], v[edge], k[edge], rate[edge],
                             np.clip(t, 0.0, duration[edge]))
        reaches = m._arm_reaches_each(samples, edge, index.size)
        world = m.space.world
        for j in np.flatnonzero(reaches):
            if world.polyline_free(*arc_chords(entries[index[j]], v[j], k[j], duration[j],
                                               m.max_sagitta)):
                return int(index[j])
        return None
