"""The humanoid's balance check: the ZMP of the whole body along an edge that walks and
moves an arm (and perhaps carries the object) at once.

Model: the walker keeps the robot's whole-body CoM on its planned LIPM trajectory c(t)
at height h (its CoM task includes the arms, so a slow arm motion is compensated by the
body). What the walker does not know is (a) the arm links' accelerations and heights,
which the LIPM's single point mass at h does not capture, and (b) the object, which is
not in its model at all. The multi-body ZMP of body + arm links + object,

    p = sum m_k (x_k (z''_k + g) - z_k x''_k) / sum m_k (z''_k + g),

minus the LIPM ZMP c - (h / g) c'' that the walker plans, is the ZMP error the arm
causes; the edge is unfeasible when that error would push the ZMP out of the support
foot (single support while walking, both feet when standing), less a margin.
With every acceleration set to zero the same formula is the quasi-static check (the
projection of the CoM), which is what a check that ignores dynamics would accept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.state import TAU, THETA, V, X, Y

GRAVITY = 9.81


@dataclass(frozen=True)
class SupportPolygon:
    """Half extents of the region the ZMP may shift within, about its planned point."""

    foot_length: float
    foot_width: float
    feet_spacing: float
    margin: float

    def limits(self, standing: np.ndarray) -> np.ndarray:
        """(N, 2) allowed |shift| along and across the heading."""
        along = np.full(standing.shape, self.foot_length / 2 - self.margin)
        across = np.where(standing, (self.feet_spacing + self.foot_width) / 2,
                          self.foot_width / 2) - self.margin
        return np.stack([along, across], axis=1)


def multibody_zmp(positions: np.ndarray, masses: np.ndarray, dt: float,
                  quasi_static: bool = False) -> np.ndarray:
    """ZMP (N, 2) of point masses with world positions (N, K, 3) sampled every dt;
    masses (K,) or (N, K) when they change along the way."""
    if quasi_static or positions.shape[0] < 3:
        acc = np.zeros_like(positions)
    else:
        acc = np.gradient(np.gradient(positions, dt, axis=0), dt, axis=0)
    m = masses if masses.ndim == 2 else masses[None, :]
    w = m * (acc[:, :, 2] + GRAVITY)
    num_x = (w * positions[:, :, 0] - m * positions[:, :, 2] * acc[:, :, 0]).sum(axis=1)
    num_y = (w * positions[:, :, 1] - m * positions[:, :, 2] * acc[:, :, 1]).sum(axis=1)
    den = w.sum(axis=1)
    return np.stack([num_x / den, num_y / den], axis=1)


def zmp_error(base: np.ndarray, arm_points: np.ndarray, arm_masses: np.ndarray,
              robot_mass: float, com_height: float, object_points: np.ndarray,
              object_mass: np.ndarray, dt: float, quasi_static: bool = False) -> np.ndarray:
    """The arm's and the object's ZMP error (N, 2) in the base frame (along, across).

    base (N, 3): planned x, y, theta; arm_points (N, K, 3) world positions of the arm's
    masses; object_points (N, 3) world, object_mass (N,) (0 while not held)."""
    n = base.shape[0]
    com = np.stack([base[:, 0], base[:, 1], np.full(n, com_height)], axis=1)
    arm_mass = arm_masses.sum()
    body_mass = robot_mass - arm_mass
    # the walker holds the robot's CoM on c(t): the body makes up for the arm
    body = (robot_mass * com - np.einsum("k,nki->ni", arm_masses, arm_points)) / body_mass
    points = np.concatenate([body[:, None], arm_points, object_points[:, None]], axis=1)
    masses = np.tile(np.concatenate([[body_mass], arm_masses, [0.0]]), (n, 1))
    masses[:, -1] = object_mass  # the object weighs on the hand only once grasped
    zmp = multibody_zmp(points, masses, dt, quasi_static)
    if quasi_static or n < 3:
        planned = com[:, :2]
    else:
        planned = com[:, :2] - com_height / GRAVITY * np.gradient(
            np.gradient(com[:, :2], dt, axis=0), dt, axis=0)
    d = zmp - planned
    c, s = np.cos(base[:, 2]), np.sin(base[:, 2])
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


class BalanceCheck:
    """Unfeasible for humanoid manipulation: the arm (joint-space blend from its stow
    pose to the grasp solution while tau < engage, then tracking the object) and the held
    object (from close_tau on, lifted by `lift_height` as tau reaches 1) must keep the ZMP
    error inside the support polygon. The lift moves the object's point mass only (the
    arm's links are taken at the grasp), the part of it that a heavy object makes count."""

    def __init__(self, arms, robot_mass: float, com_height: float, object_mass: float,
                 object_position: np.ndarray, support: SupportPolygon, engage_tau: float,
                 close_tau: float, lift_height: float = 0.0):
        self.arms, self.robot_mass, self.com_height = arms, robot_mass, com_height
        self.object_mass, self.support = object_mass, support
        self.obj = np.asarray(object_position, dtype=float)
        self.engage_tau, self.close_tau = engage_tau, close_tau
        self.lift_height = lift_height

    def error(self, states: np.ndarray, dt: float, quasi_static: bool = False) -> np.ndarray:
        """ZMP error (N, 2) along and across the heading."""
        c, s = np.cos(states[:, THETA]), np.sin(states[:, THETA])
        dx, dy = self.obj[0] - states[:, X], self.obj[1] - states[:, Y]
        local = np.stack([c * dx + s * dy, -s * dx + c * dy], axis=1)
        side = self.arms.side(local.mean(axis=0))
        arm, grid, stow = self.arms.arms[side], self.arms.grids[side], self.arms.stow[side]
        blend = np.clip(states[:, TAU] / self.engage_tau, 0.0, 1.0)
        blend = blend * blend * (3 - 2 * blend)  # smoothstep: the arm starts and stops gently
        q = stow + blend[:, None] * (grid.joints(local) - stow)
        pts, masses, hand = arm.centres_of_mass_and_grip(q)      # base frame

        def to_world(p: np.ndarray) -> np.ndarray:
            """Base-frame points (N, 3) or (N, K, 3) in the world."""
            rows = (-1,) + (1,) * (p.ndim - 2)  # broadcast each state over its points
            cc, ss = c.reshape(rows), s.reshape(rows)
            out = p.copy()
            out[..., 0] = cc * p[..., 0] - ss * p[..., 1] + states[:, X].reshape(rows)
            out[..., 1] = ss * p[..., 0] + cc * p[..., 1] + states[:, Y].reshape(rows)
            return out

        tau = states[:, TAU]
        held = np.where(tau >= self.close_tau, self.object_mass, 0.0)
        lift = np.clip((tau - self.close_tau) / (1.0 - self.close_tau), 0.0, 1.0)
        carried = to_world(hand)
        carried[:, 2] += self.lift_height * lift * lift * (3 - 2 * lift)
        return zmp_error(states[:, [X, Y, THETA]], to_world(pts), masses, self.robot_mass,
                         self.com_height, carried, held, dt, quasi_static)

    def __call__(self, states: np.ndarray, dt: float, quasi_static: bool = False) -> bool:
        """True when balanced all along."""
        err = np.abs(self.error(states, dt, quasi_static))
        return bool(np.all(err <= self.support.limits(states[:, V] <= 1e-9)))
