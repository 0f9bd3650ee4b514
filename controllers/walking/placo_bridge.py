"""What crosses between the walker's own types, placo and MuJoCo.

placo's results differ in the last bit between two robots built in one process (Eigen's
SIMD paths depend on heap alignment); the simulation would amplify that chaotically, so
what crosses from placo into MuJoCo is rounded far below anything physical. A batch
worker running several seeds in a row then reproduces a fresh process's results.
"""

from __future__ import annotations

import mujoco
import numpy as np
import placo

from controllers.walking.footsteps import Footstep
from controllers.walking.planar import flat
from models.g1_params import G1WalkParams

CTRL_QUANTUM = 1e-9      # rad
TORQUE_QUANTUM = 1e-7    # N m
QPOS_QUANTUM = 1e-12
PLACO_SIDE = {"left": placo.HumanoidRobot_Side.left, "right": placo.HumanoidRobot_Side.right}


def side_name(side: placo.HumanoidRobot_Side) -> str:
    """'left' or 'right' for one of placo's sides."""
    return "left" if str(side).endswith("left") else "right"


def humanoid_parameters(p: G1WalkParams) -> placo.HumanoidParameters:
    """placo's walk parameters from ours."""
    hp = placo.HumanoidParameters()
    hp.single_support_duration = p.single_support_duration
    hp.single_support_timesteps = p.single_support_timesteps
    hp.double_support_ratio = p.double_support_ratio
    hp.startend_double_support_ratio = p.startend_double_support_ratio
    hp.planned_timesteps = p.planned_timesteps
    hp.zmp_margin = p.zmp_margin
    hp.walk_com_height = p.com_height
    hp.feet_spacing = p.feet_spacing
    hp.walk_foot_height = p.foot_height
    hp.foot_length = p.foot_length
    hp.foot_width = p.foot_width
    hp.walk_trunk_pitch = p.trunk_pitch
    hp.foot_zmp_target_y = -p.zmp_inward   # placo: + is toward the left for the left foot
    hp.walk_max_dx_forward = p.max_step_length
    hp.walk_max_dtheta = p.max_step_turn
    return hp


def to_placo(fs: Footstep, p: G1WalkParams) -> placo.Footstep:
    """One of our footsteps (already in placo's world) as placo's."""
    step = placo.Footstep(p.foot_width, p.foot_length)
    step.side = PLACO_SIDE[fs.side]
    step.frame = fs.frame()
    return step


def foot_as_placed(robot: placo.HumanoidRobot, side: str, p: G1WalkParams) -> placo.Footstep:
    """A footstep exactly where placo's model has that foot now."""
    step = placo.Footstep(p.foot_width, p.foot_length)
    step.side = PLACO_SIDE[side]
    step.frame = flat(robot.get_T_world_frame(f"{side}_foot"))
    return step


def make_supports(feet: list[placo.Footstep], window: list[Footstep], p: G1WalkParams,
                  t_start: float, start: bool, coarse_from: int | None = None,
                  double_support_stretch: float | None = None) -> list:
    """placo's supports for `feet` (placo footsteps) followed by the preview `window`.

    The window always closes with an end double support: placo needs a support after every
    single support, and a stop a few seconds ahead barely moves today's CoM (its effect
    decays as exp(-omega t)).

    `coarse_from`: supports from this index on get `far_preview_coarsening` times fewer
    LIPM timesteps over the same duration (placo: elapsed_ratio 1 - 1/k, time_ratio k).
    The walker passes the first support it will re-plan before walking it: the CoM QP is
    cubic in its timesteps, and these supports are never walked as planned here.

    `double_support_stretch`: the double support right after the first (single) support
    lasts this many nominal double supports (a push is waited out, walking/step_timing.py).
    """
    footsteps = placo.Footsteps()
    for f in feet:
        footsteps.append(f)
    for fs in window:
        footsteps.append(to_placo(fs, p))
    supports = placo.FootstepsPlanner.make_supports(footsteps, t_start, start, True, True)
    k = p.far_preview_coarsening
    if coarse_from is not None and k > 1:
        for i in range(coarse_from, len(supports)):
            supports[i].elapsed_ratio = 1.0 - 1.0 / k
            supports[i].time_ratio = float(k)
    if double_support_stretch is not None:
        if len(supports) < 2 or supports[0].is_both() or not supports[1].is_both():
            raise ValueError("only the double support after a single support is stretched")
        supports[1].time_ratio = float(double_support_stretch)
    return supports


def quantize(x: np.ndarray, quantum: float) -> np.ndarray:
    """x rounded to a multiple of `quantum` (a new array)."""
    out = np.divide(x, quantum)
    np.rint(out, out=out)
    out *= quantum
    return out


def index_of(indices) -> slice | np.ndarray:
    """A slice where the indices are consecutive (numpy then reads and writes in place,
    without a gather), else the index array."""
    idx = [int(i) for i in indices]
    if idx == list(range(idx[0], idx[0] + len(idx))):
        return slice(idx[0], idx[0] + len(idx))
    return np.array(idx)


class JointMap:
    """placo's actuated joints onto MuJoCo's qpos, actuators and dofs: what the walker
    writes into the simulation, rounded (see the module's docstring)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: placo.HumanoidRobot,
                 joint_names: list[str]):
        self.model, self.robot, self.joint_names = model, robot, joint_names
        self._qpos_adr = np.array([model.jnt_qposadr[model.joint(n).id] for n in joint_names])
        self._q_index = index_of([robot.get_joint_offset(n) for n in joint_names])
        self._act_index = index_of([model.actuator(n).id for n in joint_names])
        self._dof_index = index_of([model.jnt_dofadr[model.joint(n).id] for n in joint_names])
        self._ctrl, self._qfrc = data.ctrl, data.qfrc_applied  # views: data never moves

    def qpos(self) -> np.ndarray:
        """MuJoCo's qpos for placo's current state (quaternions: placo xyzw, MuJoCo wxyz)."""
        q = self.model.qpos0.copy()
        pq = self.robot.state.q
        q[:3] = pq[:3]
        qx, qy, qz, qw = pq[3:7]
        q[3:7] = [qw, qx, qy, qz]
        for i, n in enumerate(self.joint_names):
            q[self._qpos_adr[i]] = self.robot.get_joint(n)
        return quantize(q, QPOS_QUANTUM)

    def write_targets(self) -> None:
        """The position actuators' targets: placo's joint positions."""
        self._ctrl[self._act_index] = quantize(self.robot.state.q[self._q_index], CTRL_QUANTUM)

    def write_torques(self, torques: np.ndarray | None) -> None:
        """Feed-forward joint torques, applied as generalized forces (None: none at all)."""
        if torques is None:
            self._qfrc[:] = 0.0
        else:
            self._qfrc[self._dof_index] = quantize(torques, TORQUE_QUANTUM)
