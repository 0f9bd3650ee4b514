"""A closed-loop ZMP preview walker for the G1 on placo, driven by a Plan.

Why closed loop: placo's pattern generator and kinematics solver produce a kinematic
walk; played back open loop on a simulated robot with realistic contacts it drifts and
falls to the first disturbance. Three feedback paths close the loop on the measured
MuJoCo state every control tick:

1. DCM feedback: the CoM task target is shifted against the measured-minus-planned
   capture point (relative to the stance foot), clipped, so the kinematic CoM leans into
   a push the way an ankle/hip strategy would;
2. feed-forward torques: the planned ZMP splits m*g over the sole corners and placo's
   `get_torques` turns those contact forces into joint torques, so the position servos
   only correct errors instead of holding the robot's weight;
3. footstep replanning: at every single support the measured stance foot is compared
   with the planned one; beyond `replan_threshold` the remaining footsteps are
   re-anchored on it and re-planned at once, so slips and yaw drift never accumulate and
   long walks and turns stay on the plan. Without drift the preview window of
   `preview_steps` footsteps slides every `replan_every` steps (a re-plan is the costly
   part of a tick: 2-3 ms of placo's CoM QP).

The walker knows nothing of the planner but `planner.plan.Plan`: footsteps come from the
plan's timed (x, y, theta) waypoints, one footstep per step period, so the plan's speed v
sets the step length.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
import placo

from models.g1 import PELVIS, SOLE_SITES, TORSO
from models.g1_arm import ARM_POSTURE
from models.g1_params import G1_WALK, G1WalkParams
from planner.plan import Plan

SIDES = ("left", "right")
# placo's results differ in the last bit between two robots built in one process (Eigen's
# SIMD paths depend on heap alignment); the simulation would amplify that chaotically, so
# what crosses from placo into MuJoCo is rounded far below anything physical. A batch
# worker running several seeds in a row then reproduces a fresh process's results.
CTRL_QUANTUM = 1e-9      # rad
TORQUE_QUANTUM = 1e-7    # N m
QPOS_QUANTUM = 1e-12
FEEDBACK_PATHS = ("dcm", "torques", "reanchor")
REACH_POSTURE_WEIGHT = 1e-3   # a reaching arm's posture task, against 1.0 for its hand task
_PLACO_SIDE = {"left": placo.HumanoidRobot_Side.left, "right": placo.HumanoidRobot_Side.right}


class PlanNotWalkable(ValueError):
    """The plan asks for more speed, acceleration or turn than the walker can follow."""


def check_walkable(plan: Plan, params: G1WalkParams = G1_WALK, tolerance: float = 1.05) -> None:
    """Refuse a plan the walker cannot follow, before any simulation.

    Speeds are measured from the waypoints themselves (not only the v column), because
    footsteps are placed from the timed poses: a plan that moves faster than it claims
    would still ask for over-long steps.
    """
    if not plan.found or len(plan) < 2:
        raise PlanNotWalkable("the plan is empty: nothing to walk")
    dt = np.diff(plan.t)
    if np.any(dt <= 0):
        raise PlanNotWalkable("plan times must increase strictly")
    dist = np.hypot(np.diff(plan.x), np.diff(plan.y))
    speed = dist / dt
    dtheta = np.abs((np.diff(plan.theta) + np.pi) % (2 * np.pi) - np.pi)
    turn = dtheta / dt
    worst_v = float(max(speed.max(), np.abs(plan.v).max()))
    if worst_v > params.max_speed * tolerance:
        i = int(np.argmax(speed))
        raise PlanNotWalkable(
            f"plan too fast for the G1 walker: {worst_v:.3f} m/s (near t={plan.t[i]:.2f} s) "
            f"exceeds max_speed {params.max_speed:.3f} m/s")
    if float(turn.max()) > params.max_turn_rate * tolerance:
        i = int(np.argmax(turn))
        raise PlanNotWalkable(
            f"plan turns too fast for the G1 walker: {turn[i]:.3f} rad/s at t={plan.t[i]:.2f} s "
            f"exceeds max_turn_rate {params.max_turn_rate:.3f} rad/s")
    if params.min_turn_radius > 0:
        moving = dtheta > 1e-3
        if np.any(moving):
            radius = dist[moving] / dtheta[moving]
            if float(radius.min()) < params.min_turn_radius / tolerance:
                raise PlanNotWalkable(
                    f"plan turns too tightly: radius {radius.min():.3f} m is below "
                    f"min_turn_radius {params.min_turn_radius:.3f} m")
    # acceleration along the path, from the waypoint speeds smoothed over one step period
    window = max(1, int(round(params.step_period / float(np.median(dt)))))
    if speed.size > window:
        kernel = np.ones(window) / window
        smooth = np.convolve(speed, kernel, mode="valid")
        tc = np.convolve(plan.t[:-1] + dt / 2, kernel, mode="valid")
        accel = np.abs(np.diff(smooth) / np.diff(tc))
        if float(accel.max()) > params.max_accel * tolerance:
            i = int(np.argmax(accel))
            raise PlanNotWalkable(
                f"plan accelerates too hard for the G1 walker: {accel[i]:.3f} m/s^2 at "
                f"t={tc[i]:.2f} s exceeds max_accel {params.max_accel:.3f} m/s^2")


def _frame(x: float, y: float, yaw: float) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = x, y
    return T


def _flat(T: np.ndarray) -> np.ndarray:
    """Yaw and xy of a 4x4 pose, on the floor."""
    return _frame(T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0]))


def _yaw(T: np.ndarray) -> float:
    return math.atan2(T[1, 0], T[0, 0])


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class Footstep:
    """One planned foot placement in the world (MuJoCo) frame; xy is the sole centre."""

    side: str
    x: float
    y: float
    yaw: float

    def frame(self) -> np.ndarray:
        return _frame(self.x, self.y, self.yaw)


def plan_footsteps(plan: Plan, params: G1WalkParams, first_swing: str,
                   body_to_foot: dict[str, np.ndarray]) -> list[Footstep]:
    """Footsteps along the plan, one per step period, timed like placo's supports.

    Footstep k >= 2 is the stance foot of the k-th single support; it is placed under the
    plan's pose at the middle of that stance, so the step length is v * step_period.
    `body_to_foot[side]` is the sole centre in the pelvis' floor frame. The list ends with
    both feet squared up under the plan's final pose.
    """
    t0 = float(plan.t[0])
    period, t_ss = params.step_period, params.single_support_duration
    t_se = params.startend_double_support_duration
    sides = [first_swing, _other(first_swing)]

    def place(side: str, ref_t: float) -> Footstep:
        r = plan.at(ref_t)
        T = _frame(r.x, r.y, r.theta) @ _frame(*body_to_foot[side][:2], 0.0)
        return Footstep(side, T[0, 3], T[1, 3], r.theta)

    steps = [place(sides[0], t0), place(sides[1], t0)]
    k = 2
    end = float(plan.t[-1])
    while True:
        # stance of footstep k: from landing (+ double support) to the next landing
        t_mid = t_se + (k - 1) * period + t_ss / 2
        side = sides[k % 2]
        ref_t = min(t0 + t_mid, end)
        steps.append(clip_step(steps[-1], place(side, ref_t), params))
        k += 1
        if t0 + t_mid >= end:
            break
    steps.append(clip_step(steps[-1], place(sides[k % 2], end), params))  # square up
    return steps


def clip_step(prev: Footstep, want: Footstep, params: G1WalkParams) -> Footstep:
    """`want` moved, if needed, to within one (catch-up) step of the previous footstep.

    Limits are in the previous foot's frame: forward/backward reach and turn up to
    `step_catchup` times the nominal step, and a lateral distance that never lets the feet
    cross or straddle wider than the legs allow.
    """
    rel = np.linalg.inv(prev.frame()) @ want.frame()
    reach = params.step_catchup * params.max_step_length
    turn = params.step_catchup * params.max_step_turn
    out = 1.0 if want.side == "left" else -1.0
    dx = float(np.clip(rel[0, 3], -reach, reach))
    spacing = params.feet_spacing
    lateral = float(np.clip(out * rel[1, 3], spacing - 0.06, spacing + 0.10))
    dyaw = float(np.clip(_yaw(rel), -turn, turn))
    T = prev.frame() @ _frame(dx, out * lateral, dyaw)
    return Footstep(want.side, float(T[0, 3]), float(T[1, 3]), _yaw(T))


def _other(side: str) -> str:
    return "right" if side == "left" else "left"


class ZmpWalker:
    """placo walk pattern generator + kinematics solver, closed on a MuJoCo state.

    Call `start(plan)` once with the robot standing (see `initial_qpos`), then `control(t)`
    every `params.control_dt` seconds of simulated time before stepping the physics.
    `closed_loop=False` plays the same kinematic walk back with no feedback at all (no
    DCM feedback, no feed-forward torques, footsteps never re-anchored on the measured
    feet; the preview window still slides along the plan): the baseline the push test
    compares with. `feedback` switches the three paths one by one (see `FEEDBACK_PATHS`),
    for ablations; closed_loop=False means none of them.

    While walking, the waist and both arms hold their posture rigidly (masked out of the
    QP). Arms are pluggable: `set_hand_target` brings an arm into the QP with a hand
    position task (`clear_hand_target` gives it a soft posture task to return with), and
    every callable in `task_hooks` is called as
    `hook(walker, t)` each tick before the solve, to update or add solver tasks (the
    reaching-while-walking controller of a later issue plugs in there).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: placo.HumanoidRobot,
                 params: G1WalkParams = G1_WALK, closed_loop: bool = True,
                 feedback: tuple[str, ...] | None = None):
        self.model, self.data, self.robot, self.p = model, data, robot, params
        if feedback is None:
            feedback = FEEDBACK_PATHS if closed_loop else ()
        unknown = set(feedback) - set(FEEDBACK_PATHS)
        if unknown:
            raise ValueError(f"unknown feedback paths {sorted(unknown)}; "
                             f"choose from {FEEDBACK_PATHS}")
        self.feedback = frozenset(feedback)
        self.closed_loop = bool(self.feedback)
        self.hp = self._humanoid_parameters(params)
        self.omega = params.omega
        self.joint_names = list(robot.joint_names())
        self._qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in self.joint_names])
        self._sole_site = {s: model.site(SOLE_SITES[s]).id for s in SIDES}
        self._sole_pos = {s: data.site_xpos[i] for s, i in self._sole_site.items()}  # views
        self._sole_rot = {s: data.site_xmat[i] for s, i in self._sole_site.items()}
        self._pelvis = model.body(PELVIS).id
        self._torso = model.body(TORSO).id
        self._mass = float(model.body_subtreemass[self._pelvis])
        self.hand_tasks: dict[str, object] = {}
        self._hand_weights: dict[str, float] = {}
        self.task_hooks: list[Callable[[ZmpWalker, float], None]] = []
        self.plan: Plan | None = None
        self.trajectory = None
        self.t_walk = 0.0
        self.D = np.eye(4)          # MuJoCo world -> placo world
        self.replans = 0
        self.drift_corrections = 0
        # placo's state.q entries of the joints, and the MuJoCo actuators and dofs they drive
        self._q_index = _index([robot.get_joint_offset(n) for n in self.joint_names])
        self._act_index = _index([model.actuator(n).id for n in self.joint_names])
        self._dof_index = _index([model.jnt_dofadr[model.joint(n).id] for n in self.joint_names])
        self._ctrl, self._qfrc = data.ctrl, data.qfrc_applied  # views: data never moves
        self._zero_acc = np.zeros(len(self.joint_names))
        self._last_tick: tuple | None = None

    # ------------------------------------------------------------------ setup
    @staticmethod
    def _humanoid_parameters(p: G1WalkParams) -> placo.HumanoidParameters:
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
        hp.walk_max_dx_forward = p.max_step_length
        hp.walk_max_dtheta = p.max_step_turn
        return hp

    def initial_qpos(self, x: float, y: float, theta: float) -> np.ndarray:
        """Bring placo to its initial walking pose at (x, y, theta); return MuJoCo's qpos.

        The pose is solved twice: once to learn where the pelvis sits over the feet, once
        with the feet moved so that the pelvis lands exactly on the requested pose.
        """
        robot, p = self.robot, self.p
        hip, knee, ankle = p.crouch
        offset = np.zeros(2)
        for _ in range(2):
            robot.reset()
            for side in SIDES:
                robot.set_joint(f"{side}_hip_pitch_joint", hip)
                robot.set_joint(f"{side}_knee_joint", knee)
                robot.set_joint(f"{side}_ankle_pitch_joint", ankle)
            robot.update_kinematics()
            self._make_solver()
            T_body = _frame(x, y, theta) @ _frame(-offset[0], -offset[1], 0.0)
            T_left = T_body @ _frame(0.0, p.feet_spacing / 2, 0.0)
            self.tasks.reach_initial_pose(T_left, p.feet_spacing, p.com_height, p.trunk_pitch)
            robot.update_kinematics()
            T_pelvis = robot.get_T_world_frame("trunk")
            rel = np.linalg.inv(T_body) @ T_pelvis
            offset = offset + rel[:2, 3]
        self._hold_upper_body()
        # body_to_foot: sole centres in the pelvis floor frame
        T_pf = _flat(robot.get_T_world_frame("trunk"))
        self.body_to_foot = {
            s: (np.linalg.inv(T_pf) @ _flat(robot.get_T_world_frame(f"{s}_foot")))[:3, 3]
            for s in SIDES}
        return _quantize(self._mujoco_qpos(), QPOS_QUANTUM)

    def _make_solver(self) -> None:
        robot, p = self.robot, self.p
        solver = placo.KinematicsSolver(robot)
        solver.enable_velocity_limits(True)
        solver.dt = p.control_dt
        tasks = placo.WalkTasks()
        tasks.initialize_tasks(solver, robot)
        posture = {n: robot.get_joint(n) for n in self.joint_names
                   if "hip" not in n and "knee" not in n and "ankle" not in n}
        posture.update(self._arm_posture())
        self._posture_targets = {
            group: {n: q for n, q in posture.items() if n.startswith(group)}
            for group in ("waist", "left", "right")}
        self.solver, self.tasks = solver, tasks
        self.posture_tasks = {g: self._add_posture(g) for g in self._posture_targets}
        self.hand_tasks = {}
        self._masked: set[str] = set()

    def _hold_upper_body(self) -> None:
        """Walking mode: the waist and arms hold their posture rigidly. Masked DoFs leave
        the QP (the solve takes half the time); an arm is unmasked when it reaches out.
        (After reach_initial_pose only: placo 0.10 moves masked joints inside it.)"""
        for group in list(self.posture_tasks):
            self.solver.remove_task(self.posture_tasks.pop(group))
        for group, targets in self._posture_targets.items():
            for name, q in targets.items():
                self.robot.set_joint(name, q)
                self.solver.mask_dof(name)
            self._masked.add(group)
        self.robot.update_kinematics()

    def _add_posture(self, group: str, weight: float = 1.0):
        """A soft joint task holding one group (waist, left arm, right arm) at its posture."""
        task = self.solver.add_joints_task()
        task.set_joints(self._posture_targets[group])
        task.configure(f"posture_{group}", "soft", weight)
        return task

    @staticmethod
    def _arm_posture() -> dict[str, float]:
        """Arms hanging slightly forward and out, clear of the hips while walking: the
        posture defined once in models/g1_arm.py, which the planner's arm model stows to."""
        return dict(ARM_POSTURE)

    def _mujoco_qpos(self) -> np.ndarray:
        q = self.model.qpos0.copy()
        pq = self.robot.state.q
        q[:3] = pq[:3]
        qx, qy, qz, qw = pq[3:7]
        q[3:7] = [qw, qx, qy, qz]
        for i, n in enumerate(self.joint_names):
            q[self._qadr[i]] = self.robot.get_joint(n)
        return q

    # ------------------------------------------------------------------ planning
    def start(self, plan: Plan, t_start: float = 0.0) -> None:
        """Plan the footsteps along `plan` and the first CoM preview window."""
        self.plan = plan
        self.t_walk = t_start
        first_swing = "right" if self._turns_right(plan) else "left"
        self.footsteps = plan_footsteps(plan, self.p, first_swing, self.body_to_foot)
        self.D = np.eye(4)
        self._replanned_support = None
        self._quiet_until = -math.inf   # trajectory time before which no replan can be due
        self._support_side: str | None = None  # what placo's robot was last told
        self._support_cache: tuple | None = None
        self._steps_since_replan = 0
        feet = [self._current_foot(self.footsteps[0].side),
                self._current_foot(self.footsteps[1].side)]
        self.step_index = 0   # index (in self.footsteps) of the current stance foot
        supports = self._supports(feet, 2, t_start=0.0, start=True)
        self.walk = placo.WalkPatternGenerator(self.robot, self.hp)
        self.trajectory = self.walk.plan(supports, self.robot.com_world(), 0.0)

    @staticmethod
    def _turns_right(plan: Plan) -> bool:
        """Step first with the foot on the side of the first turn, which opens the stance."""
        head = plan.theta[: max(2, len(plan) // 4)]
        return float(head[-1] - head[0]) < -1e-3

    def _current_foot(self, side: str) -> placo.Footstep:
        """A footstep exactly where placo's model has that foot now."""
        step = placo.Footstep(self.p.foot_width, self.p.foot_length)
        step.side = _PLACO_SIDE[side]
        step.frame = _flat(self.robot.get_T_world_frame(f"{side}_foot"))
        return step

    def _supports(self, feet: list, next_index: int, t_start: float, start: bool,
                  stance: Footstep | None = None, coarse: bool = True):
        """Supports for `feet` (placo footsteps) plus the preview window after them.

        When replanning, `stance` is the current stance foot in placo's frame: every new
        footstep is clipped to one catch-up step from the one before, so a re-anchoring
        after a slip or a push never asks for a leap.

        `coarse`: the supports from the single support where the next re-plan will happen
        on are never executed as planned here (they are re-planned when the first of them
        starts), so their LIPM gets `far_preview_coarsening` times fewer timesteps over
        the same duration (placo: elapsed_ratio 1 - 1/k, time_ratio k). The CoM QP is
        cubic in its timesteps: a re-plan costs about half.
        """
        last = len(self.footsteps)
        stop = min(last, next_index + self.p.preview_steps)
        footsteps = placo.Footsteps()
        for f in feet:
            footsteps.append(f)
        prev = stance
        for k in range(next_index, stop):
            T = self.D @ self.footsteps[k].frame()
            want = Footstep(self.footsteps[k].side, float(T[0, 3]), float(T[1, 3]), _yaw(T))
            if prev is not None:
                want = clip_step(prev, want, self.p)
                prev = want
            footsteps.append(self._to_placo(want))
        self._final_window = stop == last
        # the window always closes with an end double support: placo needs a support after
        # every single support, and a stop 3 s ahead barely moves today's CoM (exp(-omega t))
        supports = placo.FootstepsPlanner.make_supports(footsteps, t_start, start, True, True)
        k = self.p.far_preview_coarsening
        if coarse and k > 1 and stance is not None and not self._final_window:
            # supports alternate single, double: [stance, ds, ss, ds, ss, ...]
            for i in range(2 * self.p.replan_every, len(supports)):
                supports[i].elapsed_ratio = 1.0 - 1.0 / k
                supports[i].time_ratio = float(k)
        return supports

    def _to_placo(self, fs: Footstep) -> placo.Footstep:
        step = placo.Footstep(self.p.foot_width, self.p.foot_length)
        step.side = _PLACO_SIDE[fs.side]
        step.frame = fs.frame()
        return step

    def _maybe_replan(self, tau: float) -> None:
        """At the start of each single support: re-anchor and extend the footsteps.

        Closed loop, this is also where drift is corrected: D (MuJoCo -> placo world) is
        re-estimated from the measured stance sole, so the next footsteps land where the
        plan wants them in the real world, whatever the slips so far.
        """
        if tau < self._quiet_until:  # still in a support already handled
            return
        traj = self.trajectory
        if traj.support_is_both(tau):
            self._quiet_until = traj.get_part_t_end(tau)
            return
        if not self.walk.can_replan_supports(traj, tau):
            return
        support = traj.get_support(tau)
        key = round(support.t_start, 4)
        if key == self._replanned_support:
            self._quiet_until = traj.get_part_t_end(tau)
            return
        self._replanned_support = key
        stance_side = self._side(support.side())
        # the current stance is the next footstep of the stance's side
        self.step_index += 1
        while (self.step_index < len(self.footsteps)
               and self.footsteps[self.step_index].side != stance_side):
            self.step_index += 1
        P = _flat(support.footstep_frame(_PLACO_SIDE[stance_side]))
        corrected = False
        if "reanchor" in self.feedback:
            M = _flat(self._site_pose(self._sole_site[stance_side]))
            D_new = P @ np.linalg.inv(M)
            dpos = np.linalg.norm(D_new[:2, 3] - self.D[:2, 3])
            dyaw = abs(_wrap(_yaw(D_new) - _yaw(self.D)))
            if dpos > self.p.replan_threshold or dyaw > math.radians(2.0):
                self.D = D_new
                self.drift_corrections += 1
                corrected = True
        # The window slides every `replan_every` steps (it keeps at least
        # preview_steps - replan_every + 1 steps ahead); a drift correction re-plans now.
        self._steps_since_replan += 1
        if corrected or self._steps_since_replan >= self.p.replan_every:
            self._steps_since_replan = 0
            self._replan(tau, support, stance_side, P)

    def _replan(self, tau: float, support, stance_side: str, P: np.ndarray) -> bool:
        """Replace the trajectory from tau on: same CoM state, new footsteps after P."""
        nxt = self.step_index + 1
        if nxt >= len(self.footsteps):
            return False
        traj = self.trajectory
        stance = Footstep(stance_side, float(P[0, 3]), float(P[1, 3]), _yaw(P))
        dur = self.walk.support_default_duration(support) * support.time_ratio
        elapsed = tau - max(traj.t_start, support.t_start)
        # the rest of the current support, at full resolution (time_ratio 1) whatever
        # the resolution it was planned at
        remaining = 1.0 - support.elapsed_ratio - elapsed / dur
        for coarse in (True, False):  # a failed coarse plan is retried at full resolution
            supports = self._supports([self._to_placo(stance)], nxt, t_start=support.t_start,
                                      start=False, stance=stance, coarse=coarse)
            supports[0].elapsed_ratio = 1.0 - remaining * support.time_ratio
            supports[0].time_ratio = 1.0
            new = self.walk.replan(supports, traj, tau)
            if getattr(new, "replan_success", True):
                break
        else:
            return False
        self.trajectory = new
        self.replans += 1
        return True

    # ------------------------------------------------------------------ arms hook
    def set_hand_target(self, side: str, position: np.ndarray, weight: float = 1.0) -> None:
        """Ask the solver to bring a hand to a world (MuJoCo frame) position while walking.

        The hook a reaching/grasping controller uses: that arm's posture task drops to
        `REACH_POSTURE_WEIGHT` (it only resolves the 7-DoF arm's redundancy: elbow down, wrist
        straight) and a soft position task on the hand frame takes over. The feet, CoM and
        trunk tasks keep the legs walking; the same QP shifts the CoM against the arm.
        """
        target = (self.D @ np.append(np.asarray(position, float), 1.0))[:3]
        task = self.hand_tasks.get(side)
        if task is None:
            if side in self._masked:
                for name in self._posture_targets[side]:
                    self.solver.unmask_dof(name)
                self._masked.discard(side)
            posture = self.posture_tasks.pop(side, None)
            if posture is not None:
                self.solver.remove_task(posture)
            self.posture_tasks[side] = self._add_posture(side, REACH_POSTURE_WEIGHT)
            task = self.solver.add_position_task(f"{side}_hand", target)
            task.configure(f"{side}_hand", "soft", weight)
            self.hand_tasks[side] = task
            self._hand_weights[side] = weight
        elif self._hand_weights.get(side) != weight:
            task.configure(f"{side}_hand", "soft", weight)
            self._hand_weights[side] = weight
        task.target_world = target

    def clear_hand_target(self, side: str) -> None:
        """Drop the hand task and give the arm back to its posture (a soft task: the arm
        stays in the QP, it has to travel back)."""
        task = self.hand_tasks.pop(side, None)
        if task is not None:
            self.solver.remove_task(task)
            self.solver.remove_task(self.posture_tasks.pop(side))
            self.posture_tasks[side] = self._add_posture(side)

    # ------------------------------------------------------------------ control tick
    def control(self, t: float) -> None:
        """One control tick at simulated time t: replan, feedback, IK, actuator targets.

        Every trajectory query is made once per tick and planar frames are handled as
        (x, y, yaw) floats: a tick runs 100 times per simulated second, next to five
        physics steps that cost about as much as the whole tick may.
        """
        tau = min(max(t - self.t_walk, 0.0), self.trajectory.t_end - 1e-6)
        self._maybe_replan(tau)
        traj = self.trajectory
        self.tasks.update_tasks_from_trajectory(traj, tau)
        side, feet = self._support(traj, tau)
        com_task = self.tasks.com_task
        com_ref = np.array(com_task.target_world)  # just set from the trajectory
        com_m, vel_m = self.measured_com()
        shift = (0.0, 0.0)
        if "dcm" in self.feedback:
            shift = self._dcm_feedback(traj, tau, feet, side, com_ref, com_m, vel_m)
            com_task.target_world = com_ref + (shift[0], shift[1], 0.0)
        for hook in self.task_hooks:
            hook(self, t)
        self.solver.solve(True)  # the kinematics are current since the last tick's update
        if side is not None and side != self._support_side:
            # once per single support: the stance foot task already holds it on the floor
            # tick by tick (re-flooring every tick moved the walk by 1e-7 m in 24 s)
            self.robot.update_support_side(side)
            self.robot.ensure_on_floor()
            self._support_side = side
        self.robot.update_kinematics()
        ctrl, qfrc = self._ctrl, self._qfrc
        ctrl[self._act_index] = _quantize(self.robot.state.q[self._q_index], CTRL_QUANTUM)
        # the LIPM's ZMP, c - c''/omega^2 (what get_p_world_ZMP returns, at a third of its cost)
        ax, ay, _ = traj.get_a_world_CoM(tau).tolist()
        w2 = self.omega * self.omega
        zmp = (float(com_ref[0]) - ax / w2, float(com_ref[1]) - ay / w2)
        if "torques" in self.feedback:
            qfrc[self._dof_index] = _quantize(self._feedforward(zmp, feet), TORQUE_QUANTUM)
        else:
            qfrc[:] = 0.0
        self._last_tick = (tau, 0 if side is None else 1 + SIDES.index(side), com_ref, zmp,
                           shift, com_m, vel_m)

    def _support(self, traj, tau: float
                 ) -> tuple[str | None, dict[str, tuple[float, float, float]]]:
        """The support side (None: both feet) and the planned (x, y, yaw) of the feet
        carrying the robot. Both hold for a whole trajectory part (a support foot does
        not move in the plan), so they are read once per part."""
        cache = self._support_cache
        if cache is not None and cache[0] is traj and cache[1] <= tau < cache[2]:
            return cache[3], cache[4]
        if traj.support_is_both(tau):
            side = None
            feet = {"left": _planar(traj.get_T_world_left(tau)),
                    "right": _planar(traj.get_T_world_right(tau))}
        else:
            side = "left" if traj.support_side(tau) == _PLACO_SIDE["left"] else "right"
            feet = {side: _planar(traj.get_T_world_left(tau) if side == "left"
                                  else traj.get_T_world_right(tau))}
        self._support_cache = (traj, traj.get_part_t_start(tau), traj.get_part_t_end(tau),
                               side, feet)
        return side, feet

    @staticmethod
    def _side(side) -> str:
        return "left" if str(side).endswith("left") else "right"

    def _measured_sole(self, side: str) -> tuple[float, float, float]:
        x, y, _ = self._sole_pos[side].tolist()
        c, s = self._sole_rot[side][[0, 3]].tolist()
        return x, y, math.atan2(s, c)

    def _dcm_feedback(self, traj, tau: float, feet: dict[str, tuple[float, float, float]],
                      side: str | None, com_p: np.ndarray, com_m: np.ndarray,
                      vel_m: np.ndarray) -> tuple[float, float]:
        """CoM target shift against the capture-point error, both relative to the stance
        (the mid-foot frame in double support): planned in placo's frame, measured in
        MuJoCo's, so drift between the two worlds is not mistaken for a fall."""
        if side is None:
            P = _mean_planar(feet["left"], feet["right"])
            M = _mean_planar(*(self._measured_sole(s) for s in SIDES))
        else:
            P, M = feet[side], self._measured_sole(side)
        w = 1.0 / self.omega
        cm, vm = com_m.tolist(), vel_m.tolist()
        cp, vp = com_p.tolist(), traj.get_v_world_CoM(tau).tolist()
        # capture points (CoM + velocity / omega) relative to the stance, in its axes
        mx, my = _to_local(M, cm[0] + vm[0] * w - M[0], cm[1] + vm[1] * w - M[1])
        px, py = _to_local(P, cp[0] + vp[0] * w - P[0], cp[1] + vp[1] * w - P[1])
        sx, sy = -self.p.dcm_gain * (mx - px), -self.p.dcm_gain * (my - py)
        n = math.hypot(sx, sy)
        if n > self.p.dcm_clip:
            sx, sy = sx * self.p.dcm_clip / n, sy * self.p.dcm_clip / n
        c, s = math.cos(P[2]), math.sin(P[2])
        return c * sx - s * sy, s * sx + c * sy

    def _feedforward(self, zmp: tuple[float, float], feet: dict[str, tuple[float, float, float]]
                     ) -> np.ndarray:
        """Joint torques holding the planned contact forces (ZMP split over the corners)."""
        weight = self._mass * 9.81
        zx, zy = zmp
        if len(feet) == 2:
            (ax, ay, _), (bx, by, _) = feet["left"], feet["right"]
            abx, aby = bx - ax, by - ay
            s = ((zx - ax) * abx + (zy - ay) * aby) / max(abx * abx + aby * aby, 1e-9)
            s = min(1.0, max(0.0, s))
            shares = (("left", 1.0 - s), ("right", s))
        else:
            shares = ((next(iter(feet)), 1.0),)
        forces = [0.0] * 8
        hx, hy = self.p.foot_length / 2, self.p.foot_width / 2
        for side, share in shares:
            if share <= 0:
                continue
            foot = feet[side]
            lx, ly = _to_local(foot, zx - foot[0], zy - foot[1])
            u = min(1.0, max(0.0, (lx + hx) / (2 * hx)))   # 0 heel .. 1 toe
            v = min(1.0, max(0.0, (ly + hy) / (2 * hy)))   # 0 right .. 1 left
            base = 0 if side == "left" else 4
            f = share * weight
            forces[base:base + 4] = (f * u * v, f * u * (1 - v), f * (1 - u) * (1 - v),
                                     f * (1 - u) * v)
        tau_ff = np.asarray(self.robot.get_torques(self._zero_acc, np.array(forces), False))
        return tau_ff[-len(self.joint_names):]

    # ------------------------------------------------------------------ measurements
    def _site_pose(self, site: int) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[site].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[site]
        return T

    def measured_com(self) -> tuple[np.ndarray, np.ndarray]:
        """Whole-body CoM position and velocity from the simulation."""
        mujoco.mj_subtreeVel(self.model, self.data)
        return (self.data.subtree_com[self._pelvis].copy(),
                self.data.subtree_linvel[self._pelvis].copy())

    def fallen(self, tilt: float | None = None) -> bool:
        """Pelvis too low or trunk tilted too far (pass `tilt` if already measured)."""
        z = float(self.data.xpos[self._pelvis][2])
        tilt = self.tilt() if tilt is None else tilt
        return z < self.p.fall_pelvis_height or tilt > self.p.fall_tilt

    def tilt(self) -> float:
        cos_tilt = float(self.data.xmat[self._torso][8])  # the trunk z axis' world z
        return math.acos(min(1.0, max(-1.0, cos_tilt)))

    def finished(self, t: float) -> bool:
        return (self.trajectory is not None and self._final_window
                and t - self.t_walk >= self.trajectory.t_end)

    def support_code(self, t: float) -> int:
        """0: double support, 1: left foot stance, 2: right foot stance."""
        tau = float(np.clip(t - self.t_walk, 0.0, self.trajectory.t_end - 1e-6))
        if self.trajectory.support_is_both(tau):
            return 0
        return 1 if self._side(self.trajectory.support_side(tau)) == "left" else 2

    @property
    def telemetry(self) -> dict[str, float]:
        """The last tick's CoM, ZMP and DCM against the plan, in the MuJoCo world (built on
        demand: a recording asks for it at 50 Hz, the tick runs at 100 Hz)."""
        if self._last_tick is None:
            return {}
        tau, support, com_ref, zmp, shift, com_m, vel_m = self._last_tick
        Dinv = np.linalg.inv(self.D)
        ref_w = (Dinv @ np.append(com_ref, 1.0))[:2]
        zmp_w = (Dinv @ np.array([zmp[0], zmp[1], 0.0, 1.0]))[:2]
        dcm = com_m[:2] + vel_m[:2] / self.omega
        return {
            "com_x": float(com_m[0]), "com_y": float(com_m[1]),
            "com_planned_x": float(ref_w[0]), "com_planned_y": float(ref_w[1]),
            "zmp_planned_x": float(zmp_w[0]), "zmp_planned_y": float(zmp_w[1]),
            "dcm_x": float(dcm[0]), "dcm_y": float(dcm[1]),
            "support": float(support),
            "com_tracking_error": float(np.linalg.norm(com_m[:2] - ref_w)),
            "dcm_shift": float(math.hypot(*shift)),
        }


def _index(indices) -> slice | np.ndarray:
    """A slice where the indices are consecutive (numpy copies less), else the array."""
    idx = [int(i) for i in indices]
    if idx == list(range(idx[0], idx[0] + len(idx))):
        return slice(idx[0], idx[0] + len(idx))
    return np.array(idx)


def _quantize(x: np.ndarray, quantum: float) -> np.ndarray:
    out = np.divide(x, quantum)
    np.rint(out, out=out)
    out *= quantum
    return out


def _planar(T: np.ndarray) -> tuple[float, float, float]:
    """(x, y, yaw) of a 4x4 pose on the floor."""
    return float(T[0, 3]), float(T[1, 3]), math.atan2(T[1, 0], T[0, 0])


def _mean_planar(a: tuple[float, float, float], b: tuple[float, float, float]
                 ) -> tuple[float, float, float]:
    return (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), a[2] + 0.5 * _wrap(b[2] - a[2]))


def _to_local(frame: tuple[float, float, float], dx: float, dy: float) -> tuple[float, float]:
    """A world-frame vector (dx, dy) in the axes of planar `frame`."""
    c, s = math.cos(frame[2]), math.sin(frame[2])
    return c * dx + s * dy, -s * dx + c * dy
