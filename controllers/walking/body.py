"""The G1 as the simulation measures it: soles, whole-body CoM, trunk tilt, falls."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from controllers.walking.planar import Planar, flat
from models.g1 import PELVIS, SOLE_SITES, TORSO
from models.g1_params import G1WalkParams

SIDES = ("left", "right")


class MeasuredBody:
    """Read-outs of one MuJoCo model and data (the data's arrays are views: read live)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, params: G1WalkParams):
        self.model, self.data, self.params = model, data, params
        self.sole_site = {s: model.site(SOLE_SITES[s]).id for s in SIDES}
        self._sole_pos = {s: data.site_xpos[i] for s, i in self.sole_site.items()}
        self._sole_rot = {s: data.site_xmat[i] for s, i in self.sole_site.items()}
        self.pelvis = model.body(PELVIS).id
        self.torso = model.body(TORSO).id
        self.mass = float(model.body_subtreemass[self.pelvis])

    def sole(self, side: str) -> Planar:
        """(x, y, yaw) of a sole centre."""
        x, y, _ = self._sole_pos[side].tolist()
        c, s = self._sole_rot[side][[0, 3]].tolist()
        return x, y, math.atan2(s, c)

    def sole_frame(self, side: str) -> np.ndarray:
        """A sole's 4x4 pose brought down to the floor."""
        T = np.eye(4)
        site = self.sole_site[side]
        T[:3, :3] = self.data.site_xmat[site].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[site]
        return flat(T)

    def com(self) -> tuple[np.ndarray, np.ndarray]:
        """Whole-body CoM position and velocity."""
        mujoco.mj_subtreeVel(self.model, self.data)
        return (self.data.subtree_com[self.pelvis].copy(),
                self.data.subtree_linvel[self.pelvis].copy())

    def tilt(self) -> float:
        """The trunk's angle from the vertical."""
        cos_tilt = float(self.data.xmat[self.torso][8])  # the trunk z axis' world z
        return math.acos(min(1.0, max(-1.0, cos_tilt)))

    def fallen(self, tilt: float | None = None) -> bool:
        """Pelvis too low or trunk tilted too far (pass `tilt` if already measured)."""
        z = float(self.data.xpos[self.pelvis][2])
        tilt = self.tilt() if tilt is None else tilt
        return z < self.params.fall_pelvis_height or tilt > self.params.fall_tilt
