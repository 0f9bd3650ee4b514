"""A serial arm of revolute joints (the G1's 7-DoF arms) in numpy: batched forward
kinematics with link centres of mass, and position-only inverse kinematics that uses the
redundancy (damped least squares with a posture task in the null space).

IK is slow in Python one target at a time, so reachability at the object's height is
solved once per problem on a grid (ReachGrid) and looked up afterwards. The kinematics
and the grid look-ups are compiled (numba, cached on disk): the balance check runs them
on every manipulation edge the search checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit


@dataclass(frozen=True)
class SerialArm:
    """Base frame: x forward, y left, z up from the floor, at the walking pelvis' (x, y).

    origins (n, 4, 4): each joint's frame in its parent link; axes (n, 3); limits (n, 2);
    masses (n,) and coms (n, 3) of the link each joint moves; mount (4, 4): base frame ->
    the first joint's parent; hand (3,): grip point in the last link; hand_mass / hand_com:
    a fixed hand on the last link; rest (n,): the posture the null space pulls toward."""

    mount: np.ndarray
    origins: np.ndarray
    axes: np.ndarray
    limits: np.ndarray
    masses: np.ndarray
    coms: np.ndarray
    hand: np.ndarray
    hand_mass: float
    hand_com: np.ndarray
    rest: np.ndarray

    @property
    def dof(self) -> int:
        return self.axes.shape[0]

    @property
    def mass(self) -> float:
        return float(self.masses.sum() + self.hand_mass)

    def frames(self, q: np.ndarray) -> np.ndarray:
        """(N, n + 1, 4, 4): each joint's frame after its rotation, then the hand frame."""
        return chain_frames(_joints(q), *self._chain)

    def forward(self, q: np.ndarray) -> np.ndarray:
        """Grip points (N, 3) in the base frame."""
        links, local, _ = self._points
        return chain_points(_joints(q), *self._chain, links[-1:], local[-1:])[:, 0]

    def centres_of_mass(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Link and hand centres of mass (N, n + 1, 3) in the base frame, and the masses."""
        pts, masses, _ = self.centres_of_mass_and_grip(q)
        return pts, masses

    def centres_of_mass_and_grip(self, q: np.ndarray
                                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`centres_of_mass` and `forward` at once, from one pass of the kinematics."""
        *kinematics, masses = self.point_kinematics
        pts = chain_points(_joints(q), *kinematics)
        return pts[:, :-1], masses, pts[:, -1]

    @cached_property
    def point_kinematics(self) -> tuple[np.ndarray, ...]:
        """The arm as `chain_points` takes it after the joints, for the centres of mass
        and the grip point (mount, origins, axes, frame indices, positions in them), and
        the masses at the centres of mass: what a kernel that runs the kinematics of
        `centres_of_mass_and_grip` itself needs."""
        links, local, masses = self._points
        return (*self._chain, links, local, masses)

    @cached_property
    def _chain(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """mount, origins and axes as the compiled kinematics take them."""
        return tuple(np.ascontiguousarray(a, dtype=float)
                     for a in (self.mount, self.origins, self.axes))

    @cached_property
    def _points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The points the kinematics give, as `chain_points` takes them (frame index,
        position in it): each link's centre of mass, the hand's, then the grip point; and
        the masses at the centres of mass."""
        links = np.append(np.arange(self.dof), [self.dof, self.dof])
        local = np.concatenate([self.coms, self.hand_com[None], self.hand[None]])
        return (links.astype(np.int64), np.ascontiguousarray(local, dtype=float),
                np.append(self.masses, self.hand_mass).astype(float))

    def inverse(self, targets: np.ndarray, q0: np.ndarray | None = None, iterations: int = 60,
                tolerance: float = 0.005, damping: float = 0.05,
                posture_gain: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
        """Batched IK for grip points (N, 3): joints (N, n) and a converged mask (N,)."""
        targets = np.atleast_2d(targets)
        n = targets.shape[0]
        q = np.tile(self.rest if q0 is None else q0, (n, 1)) if q0 is None or q0.ndim == 1 \
            else q0.copy()
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        eye3 = np.eye(3)
        for _ in range(iterations):
            f = self.frames(q)
            hand = np.einsum("nij,j->ni", f[:, -1, :3, :3], self.hand) + f[:, -1, :3, 3]
            err = targets - hand
            if np.all(np.linalg.norm(err, axis=1) < tolerance * 0.2):
                break
            axes = np.einsum("nkij,kj->nki", f[:, :-1, :3, :3], self.axes)
            jac = np.cross(axes, hand[:, None, :] - f[:, :-1, :3, 3]).transpose(0, 2, 1)
            jjt = jac @ jac.transpose(0, 2, 1) + damping ** 2 * eye3
            pinv = jac.transpose(0, 2, 1) @ np.linalg.inv(jjt)            # (N, n, 3)
            step = np.einsum("nij,nj->ni", pinv, err)
            null = np.eye(self.dof) - pinv @ jac
            step += posture_gain * np.einsum("nij,nj->ni", null, self.rest - q)
            q = np.clip(q + step, lo, hi)
        ok = np.linalg.norm(targets - self.forward(q), axis=1) < tolerance
        return q, ok


def _joints(q: np.ndarray) -> np.ndarray:
    """Joints (N, n) as the compiled kinematics take them, from (n,) or (N, n)."""
    return np.ascontiguousarray(np.atleast_2d(q), dtype=float)


@njit(cache=True)
def _chain(q: np.ndarray, mount: np.ndarray, origins: np.ndarray, axes: np.ndarray,
           frames: np.ndarray, link: np.ndarray, rotation: np.ndarray) -> None:
    """Forward kinematics of a serial arm for joints q (n,) into frames (n + 1, 3, 4), the
    top rows of the 4x4 transforms: joint i's frame is
    T_i = mount @ origins[0] @ R_0(q_0) @ ... @ origins[i] @ R_i(q_i), the last one
    repeated as the hand frame; R_i rotates about the unit axes[i] (Rodrigues). mount and
    origins are rigid transforms (bottom row 0 0 0 1), so only their top rows are
    multiplied out. link (3, 4) and rotation (3, 3) are scratch."""
    dof = q.size
    for i in range(dof):
        for r in range(3):  # link = T_{i-1} @ origins[i]
            for c in range(4):
                if i == 0:
                    a0, a1, a2, a3 = mount[r, 0], mount[r, 1], mount[r, 2], mount[r, 3]
                else:
                    a0, a1, a2 = frames[i - 1, r, 0], frames[i - 1, r, 1], frames[i - 1, r, 2]
                    a3 = frames[i - 1, r, 3]
                link[r, c] = a0 * origins[i, 0, c] + a1 * origins[i, 1, c] \
                    + a2 * origins[i, 2, c]
                if c == 3:
                    link[r, c] += a3
        x, y, z = axes[i, 0], axes[i, 1], axes[i, 2]
        c, s = math.cos(q[i]), math.sin(q[i])
        v = 1 - c
        rotation[0, 0] = c + x * x * v
        rotation[0, 1] = x * y * v - z * s
        rotation[0, 2] = x * z * v + y * s
        rotation[1, 0] = y * x * v + z * s
        rotation[1, 1] = c + y * y * v
        rotation[1, 2] = y * z * v - x * s
        rotation[2, 0] = z * x * v - y * s
        rotation[2, 1] = z * y * v + x * s
        rotation[2, 2] = c + z * z * v
        for r in range(3):  # T_i = link @ R_i
            for c in range(3):
                frames[i, r, c] = link[r, 0] * rotation[0, c] + link[r, 1] * rotation[1, c] \
                    + link[r, 2] * rotation[2, c]
            frames[i, r, 3] = link[r, 3]
    for r in range(3):
        for c in range(4):
            frames[dof, r, c] = frames[dof - 1, r, c]


@njit("float64[:, :, :, ::1](float64[:, ::1], float64[:, ::1], float64[:, :, ::1],"
      " float64[:, ::1])", cache=True)
def chain_frames(q: np.ndarray, mount: np.ndarray, origins: np.ndarray,
                 axes: np.ndarray) -> np.ndarray:
    """`_chain` for joints q (N, n): frames (N, n + 1, 4, 4)."""
    n, dof = q.shape
    out = np.zeros((n, dof + 1, 4, 4))
    top, link, rotation = np.empty((dof + 1, 3, 4)), np.empty((3, 4)), np.empty((3, 3))
    for k in range(n):
        _chain(q[k], mount, origins, axes, top, link, rotation)
        for f in range(dof + 1):
            for r in range(3):
                for c in range(4):
                    out[k, f, r, c] = top[f, r, c]
            out[k, f, 3, 3] = 1.0
    return out


@njit("boolean(float64[:, ::1], int64)", cache=True)
def _same_row(q: np.ndarray, k: int) -> bool:
    """Whether row k of q equals row k - 1 bit for bit (then so does all made of it)."""
    for j in range(q.shape[1]):
        a, b = q[k, j], q[k - 1, j]
        if a != b or math.copysign(1.0, a) != math.copysign(1.0, b):  # (NaN, -0.0)
            return False
    return True


@njit("float64[:, :, ::1](float64[:, ::1], float64[:, ::1], float64[:, :, ::1],"
      " float64[:, ::1], int64[::1], float64[:, ::1])", cache=True)
def chain_points(q: np.ndarray, mount: np.ndarray, origins: np.ndarray, axes: np.ndarray,
                 links: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Points (N, P, 3) fixed at local[p] (P, 3) in frame links[p] (see `_chain`) for
    joints q (N, n): R p + t. Joints equal to the previous row's get its points again
    (a held grasp repeats them: the balance check's samples, two in five)."""
    n, dof = q.shape
    top, link, rotation = np.empty((dof + 1, 3, 4)), np.empty((3, 4)), np.empty((3, 3))
    out = np.empty((n, links.size, 3))
    for k in range(n):
        if k > 0 and _same_row(q, k):
            out[k] = out[k - 1]
            continue
        _chain(q[k], mount, origins, axes, top, link, rotation)
        for p in range(links.size):
            f = links[p]
            for i in range(3):
                out[k, p, i] = (top[f, i, 0] * local[p, 0] + top[f, i, 1] * local[p, 1]
                                + top[f, i, 2] * local[p, 2]) + top[f, i, 3]
    return out


@njit("Tuple((int64, int64, boolean))(float64, float64, float64, float64, float64, int64,"
      " int64)", cache=True)
def _cell(x: float, y: float, x0: float, y0: float, step: float, nx: int,
          ny: int) -> tuple[int, int, bool]:
    """The grid cell (its lower corner) holding (x, y), and whether the point is inside
    the grid at all."""
    fx, fy = np.floor((x - x0) / step), np.floor((y - y0) / step)
    inside = fx >= 0 and fy >= 0 and fx < nx - 1 and fy < ny - 1  # False for NaN
    if not inside:
        return 0, 0, False
    return int(fx), int(fy), True


@njit("boolean(boolean[:, :], int64, int64)", cache=True)
def _corners_reach(ok: np.ndarray, ix: int, iy: int) -> bool:
    return ok[ix, iy] and ok[ix + 1, iy] and ok[ix, iy + 1] and ok[ix + 1, iy + 1]


@njit("boolean(float64, float64, float64, float64, float64, boolean[:, :])", cache=True)
def _grid_reaches(x: float, y: float, x0: float, y0: float, step: float,
                  ok: np.ndarray) -> bool:
    """Whether (x, y) is inside the grid with origin (x0, y0) and all four corners of its
    cell reach (ok (nx, ny))."""
    ix, iy, inside = _cell(x, y, x0, y0, step, ok.shape[0], ok.shape[1])
    return inside and _corners_reach(ok, ix, iy)


@njit("boolean[:](float64[:, :], float64, float64, float64, boolean[:, :])", cache=True)
def grid_reachable(xy: np.ndarray, x0: float, y0: float, step: float,
                   ok: np.ndarray) -> np.ndarray:
    """Per point (columns 0 and 1 of xy (N, >= 2)): inside the grid with origin (x0, y0)
    and all four corners of its cell reaching (ok (nx, ny))."""
    out = np.zeros(xy.shape[0], dtype=np.bool_)
    for k in range(xy.shape[0]):
        out[k] = _grid_reaches(xy[k, 0], xy[k, 1], x0, y0, step, ok)
    return out


@njit("boolean[::1](float64[:, :], float64, float64, float64, boolean[:, :], float64, float64,"
      " float64, boolean[:, :])", cache=True)
def sided_reachable(xy: np.ndarray, left_x0: float, left_y0: float, left_step: float,
                    left_ok: np.ndarray, right_x0: float, right_y0: float, right_step: float,
                    right_ok: np.ndarray) -> np.ndarray:
    """`grid_reachable` of each point on the left arm's grid where it lies on the left
    (y >= 0), else on the right arm's (`HumanoidArms.reachable`, in one call)."""
    out = np.zeros(xy.shape[0], dtype=np.bool_)
    for k in range(xy.shape[0]):
        x, y = xy[k, 0], xy[k, 1]
        out[k] = (_grid_reaches(x, y, left_x0, left_y0, left_step, left_ok) if y >= 0
                  else _grid_reaches(x, y, right_x0, right_y0, right_step, right_ok))
    return out


@njit("float64[:, :](float64[:, :], float64[:], float64[:], float64, float64[:, :, :],"
      " boolean[:, :], float64[:])", cache=True)
def grid_joints(xy: np.ndarray, xs: np.ndarray, ys: np.ndarray, step: float, q: np.ndarray,
                ok: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Joints (N, n) at points xy (N, >= 2): bilinear between the solutions q (nx, ny, n)
    at the corners of the point's cell (grid lines xs, ys), the rest pose where the cell
    does not reach (see `grid_reachable`)."""
    nx, ny = ok.shape
    out = np.empty((xy.shape[0], q.shape[2]))
    for k in range(xy.shape[0]):
        x, y = xy[k, 0], xy[k, 1]
        ix, iy, inside = _cell(x, y, xs[0], ys[0], step, nx, ny)
        if not (inside and _corners_reach(ok, ix, iy)):
            for j in range(q.shape[2]):
                out[k, j] = rest[j]
            continue
        fx = min(max((x - xs[ix]) / step, 0.0), 1.0)
        fy = min(max((y - ys[iy]) / step, 0.0), 1.0)
        for j in range(q.shape[2]):
            out[k, j] = ((1 - fx) * (1 - fy) * q[ix, iy, j] + fx * (1 - fy) * q[ix + 1, iy, j]
                         + (1 - fx) * fy * q[ix, iy + 1, j] + fx * fy * q[ix + 1, iy + 1, j])
    return out


class ReachGrid:
    """Where in the base frame one arm reaches a point at `height`, on a planar grid,
    with the joint solution at every reachable cell (for the ZMP check)."""

    def __init__(self, arm: SerialArm, height: float, x_range: tuple[float, float],
                 y_range: tuple[float, float], step: float = 0.02):
        self.arm, self.height, self.step = arm, height, step
        self.xs = np.arange(x_range[0], x_range[1] + 1e-9, step)
        self.ys = np.arange(y_range[0], y_range[1] + 1e-9, step)
        # rows in x, each warm-started from the previous one: neighbouring cells then
        # hold neighbouring solutions of the redundant arm, a smooth field to interpolate
        self.ok = np.zeros((self.xs.size, self.ys.size), dtype=bool)
        self.q = np.zeros((self.xs.size, self.ys.size, arm.dof))
        start = np.tile(arm.rest, (self.ys.size, 1))
        for i, x in enumerate(self.xs):
            pts = np.stack([np.full(self.ys.size, x), self.ys, np.full(self.ys.size, height)], 1)
            q, ok = arm.inverse(pts, q0=start)
            self.q[i], self.ok[i] = q, ok
            start = np.where(ok[:, None], q, arm.rest)

    def reachable(self, xy: np.ndarray) -> np.ndarray:
        """Conservative: a point counts only if all four corners of its cell reach."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        return grid_reachable(xy, *self.cells)

    @property
    def cells(self) -> tuple[float, float, float, np.ndarray]:
        """The grid as `grid_reachable` takes it after the points: origin x0, y0, step
        and the reaching cells ok."""
        return float(self.xs[0]), float(self.ys[0]), self.step, self.ok

    def joints(self, xy: np.ndarray) -> np.ndarray:
        """Joint solutions (N, n), bilinear between the cell's corners so that a point
        moving smoothly gets smooth joints (the ZMP check differentiates them twice);
        the rest pose where a cell does not reach."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        return grid_joints(xy, *self.solutions)

    @property
    def solutions(self) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray,
                                 np.ndarray]:
        """The grid as `grid_joints` takes it after the points: grid lines xs, ys, step,
        joints q, reaching cells ok and the rest pose."""
        return self.xs, self.ys, self.step, self.q, self.ok, self.arm.rest
