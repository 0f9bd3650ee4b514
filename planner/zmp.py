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
The formulas are compiled (numba, cached on disk): the search checks the balance of
every manipulation edge it keeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from planner.compiled_planar import compiled_to_local
from planner.primitives.serial_arm import chain_points, grid_joints
from planner.state import TAU, THETA, V, X, Y

GRAVITY = 9.81


@dataclass(frozen=True)
class SupportPolygon:
    """Half extents of the region the ZMP may shift within, about its planned point."""

    foot_length: float
    foot_width: float
    feet_spacing: float
    margin: float

    def half_extents(self) -> tuple[float, float, float]:
        """Allowed |shift| along the heading, and across it walking (on one foot) and
        standing (on both)."""
        return (self.foot_length / 2 - self.margin, self.foot_width / 2 - self.margin,
                (self.feet_spacing + self.foot_width) / 2 - self.margin)

    def limits(self, standing: np.ndarray) -> np.ndarray:
        """(N, 2) allowed |shift| along and across the heading."""
        along, walking, both_feet = self.half_extents()
        return np.stack([np.full(standing.shape, along),
                         np.where(standing, both_feet, walking)], axis=1)


@njit("boolean(float64[:, :], float64[:, :], float64, float64, float64)", cache=True)
def _within_support(err: np.ndarray, states: np.ndarray, along: float, walking: float,
                    both_feet: float) -> bool:
    """Whether every ZMP error (N, 2) lies within the half extents (`half_extents`) of
    its state's support: both feet where the base stands still."""
    for t in range(err.shape[0]):
        across = both_feet if states[t, V] <= 1e-9 else walking
        if not (abs(err[t, 0]) <= along and abs(err[t, 1]) <= across):
            return False
    return True


@njit("void(float64[:, :], float64, float64[:, :])", cache=True)
def _gradient(f: np.ndarray, dt: float, out: np.ndarray) -> None:
    """numpy.gradient of f (N >= 2, D) along axis 0: central differences inside,
    one-sided at the ends."""
    n, d = f.shape
    for j in range(d):
        out[0, j] = (f[1, j] - f[0, j]) / dt
        for i in range(1, n - 1):
            out[i, j] = (f[i + 1, j] - f[i - 1, j]) / (2.0 * dt)
        out[n - 1, j] = (f[n - 1, j] - f[n - 2, j]) / dt


@njit("float64[:, :](float64[:, :], float64)", cache=True)
def second_derivative(f: np.ndarray, dt: float) -> np.ndarray:
    """d2f/dt2 (N, D) of samples f (N >= 2, D) every dt: the gradient of the gradient."""
    first, out = np.empty(f.shape), np.empty(f.shape)
    _gradient(f, dt, first)
    _gradient(first, dt, out)
    return out


@njit("float64[:, :](float64[:, :], float64[:, :], float64, boolean)", cache=True)
def _multibody_zmp(positions: np.ndarray, masses: np.ndarray, dt: float,
                   quasi_static: bool) -> np.ndarray:
    """`multibody_zmp` with positions flat (N, 3 K): x, y, z of each mass in turn."""
    n, k = masses.shape
    if quasi_static or n < 3:
        acc = np.zeros(positions.shape)
    else:
        acc = second_derivative(positions, dt)
    zmp = np.empty((n, 2))
    for t in range(n):
        num_x = num_y = den = 0.0
        for b in range(k):
            x, y, z = positions[t, 3 * b], positions[t, 3 * b + 1], positions[t, 3 * b + 2]
            ax, ay, az = acc[t, 3 * b], acc[t, 3 * b + 1], acc[t, 3 * b + 2]
            m = masses[t, b]
            w = m * (az + GRAVITY)
            num_x += w * x - m * z * ax
            num_y += w * y - m * z * ay
            den += w
        zmp[t, 0], zmp[t, 1] = num_x / den, num_y / den
    return zmp


def multibody_zmp(positions: np.ndarray, masses: np.ndarray, dt: float,
                  quasi_static: bool = False) -> np.ndarray:
    """ZMP (N, 2) of point masses with world positions (N, K, 3) sampled every dt;
    masses (K,) or (N, K) when they change along the way."""
    positions = np.asarray(positions, dtype=float)
    n, k = positions.shape[:2]
    masses = np.broadcast_to(np.asarray(masses, dtype=float), (n, k)).copy()
    return _multibody_zmp(positions.reshape(n, 3 * k), masses, float(dt), bool(quasi_static))


@njit("float64[:, :](float64[:, :], float64[:, :, :], float64[:], float64, float64,"
      " float64[:, :], float64[:], float64, boolean)", cache=True)
def zmp_error(base: np.ndarray, arm_points: np.ndarray, arm_masses: np.ndarray,
              robot_mass: float, com_height: float, object_points: np.ndarray,
              object_mass: np.ndarray, dt: float, quasi_static: bool) -> np.ndarray:
    """The arm's and the object's ZMP error (N, 2) in the base frame (along, across).

    base (N, 3): planned x, y, theta; arm_points (N, K, 3) world positions of the arm's
    masses; object_points (N, 3) world, object_mass (N,) (0 while not held)."""
    n, k = arm_points.shape[0], arm_points.shape[1]
    arm_mass = 0.0
    for b in range(k):
        arm_mass += arm_masses[b]
    body_mass = robot_mass - arm_mass
    # masses in turn: the body, the arm's, the object (it weighs once grasped)
    points = np.empty((n, 3 * (k + 2)))
    masses = np.empty((n, k + 2))
    com = np.empty((n, 2))
    for t in range(n):
        com[t, 0], com[t, 1] = base[t, 0], base[t, 1]
        for i in range(3):
            # the walker holds the robot's CoM on c(t): the body makes up for the arm
            arm_moment = 0.0
            for b in range(k):
                arm_moment += arm_masses[b] * arm_points[t, b, i]
                points[t, 3 * (b + 1) + i] = arm_points[t, b, i]
            c_i = base[t, i] if i < 2 else com_height
            points[t, i] = (robot_mass * c_i - arm_moment) / body_mass
            points[t, 3 * (k + 1) + i] = object_points[t, i]
        masses[t, 0] = body_mass
        for b in range(k):
            masses[t, b + 1] = arm_masses[b]
        masses[t, k + 1] = object_mass[t]
    zmp = _multibody_zmp(points, masses, dt, quasi_static)
    # the LIPM ZMP the walker plans: c - (h / g) c''
    com_acc = np.zeros((n, 2)) if quasi_static or n < 3 else second_derivative(com, dt)
    err = np.empty((n, 2))
    for t in range(n):
        px = com[t, 0] - com_height / GRAVITY * com_acc[t, 0]
        py = com[t, 1] - com_height / GRAVITY * com_acc[t, 1]
        err[t, 0], err[t, 1] = compiled_to_local((px, py, base[t, 2]), zmp[t, 0], zmp[t, 1])
    return err


@njit(cache=True)
def _object_in_base(states: np.ndarray, obj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The object in each state's base frame (N, 2) and its mean (2,) (which arm reaches,
    `HumanoidArms.side`; summed in row order, as numpy's mean over axis 0 of (N, 2))."""
    n = states.shape[0]
    local, mean = np.empty((n, 2)), np.zeros(2)
    for t in range(n):
        pose = (states[t, X], states[t, Y], states[t, THETA])
        local[t, 0], local[t, 1] = compiled_to_local(pose, obj[0], obj[1])
        mean[0] += local[t, 0]
        mean[1] += local[t, 1]
    mean[0], mean[1] = mean[0] / n, mean[1] / n
    return local, mean


@njit("UniTuple(float64, 2)(float64[:, :], float64[:])", cache=True)
def object_mean(states: np.ndarray, obj: np.ndarray) -> tuple[float, float]:
    """`_object_in_base`'s mean in plain floats (the balance check asks which arm
    reaches of every edge, and plain floats come back with no array to box)."""
    mean = _object_in_base(states, obj)[1]
    return mean[0], mean[1]


@njit("Tuple((float64[:, ::1], float64[::1], float64[::1]))(float64[:, :], float64[:],"
      " float64)", cache=True)
def _arm_targets(states: np.ndarray, obj: np.ndarray, engage_tau: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`_object_in_base` (the object in each state's base frame (N, 2) and its mean), and
    how far the arm has gone from its stow pose toward the grasp (0 to 1, all the way
    from tau = engage_tau on), with a smoothstep in tau so that the arm starts and stops
    gently."""
    local, mean = _object_in_base(states, obj)
    blend = np.empty(states.shape[0])
    for t in range(states.shape[0]):
        b = min(max(states[t, TAU] / engage_tau, 0.0), 1.0)
        blend[t] = b * b * (3 - 2 * b)
    return local, blend, mean


@njit("float64[:, :](float64[:, :], float64[:, :, :], float64[:, :], float64[:], float64,"
      " float64, float64, float64, float64, float64, boolean)", cache=True)
def _whole_body_error(states: np.ndarray, arm_points: np.ndarray, grip: np.ndarray,
                      arm_masses: np.ndarray, robot_mass: float, com_height: float,
                      object_mass: float, close_tau: float, lift_height: float, dt: float,
                      quasi_static: bool) -> np.ndarray:
    """`zmp_error` of states (N, STATE_SIZE) with the arm's masses (N, K, 3) and the grip
    point (N, 3) in the base frame: the object is held from close_tau on and rises by
    lift_height (smoothstep) as tau goes on to 1."""
    n, k = arm_points.shape[0], arm_points.shape[1]
    base = np.empty((n, 3))
    world = np.empty((n, k, 3))
    carried = np.empty((n, 3))
    held = np.empty(n)
    for t in range(n):
        x, y, theta, tau = states[t, X], states[t, Y], states[t, THETA], states[t, TAU]
        base[t, 0], base[t, 1], base[t, 2] = x, y, theta
        c, s = np.cos(theta), np.sin(theta)
        for b in range(k):
            px, py = arm_points[t, b, 0], arm_points[t, b, 1]
            world[t, b, 0] = c * px - s * py + x
            world[t, b, 1] = s * px + c * py + y
            world[t, b, 2] = arm_points[t, b, 2]
        held[t] = object_mass if tau >= close_tau else 0.0
        lift = min(max((tau - close_tau) / (1.0 - close_tau), 0.0), 1.0)
        carried[t, 0] = c * grip[t, 0] - s * grip[t, 1] + x
        carried[t, 1] = s * grip[t, 0] + c * grip[t, 1] + y
        carried[t, 2] = grip[t, 2] + lift_height * lift * lift * (3 - 2 * lift)
    return zmp_error(base, world, arm_masses, robot_mass, com_height, carried, held, dt,
                     quasi_static)


@njit("float64[:, :](float64[:, :], float64[:, ::1], float64[::1], float64[:], float64[:],"
      " float64[:], float64, float64[:, :, :], boolean[:, :], float64[:], float64[:, ::1],"
      " float64[:, :, ::1], float64[:, ::1], int64[::1], float64[:, ::1], float64[:], float64,"
      " float64, float64, float64, float64, float64, boolean)", cache=True)
def _arm_error(states: np.ndarray, local: np.ndarray, blend: np.ndarray, stow: np.ndarray,
               xs: np.ndarray, ys: np.ndarray, step: float, solutions: np.ndarray,
               reaching: np.ndarray, rest: np.ndarray, mount: np.ndarray, origins: np.ndarray,
               axes: np.ndarray, links: np.ndarray, points: np.ndarray, masses: np.ndarray,
               robot_mass: float, com_height: float, object_mass: float, close_tau: float,
               lift_height: float, dt: float, quasi_static: bool) -> np.ndarray:
    """`BalanceCheck.error` once the arm's side is known, in one compiled call (the search
    checks every manipulation edge it keeps): the arm's joints `blend` (N,) of the way
    from `stow` to the grid's solution (`ReachGrid.solutions`, xs to rest) at the object
    in the base frame (`local` (N, 2)), its points by `chain_points` (mount to points,
    `SerialArm.point_kinematics` with masses), then `_whole_body_error`."""
    grasp = grid_joints(local, xs, ys, step, solutions, reaching, rest)
    q = np.empty(grasp.shape)
    for t in range(q.shape[0]):
        for j in range(q.shape[1]):
            q[t, j] = stow[j] + blend[t] * (grasp[t, j] - stow[j])
    pts = chain_points(q, mount, origins, axes, links, points)
    return _whole_body_error(states, pts[:, :-1], pts[:, -1], masses, robot_mass, com_height,
                             object_mass, close_tau, lift_height, dt, quasi_static)


@njit("boolean(float64[:, :], float64[:], float64, float64[:], float64[:], float64[:], float64,"
      " float64[:, :, :], boolean[:, :], float64[:], float64[:, ::1], float64[:, :, ::1],"
      " float64[:, ::1], int64[::1], float64[:, ::1], float64[:], float64, float64, float64,"
      " float64, float64, float64, boolean, float64, float64, float64)", cache=True)
def _arm_balanced(states: np.ndarray, obj: np.ndarray, engage_tau: float, stow: np.ndarray,
                  xs: np.ndarray, ys: np.ndarray, step: float, solutions: np.ndarray,
                  reaching: np.ndarray, rest: np.ndarray, mount: np.ndarray,
                  origins: np.ndarray, axes: np.ndarray, links: np.ndarray,
                  points: np.ndarray, masses: np.ndarray, robot_mass: float,
                  com_height: float, object_mass: float, close_tau: float,
                  lift_height: float, dt: float, quasi_static: bool, along: float,
                  walking: float, both_feet: float) -> bool:
    """`BalanceCheck.__call__` once the arm's side is known, in one compiled call: the
    `_arm_error` at `_arm_targets` of the states `_within_support` (the half extents
    along, walking and both_feet)."""
    local, blend, _ = _arm_targets(states, obj, engage_tau)
    err = _arm_error(states, local, blend, stow, xs, ys, step, solutions, reaching, rest,
                     mount, origins, axes, links, points, masses, robot_mass, com_height,
                     object_mass, close_tau, lift_height, dt, quasi_static)
    return _within_support(err, states, along, walking, both_feet)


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
        #: per side, the arm as `_arm_error` takes it after the targets: stow pose, grid
        #: (`ReachGrid.solutions`) and kinematics (`SerialArm.point_kinematics`)
        self._arm_args = {side: (arms.stow[side], *arms.grids[side].solutions,
                                 *arms.arms[side].point_kinematics) for side in arms.arms}
        self._half_extents = support.half_extents()

    def _arm_side(self, states: np.ndarray) -> tuple[tuple, np.ndarray, np.ndarray]:
        """The arm on the object's side (its `_arm_args`), the object in each state's
        base frame and the arm's blend toward the grasp (`_arm_targets`)."""
        local, blend, mean = _arm_targets(states, self.obj, self.engage_tau)
        return self._arm_args[self.arms.side(mean)], local, blend

    def _body_args(self, dt: float, quasi_static: bool) -> tuple:
        """What `_arm_error` takes after the arm: the body, the object and the sampling."""
        return (self.robot_mass, self.com_height, self.object_mass, self.close_tau,
                self.lift_height, float(dt), bool(quasi_static))

    def error(self, states: np.ndarray, dt: float, quasi_static: bool = False) -> np.ndarray:
        """ZMP error (N, 2) along and across the heading."""
        states = np.asarray(states, dtype=float)
        arm, local, blend = self._arm_side(states)
        return _arm_error(states, local, blend, *arm, *self._body_args(dt, quasi_static))

    def __call__(self, states: np.ndarray, dt: float, quasi_static: bool = False) -> bool:
        """True when balanced all along (the side, then the error within the support:
        two compiled calls, neither returning an array)."""
        states = np.asarray(states, dtype=float)
        arm = self._arm_args[self.arms.side(object_mean(states, self.obj))]
        return _arm_balanced(states, self.obj, self.engage_tau, *arm,
                             *self._body_args(dt, quasi_static), *self._half_extents)
