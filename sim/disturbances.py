"""Disturbances the run loop applies at a simulated time (sim/run_loop.py `events`).

The robot is not told: its controllers see a disturbance only through the measured state.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class Impulse:
    """An instantaneous impulse (N s, world frame) on a body, through its centre of mass.

    Applied as the velocity change it causes, M^-1 J^T p: a rigid-body response that
    ignores the contacts of that instant (they act on the following steps).
    """

    at_time: float
    body: str
    impulse: tuple[float, float, float]

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        mujoco.mj_forward(model, data)  # the mass matrix and Jacobians of this state
        b = model.body(self.body).id
        generalized = np.zeros(model.nv)
        mujoco.mj_applyFT(model, data, np.asarray(self.impulse, float), np.zeros(3),
                          data.xipos[b].copy(), b, generalized)
        dqvel = np.zeros((1, model.nv))
        mujoco.mj_solveM(model, data, dqvel, generalized[None, :])
        data.qvel += dqvel[0]
        return {"kind": "push", "body": self.body, "impulse": [float(v) for v in self.impulse]}
