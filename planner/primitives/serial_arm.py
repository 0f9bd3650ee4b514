"""A serial arm of revolute joints (the G1's 7-DoF arms) in numpy: batched forward
kinematics with link centres of mass, and position-only inverse kinematics that uses the
redundancy (damped least squares with a posture task in the null space).

IK is slow in Python one target at a time, so reachability at the object's height is
solved once per problem on a grid (ReachGrid) and looked up afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
        q = np.atleast_2d(q)
        n = q.shape[0]
        out = np.empty((n, self.dof + 1, 4, 4))
        t = np.broadcast_to(self.mount, (n, 4, 4))
        rotations = _rotations(self.axes, q)
        for i in range(self.dof):
            t = t @ self.origins[i] @ rotations[:, i]
            out[:, i] = t
        out[:, -1] = t
        return out

    def forward(self, q: np.ndarray) -> np.ndarray:
        """Grip points (N, 3) in the base frame."""
        return self._grip(self.frames(q))

    def centres_of_mass(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Link and hand centres of mass (N, n + 1, 3) in the base frame, and the masses."""
        return self._centres_of_mass(self.frames(q))

    def centres_of_mass_and_grip(self, q: np.ndarray
                                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`centres_of_mass` and `forward` at once, from one pass of the kinematics."""
        f = self.frames(q)
        return (*self._centres_of_mass(f), self._grip(f))

    def _grip(self, frames: np.ndarray) -> np.ndarray:
        f = frames[:, -1]
        return (f[:, :3, :3] @ self.hand + f[:, :3, 3])

    def _centres_of_mass(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        coms = np.concatenate([self.coms, self.hand_com[None]], axis=0)  # (n + 1, 3)
        pts = np.einsum("nkij,kj->nki", f[:, :, :3, :3], coms) + f[:, :, :3, 3]
        return pts, np.append(self.masses, self.hand_mass)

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


def _rotations(axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(N, n, 4, 4) rotations about unit axes (n, 3) by angles (N, n) (Rodrigues), all
    joints at once."""
    x, y, z = axes[:, 0], axes[:, 1], axes[:, 2]
    c, s = np.cos(angles), np.sin(angles)
    v = 1 - c
    r = np.zeros((*angles.shape, 4, 4))
    r[..., 0, 0] = c + x * x * v
    r[..., 0, 1] = x * y * v - z * s
    r[..., 0, 2] = x * z * v + y * s
    r[..., 1, 0] = y * x * v + z * s
    r[..., 1, 1] = c + y * y * v
    r[..., 1, 2] = y * z * v - x * s
    r[..., 2, 0] = z * x * v - y * s
    r[..., 2, 1] = z * y * v + x * s
    r[..., 2, 2] = c + z * z * v
    r[..., 3, 3] = 1.0
    return r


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

    def _cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        fx = (xy[:, 0] - self.xs[0]) / self.step
        fy = (xy[:, 1] - self.ys[0]) / self.step
        ix, iy = np.floor(fx).astype(int), np.floor(fy).astype(int)
        inside = (ix >= 0) & (iy >= 0) & (ix < self.xs.size - 1) & (iy < self.ys.size - 1)
        return np.clip(ix, 0, self.xs.size - 2), np.clip(iy, 0, self.ys.size - 2), inside

    def reachable(self, xy: np.ndarray) -> np.ndarray:
        """Conservative: a point counts only if all four corners of its cell reach."""
        return self._reachable(*self._cells(np.atleast_2d(xy)))

    def _reachable(self, ix: np.ndarray, iy: np.ndarray, inside: np.ndarray) -> np.ndarray:
        ok = self.ok
        return inside & ok[ix, iy] & ok[ix + 1, iy] & ok[ix, iy + 1] & ok[ix + 1, iy + 1]

    def joints(self, xy: np.ndarray) -> np.ndarray:
        """Joint solutions (N, n), bilinear between the cell's corners so that a point
        moving smoothly gets smooth joints (the ZMP check differentiates them twice);
        the rest pose where a cell does not reach."""
        xy = np.atleast_2d(xy)
        ix, iy, inside = self._cells(xy)
        fx = np.clip((xy[:, 0] - self.xs[ix]) / self.step, 0.0, 1.0)[:, None]
        fy = np.clip((xy[:, 1] - self.ys[iy]) / self.step, 0.0, 1.0)[:, None]
        q = ((1 - fx) * (1 - fy) * self.q[ix, iy] + fx * (1 - fy) * self.q[ix + 1, iy]
             + (1 - fx) * fy * self.q[ix, iy + 1] + fx * fy * self.q[ix + 1, iy + 1])
        ok = self._reachable(ix, iy, inside)
        return np.where(ok[:, None], q, self.arm.rest)
