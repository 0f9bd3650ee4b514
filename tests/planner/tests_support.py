"""Helpers shared by the planner tests (importable, unlike conftest)."""

import numpy as np

from planner.collision import DiscWorld
from planner.image_space import ImageSpace


def locomotion_space(world: DiscWorld, vmax: float = 0.3) -> ImageSpace:
    b = world.bounds
    return ImageSpace("loco", (0, 1, 2, 3),
                      np.array([[b[0], b[1]], [b[2], b[3]], [-np.pi, np.pi], [0, vmax]]), world,
                      weights=np.array([1.0, 1.0, 0.6, 1.0]))


def rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation (3, 3) by `angle` about the unit `axis`: I + sin K + (1 - cos) K^2."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def reference_frames(arm, q: np.ndarray) -> np.ndarray:
    """SerialArm.frames in plain numpy, one state and one joint at a time:
    T_i = mount @ origins[0] @ R_0(q_0) @ ... @ origins[i] @ R_i(q_i), then the hand."""
    q = np.atleast_2d(q)
    out = np.empty((len(q), arm.dof + 1, 4, 4))
    for k, angles in enumerate(q):
        t = arm.mount.copy()
        for i, angle in enumerate(angles):
            r = np.eye(4)
            r[:3, :3] = rodrigues(arm.axes[i], angle)
            t = t @ arm.origins[i] @ r
            out[k, i] = t
        out[k, -1] = t
    return out


def reference_centres_of_mass_and_grip(arm, q: np.ndarray):
    """SerialArm.centres_of_mass_and_grip from `reference_frames`."""
    f = reference_frames(arm, q)
    coms = [f[:, i, :3, :3] @ arm.coms[i] + f[:, i, :3, 3] for i in range(arm.dof)]
    coms.append(f[:, -1, :3, :3] @ arm.hand_com + f[:, -1, :3, 3])
    grip = f[:, -1, :3, :3] @ arm.hand + f[:, -1, :3, 3]
    return np.stack(coms, axis=1), np.append(arm.masses, arm.hand_mass), grip


def reference_grid_joints(grid, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ReachGrid.joints and .reachable one point at a time: bilinear between the four
    corners of the point's cell where all four reach, else the rest pose."""
    nx, ny = grid.ok.shape
    joints, reach = [], []
    for x, y in np.atleast_2d(xy)[:, :2]:
        fx, fy = (x - grid.xs[0]) / grid.step, (y - grid.ys[0]) / grid.step
        ok = bool(0 <= fx < nx - 1 and 0 <= fy < ny - 1)  # NaN fails both
        if ok:
            ix, iy = int(np.floor(fx)), int(np.floor(fy))
            ok = bool(grid.ok[ix:ix + 2, iy:iy + 2].all())
        reach.append(ok)
        if not ok:
            joints.append(grid.arm.rest)
            continue
        u = np.clip((x - grid.xs[ix]) / grid.step, 0.0, 1.0)
        v = np.clip((y - grid.ys[iy]) / grid.step, 0.0, 1.0)
        joints.append((1 - u) * (1 - v) * grid.q[ix, iy] + u * (1 - v) * grid.q[ix + 1, iy]
                      + (1 - u) * v * grid.q[ix, iy + 1] + u * v * grid.q[ix + 1, iy + 1])
    return np.array(joints), np.array(reach, dtype=bool)
