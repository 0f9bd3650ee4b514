"""Arm controller: mink differential IK that re-targets the measured object every tick.

The plan's tau says how far the manipulation should be; this controller turns it into a
grip-point target built from the object pose *measured* in MuJoCo (never the planned one):

- tau in (0, engage): from the stow pose toward a pre-grasp point `pregrasp_distance` short
  of the object along the horizontal approach (radial from the arm's yaw axis): first turn
  and rise to the object's height (so the hand clears the table edge), then reach out;
- [engage, close): slide in horizontally to the object centre, gripper pitch 0, easing in
  so the hand arrives at rest on the object;
- [close, 1): stay on the object while the fingers close (controllers/gripper.py): on a
  world point, the object's position predicted over the closing time from its measured
  velocity (a still object stays where it is, whatever the base does);
- tau = 1 and after: the grip point is frozen in the base frame and lifted by lift_height,
  then drawn in over the base (inside the footprint the planner checks), so the object is
  carried wherever the base drives.

Each tick solves one mink QP (daqp) with ConfigurationLimit and VelocityLimit on the arm
alone (models/mobile_manipulator.arm_ik_model: the same arm on a base fixed at the origin),
in the frame of the measured base advanced by `lookahead` seconds along the measured base
twist (one control tick: where the base is while these joints are commanded). The base's
DoFs are frozen by construction (they are not variables of the QP). The joint position
servos trail a moving target by (kv + damping) / kp seconds of its rate (`servo_ramp_lag`);
the command leads them by that much of the commanded joint rate, so the measured hand, not
only the commanded one, stays on a world-fixed object while the base drives past it.

The executed tau follows the plan's tau but never passes close_tau before the grip point is
within `close_gate` of the object and moves less than `close_speed_gate` relative to it:
closing on air would be a guaranteed drop, closing on the move knocks the object away.
The hand-object relative speed is measured every tick (`ArmCommand.rel_speed`, from
MuJoCo's velocities) and latched when the fingers start closing (`grasp_rel_speed`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mink
import mujoco
import numpy as np

from controllers.easing import smoothstep
from models.mobile_manipulator import (
    ARM_ACTUATORS,
    ARM_JOINTS,
    BASE_BODY,
    GRIP_SITE,
    BaseReader,
    arm_ik_model,
)
from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from models.world import OBJECT_BODY
from planner.planar import wrap_angle

HOLD_SETTLED = 0.002  # m: a held carry pose this close to its fixed target keeps its joints
# Levenberg-Marquardt regulariser of the QP. (A posture task at the commanded joints would
# have zero error: it would only add its cost squared, 1e-6, to this.)
IK_DAMPING = 1e-4


@dataclass(frozen=True)
class ArmIKSettings:
    lookahead: float = 0.01       # s of base motion fed forward into the IK (one tick)
    servo_lead: float = 1.0       # share of each joint servo's ramp lag fed forward
    task_gain: float = 0.6        # share of the frame error corrected per tick
    orientation_cost: float = 0.2
    close_gate: float = 0.012     # m, grip error allowed when the fingers start closing
    close_speed_gate: float = 0.03  # m/s, hand-object relative speed allowed then
    max_prediction: float = 0.03  # m, cap on the object's motion predicted over the closing
    catch_up: float = 1.5         # executed tau may rise this much faster than planned
    lift_time: float = 0.8        # s to lift the held object by lift_height
    rise_time: float = 0.6        # s to raise the held object to carry_height
    carry_time: float = 1.2       # s to bring it in to carry_radius
    carry_height: float = 0.45    # m above the floor: a level hand reaches in to ...
    carry_radius: float = 0.15    # ... this radius from the yaw axis, over the base
    reach_share: float = 0.97     # clip targets to this share of the arm's span
    tuck_radius: float = 0.14     # m from the yaw axis: the hand turns inside the base outline
    approach_clearance: float = 0.03  # m above the object while turning toward it
    base_clearance: float = 0.05  # m above the base shell while turning


class ArmCommand(NamedTuple):
    q_target: np.ndarray       # arm joint servo targets (yaw, shoulder, elbow, wrist)
    tau: float                 # executed tau (what the gripper follows)
    phase: str
    target_base: np.ndarray    # grip point target in the base frame
    grip_error: float          # measured grip point to target, m
    rel_speed: float = math.nan  # m/s, grip point relative to the object (nan: no object)


class ArmIKController:
    """Per-tick IK from measured state; owns the arm servo targets."""

    def __init__(self, model: mujoco.MjModel, control_dt: float,
                 params: MobileManipulatorParams = MOBILE_MANIPULATOR,
                 settings: ArmIKSettings = ArmIKSettings()):
        self.model, self.dt, self.params, self.settings = model, control_dt, params, settings
        self.arm, self.manip = params.arm, params.manipulation
        self._qadr = np.array([model.joint(j).qposadr[0] for j in ARM_JOINTS])
        self._act = np.array([model.actuator(a).id for a in ARM_ACTUATORS])
        self._base_body = model.body(BASE_BODY).id
        self._base = BaseReader(model)
        self._grip = model.site(GRIP_SITE).id
        self._object = model.body(OBJECT_BODY).id if _has_body(model, OBJECT_BODY) else None
        self._q_lo = np.array([lim[0] for lim in params.arm.joint_limits])
        self._q_hi = np.array([lim[1] for lim in params.arm.joint_limits])
        self._lag = settings.servo_lead * servo_ramp_lag(model, self._act, self._qadr)
        self._q_applied: np.ndarray | None = None

        self.ik_model = arm_ik_model(params)
        self._ik_qadr = np.array([self.ik_model.joint(j).qposadr[0] for j in ARM_JOINTS])
        self._ik_dadr = np.array([self.ik_model.joint(j).dofadr[0] for j in ARM_JOINTS])
        self._ik_q = self.ik_model.qpos0.copy()
        self.config = mink.Configuration(self.ik_model)
        self.frame_task = mink.FrameTask(GRIP_SITE, "site", position_cost=1.0,
                                         orientation_cost=settings.orientation_cost,
                                         gain=settings.task_gain)
        self._tasks = [self.frame_task]
        speed = {j: self.arm.max_joint_speed for j in ARM_JOINTS}
        self.limits = [mink.ConfigurationLimit(self.ik_model),
                       mink.VelocityLimit(self.ik_model, speed)]
        self._stow = np.array(self.arm.stow, dtype=float)
        self._stow_b = self._forward_base(self._stow)
        self._stow_cyl = self._cylindrical(self._stow_b)
        self.q_cmd = self._stow.copy()
        self.tau = 0.0
        self.ik_failures = 0
        self._held_target: np.ndarray | None = None
        self._held_since = 0.0
        self._close_world: np.ndarray | None = None
        self._last_hold: np.ndarray | None = None
        self._stowed = True
        self.grasp_rel_speed: float | None = None  # m/s when the fingers started closing
        self._vel = np.zeros(6)

    # -- public ------------------------------------------------------------------------
    def reset(self, data: mujoco.MjData) -> None:
        """Start from the measured arm joints."""
        self.q_cmd = data.qpos[self._qadr].copy()
        self._q_applied = None
        self.tau, self._held_target, self._close_world = 0.0, None, None
        self._last_hold = None
        self._stowed = False
        self.grasp_rel_speed = None

    def command(self, t: float, tau_plan: float, data: mujoco.MjData) -> ArmCommand:
        """Advance the executed tau, build the target from measured state, solve one QP."""
        grip_b = self._to_base(data, data.site_xpos[self._grip])
        obj_b = (self._to_base(data, data.xpos[self._object]) if self._object is not None
                 else None)
        rel_speed = self._rel_speed(data) if obj_b is not None else math.nan
        was_open = self.tau <= self.manip.close_tau
        self._advance_tau(tau_plan, grip_b, obj_b, rel_speed)
        if was_open and self.tau > self.manip.close_tau and self.grasp_rel_speed is None:
            self.grasp_rel_speed = rel_speed
        if self.tau <= 0.0 or obj_b is None:
            if not self._stowed:
                step = np.clip(self._stow - self.q_cmd, -self.arm.max_joint_speed * self.dt,
                               self.arm.max_joint_speed * self.dt)
                self.q_cmd = self.q_cmd + step
                self._stowed = bool(np.array_equal(self.q_cmd, self._stow))
            target_b = self._stow_b
            phase = "stow"
        else:
            target_b, pitch, phase = self._target(t, data, obj_b, grip_b)
            settled = (phase == "hold" and self._last_hold is not None
                       and float(np.abs(target_b - self._last_hold).max()) <= 1e-9
                       and _norm(grip_b - target_b) < HOLD_SETTLED)
            if not settled:  # a carry pose reached and fixed on the base needs no QP
                self.solve(data, target_b, pitch, world_fixed=phase != "hold")
            self._last_hold = target_b if phase == "hold" else None
        self.apply(data)
        return ArmCommand(self.q_cmd.copy(), self.tau, phase, target_b, _norm(grip_b - target_b),
                          rel_speed)

    def measured_q(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self._qadr].copy()

    def apply(self, data: mujoco.MjData) -> None:
        """Write the commanded joints to the arm servos."""
        q = self.q_cmd
        if self._q_applied is not None:  # lead the servo by its lag at the commanded rate
            q = q + self._lag * (q - self._q_applied) / self.dt
        self._q_applied = self.q_cmd.copy()
        data.ctrl[self._act] = q

    # -- tau ---------------------------------------------------------------------------
    def _advance_tau(self, tau_plan: float, grip_b: np.ndarray, obj_b: np.ndarray | None,
                     rel_speed: float = 0.0) -> None:
        m, s = self.manip, self.settings
        if self.tau >= 1.0:
            return
        rate = s.catch_up / m.duration
        nxt = min(float(tau_plan), self.tau + rate * self.dt)
        if (nxt > m.close_tau >= self.tau and obj_b is not None
                and (_norm(grip_b - obj_b) > s.close_gate or rel_speed > s.close_speed_gate)):
            nxt = min(nxt, m.close_tau)  # the hand is not at rest on the object yet: wait
        self.tau = max(self.tau, nxt)

    # -- targets -----------------------------------------------------------------------
    def _target(self, t: float, data: mujoco.MjData, obj_b: np.ndarray, grip_b: np.ndarray
                ) -> tuple[np.ndarray, float, str]:
        m = self.manip
        tau = self.tau
        if tau >= 1.0:
            if self._held_target is None:
                self._held_target, self._held_since = grip_b.copy(), t
                if self._close_world is not None:
                    self._held_target = self._to_base(data, self._close_world)
            return self._clip(self._carry_point(t - self._held_since)), 0.0, "hold"
        if tau > m.close_tau:  # at close_tau exactly the hand waits on the object
            if self._close_world is None:  # where the object will be when the fingers shut
                self._close_world = self._predicted_object(data)
            return self._clip(self._to_base(data, self._close_world)), 0.0, "close"
        yaw, r, z = self._cylindrical(obj_b)
        r_max = self._max_radius(z)
        # An object out of reach is not chased with a stretched arm (which sweeps low over
        # the table edge): the hand waits at the pre-grasp distance from the reach limit.
        r_pre = min(r, r_max) - m.pregrasp_distance
        if tau >= m.engage_tau:
            if r > r_max:
                return self._point(yaw, r_pre, z), 0.0, "engage"
            s = smoothstep((tau - m.engage_tau) / (m.close_tau - m.engage_tau))
            return self._clip(self._point(yaw, r_pre + s * (r - r_pre), z)), 0.0, "engage"
        # Approach in overlapping moves so the hand never sweeps low past a table edge or
        # through the base: pull in and rise above the object (and above the base shell),
        # turn toward it, reach out at that height, then settle onto the pre-grasp point.
        st = self.settings
        s = tau / m.engage_tau
        yaw0, r0, z0 = self._stow_cyl
        r_in = min(r0, st.tuck_radius)
        z_hi = max(z + st.approach_clearance, self.params.base.height + st.base_clearance)
        tuck = smoothstep(s / 0.4)
        turn = min(1.0, max(0.0, (s - 0.15) / 0.55))  # linear: the yaw speed stays low
        reach = smoothstep((s - 0.7) / 0.18)
        settle = smoothstep((s - 0.82) / 0.18)
        pitch0 = float(np.sum(self._stow[1:]))
        point = self._point(yaw0 + turn * float(wrap_angle(yaw - yaw0)),
                            r0 + tuck * (r_in - r0) + reach * (r_pre - r_in),
                            z0 + tuck * (z_hi - z0) + settle * (z - z_hi))
        return self._clip(point), (1.0 - tuck) * pitch0, "approach"

    def _carry_point(self, since: float) -> np.ndarray:
        """Lift the held object, then raise it and bring it in over the base to carry it.

        The planner checks the base's footprint disc only, so the object must not ride at
        arm's length beside the base while it drives on (it would sweep into obstacles the
        plan passes closely): it is carried carry_radius from the yaw axis, at carry_height
        where a level hand can come that close within the joint limits. An object lifted
        above carry_height stays where the lift left it. The clip keeps a lift at the edge
        of reach from stretching the arm.
        """
        st, m = self.settings, self.manip
        yaw, r, z = self._cylindrical(self._held_target)
        lifted = z + m.lift_height
        lift = smoothstep(since / st.lift_time)
        point = self._point(yaw, r, z + lift * m.lift_height)
        if lifted > st.carry_height:
            return point
        rise = smoothstep((since - st.lift_time) / st.rise_time)
        tuck = smoothstep((since - st.lift_time - 0.5 * st.rise_time) / st.carry_time)
        return self._point(yaw, r + tuck * (min(r, st.carry_radius) - r),
                           point[2] + rise * (st.carry_height - lifted))

    def _point(self, yaw: float, r: float, z: float) -> np.ndarray:
        mx, my = self.arm.mount_xy
        return np.array([mx + r * math.cos(yaw), my + r * math.sin(yaw), z])

    def _cylindrical(self, p_b: np.ndarray) -> tuple[float, float, float]:
        mx, my = self.arm.mount_xy
        dx, dy = float(p_b[0]) - mx, float(p_b[1]) - my
        return math.atan2(dy, dx), math.hypot(dx, dy), float(p_b[2])

    def _max_radius(self, z: float) -> float:
        """Horizontal grip radius reachable at height z with a level hand (reach_share)."""
        a = self.arm
        span = (a.upper_arm + a.forearm) * self.settings.reach_share
        dz = min(abs(z - a.shoulder_height), span)
        return math.sqrt(span * span - dz * dz) + a.hand

    def _clip(self, p_b: np.ndarray) -> np.ndarray:
        """Pull an unreachable target back onto the reachable horizontal radius."""
        yaw, r, z = self._cylindrical(p_b)
        return self._point(yaw, min(r, self._max_radius(z)), z)

    # -- IK ----------------------------------------------------------------------------
    def solve(self, data: mujoco.MjData, target_b: np.ndarray, pitch: float = 0.0,
              world_fixed: bool = True) -> None:
        """One IK step toward grip target `target_b` (base frame, now) at gripper `pitch`.

        A world-fixed target (the object on its table) stays where it is while the base
        moves on by `lookahead`; a base-fixed one (the held object) moves with the base.
        """
        # Feed the base motion forward: solve where the base will be, not where it was.
        x0, y0, th0 = self._base.pose(data)
        vx, vy, om = self._base.twist(data)
        la = self.settings.lookahead
        x, y, th = x0 + vx * la, y0 + vy * la, th0 + om * la
        self._ik_q[self._ik_qadr] = self.q_cmd
        self.config.update(self._ik_q)

        tx, ty, tz = (float(v) for v in target_b)
        if world_fixed:  # the world point, seen from the base ahead
            c0, s0 = math.cos(th0), math.sin(th0)
            wx, wy = x0 + c0 * tx - s0 * ty - x, y0 + s0 * tx + c0 * ty - y
            c, s = math.cos(th), math.sin(th)
            tx, ty = c * wx + s * wy, -s * wx + c * wy
        mx, my = self.arm.mount_xy
        yaw = math.atan2(ty - my, tx - mx)  # the hand points radially at the target
        # orientation Rz(yaw) Ry(-pitch) in the base frame, as a quaternion (w, x, y, z)
        hz, hy = yaw / 2, -pitch / 2
        cz, sz, cy, sy = math.cos(hz), math.sin(hz), math.cos(hy), math.sin(hy)
        self.frame_task.set_target(mink.SE3(np.array(
            [cz * cy, -sz * sy, cz * sy, sz * cy, tx, ty, tz])))
        try:
            vel = mink.solve_ik(self.config, self._tasks, self.dt, "daqp", damping=IK_DAMPING,
                                limits=self.limits)
        except mink.NoSolutionFound:
            self.ik_failures += 1
            return
        self.q_cmd = np.clip(self.q_cmd + vel[self._ik_dadr] * self.dt, self._q_lo, self._q_hi)

    # -- the object's motion --------------------------------------------------------------
    def _rel_speed(self, data: mujoco.MjData) -> float:
        """Speed of the grip point relative to the object's origin, world frame, m/s."""
        v = self._vel
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_SITE, self._grip, v, 0)
        hand = v[3:].copy()
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_BODY, self._object, v, 0)
        return _norm(hand - v[3:])

    def _predicted_object(self, data: mujoco.MjData) -> np.ndarray:
        """The object's world position after the fingers' closing time, from its measured
        velocity (capped at max_prediction: a knocked object is not chased off the table)."""
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_BODY, self._object,
                                 self._vel, 0)
        shift = self._vel[3:].copy()
        shift[2] = 0.0  # it rests on its support: only horizontal motion carries on
        shift *= (1.0 - self.manip.close_tau) * self.manip.duration
        size = _norm(shift)
        if size > self.settings.max_prediction:
            shift *= self.settings.max_prediction / size
        return data.xpos[self._object] + shift

    # -- frames ------------------------------------------------------------------------
    def _to_base(self, data: mujoco.MjData, p_world: np.ndarray) -> np.ndarray:
        rot = data.xmat[self._base_body].reshape(3, 3)
        return (p_world - data.xpos[self._base_body]) @ rot

    def _forward_base(self, q_arm: np.ndarray) -> np.ndarray:
        """Grip point in the base frame for arm joints q (MuJoCo kinematics, scratch data)."""
        scratch = mujoco.MjData(self.model)
        scratch.qpos[self._qadr] = q_arm
        mujoco.mj_kinematics(self.model, scratch)
        rot = scratch.xmat[self._base_body].reshape(3, 3)
        return rot.T @ (scratch.site_xpos[self._grip] - scratch.xpos[self._base_body])


def servo_ramp_lag(model: mujoco.MjModel, actuators: np.ndarray, qadr: np.ndarray
                   ) -> np.ndarray:
    """Seconds each position servo trails a constant-rate target: at steady rate w the
    servo force kp e balances its damping and the joint's, (kv + damping) w."""
    lag = np.empty(len(actuators))
    for i, (a, q) in enumerate(zip(actuators, qadr, strict=True)):
        joint = int(np.flatnonzero(model.jnt_qposadr == q)[0])
        kp, kv = model.actuator_gainprm[a, 0], -model.actuator_biasprm[a, 2]
        lag[i] = (kv + model.dof_damping[model.jnt_dofadr[joint]]) / kp
    return lag


def _has_body(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


def _norm(v: np.ndarray) -> float:
    return math.sqrt(float(v @ v))
