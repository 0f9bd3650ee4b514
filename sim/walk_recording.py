"""What a G1 walk adds to a recording: CoM, ZMP and DCM as points in the world, the support
polygon under the robot, and the footsteps planned and placed.

Why here: the walker already reports CoM, planned ZMP, DCM and the support side as
telemetry, in the MuJoCo world; drawing them next to the robot (not only as plots) shows at
a glance whether the ZMP stays inside the support polygon and where the feet landed against
where they were planned. Measured quantities (CoM height, soles) come from MjData.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from models.g1 import PELVIS, SOLE_SITES
from models.g1_params import G1_WALK, G1WalkParams

SIDES = ("left", "right")
FLOOR_Z = 0.004   # overlays drawn just above the floor
MARKERS = {  # entity: (colour, radius, label)
    "com": ((255, 60, 60), 0.03, "CoM (measured)"),
    "com_planned": ((255, 170, 170), 0.02, "CoM (planned)"),
    "com_floor": ((255, 60, 60), 0.015, "CoM on the floor"),
    "zmp_planned": ((40, 200, 40), 0.02, "ZMP (planned)"),
    "dcm": ((60, 120, 255), 0.02, "DCM (measured)"),
}
PLANNED_RGB = (255, 200, 0)
REPLACED_RGB = (150, 110, 0)   # footsteps of a plan a replan switched away from
PLACED_RGB = (0, 220, 255)
SUPPORT_RGB = (40, 200, 40)
POLYGON_EVERY = 10  # frames between two support polygons while the support is unchanged


class WalkRecording:
    """Feeds a `RunRecorder` from a running `ZmpWalker`: `frame(data)` per recorded frame,
    `finish()` once after the walk."""

    def __init__(self, recorder: Any, walker: Any, params: G1WalkParams = G1_WALK) -> None:
        self.recorder, self.walker = recorder, walker
        model = walker.model
        self._pelvis = model.body(PELVIS).id
        self._sole = {s: model.site(SOLE_SITES[s]).id for s in SIDES}
        self._half = (params.foot_length / 2, params.foot_width / 2)
        self._in_support: set[str] = set()
        self.placed: list[tuple[str, float, float, float]] = []  # side, x, y, yaw
        self._frames = 0
        for name, (rgb, radius, label) in MARKERS.items():
            recorder.attach_point(name, rgb, radius, label)

    def frame(self, data: mujoco.MjData) -> None:
        tel = self.walker.telemetry
        if not tel:
            return
        t = float(data.time)
        com = data.subtree_com[self._pelvis]
        self.recorder.markers(t, {
            "com": com,
            "com_planned": (tel["com_planned_x"], tel["com_planned_y"], float(com[2])),
            "com_floor": (float(com[0]), float(com[1]), FLOOR_Z),
            "zmp_planned": (tel["zmp_planned_x"], tel["zmp_planned_y"], FLOOR_Z),
            "dcm": (tel["dcm_x"], tel["dcm_y"], FLOOR_Z),
        })
        code = int(tel["support"])  # 0 both feet, 1 left, 2 right
        support = set(SIDES) if code == 0 else {SIDES[code - 1]}
        soles = {s: self._measured_sole(data, s) for s in support}
        changed = support != self._in_support
        for side in sorted(support - self._in_support):  # a foot that just landed
            self.placed.append((side, *soles[side]))
        self._in_support = support
        self._frames += 1
        # a stance foot stays put: the polygon is redrawn when the support changes and
        # every POLYGON_EVERY frames (a slipping foot), not on every frame
        if not changed and self._frames % POLYGON_EVERY:
            return
        corners = np.concatenate([self._corners(*soles[s]) for s in sorted(support)])
        hull = convex_hull(corners)
        self.recorder.outline(t, "support_polygon",
                              np.column_stack([hull, np.full(len(hull), FLOOR_Z)]),
                              SUPPORT_RGB)

    def finish(self) -> None:
        """The footsteps the walker planned (its final list, after re-plans; those of each
        plan an online replan switched away from, as far as they were walked, apart) and
        those the robot placed, as sole outlines on the floor."""
        for i, steps in enumerate(getattr(self.walker, "replaced_footsteps", [])):
            self.recorder.static_strips(f"footsteps/replaced/{i}", [
                self._outline(fs.x, fs.y, fs.yaw) for fs in steps], REPLACED_RGB, 0.003)
        planned = [self._outline(fs.x, fs.y, fs.yaw) for fs in self.walker.footsteps]
        placed = [self._outline(x, y, yaw) for _, x, y, yaw in self.placed]
        if planned:
            self.recorder.static_strips("footsteps/planned", planned, PLANNED_RGB, 0.004)
        if placed:
            self.recorder.static_strips("footsteps/placed", placed, PLACED_RGB, 0.003)

    def _measured_sole(self, data: mujoco.MjData, side: str) -> tuple[float, float, float]:
        x, y, _ = data.site_xpos[self._sole[side]].tolist()
        mat = data.site_xmat[self._sole[side]]
        return x, y, math.atan2(float(mat[3]), float(mat[0]))

    def _corners(self, x: float, y: float, yaw: float) -> np.ndarray:
        hx, hy = self._half
        local = np.array([[hx, hy], [hx, -hy], [-hx, -hy], [-hx, hy]])
        c, s = math.cos(yaw), math.sin(yaw)
        return local @ np.array([[c, s], [-s, c]]) + (x, y)

    def _outline(self, x: float, y: float, yaw: float) -> np.ndarray:
        xy = self._corners(x, y, yaw)
        xy = np.vstack([xy, xy[:1]])
        return np.column_stack([xy, np.full(len(xy), FLOOR_Z)])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of 2-D points, counter-clockwise, without repeating the first point
    (Andrew's monotone chain; a handful of sole corners per frame)."""
    pts = sorted(set(map(tuple, np.round(np.asarray(points, dtype=np.float64), 9))))
    if len(pts) <= 2:
        return np.array(pts, dtype=np.float64).reshape(-1, 2)

    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=np.float64)


__all__ = ["WalkRecording", "convex_hull"]
