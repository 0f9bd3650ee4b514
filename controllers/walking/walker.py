"""A closed-loop ZMP preview walker for the G1 on placo, driven by a Plan.

Why closed loop: placo's pattern generator and kinematics solver produce a kinematic
walk; played back open loop on a simulated robot with realistic contacts it drifts and
falls to the first disturbance. Three feedback paths close the loop on the measured
MuJoCo state every control tick:

1. DCM feedback: the CoM task target is shifted against the measured-minus-planned
   capture point (relative to the stance foot), clipped (`feedback.dcm_shift`);
2. feed-forward torques: the planned ZMP splits m*g over the sole corners
   (`feedback.corner_forces`) and placo's `get_torques` turns those contact forces into
   joint torques, so the position servos only correct errors instead of holding the
   robot's weight;
3. footstep re-anchoring: at every single support the footsteps are re-anchored on the
   measured stance foot (`D` re-estimated from it), so the small touchdown errors of
   every step (the G1's swing foot lands some 5 mm ahead of placo's) never add up, and
   long walks, turns and stepping in place stay on the plan; a stance that had drifted
   beyond `replan_threshold` from where the last estimate put it re-plans at once.
   Otherwise the preview window of `preview_steps` footsteps slides every
   `replan_every` steps, since a re-plan is the costly part of a tick
   (`replan.ReplanSchedule`);
4. step timing: a push toward the stance foot in single support (the capture point's
   error toward that sole's outer side beyond `push_hold_threshold`) re-plans at once
   with the coming double support stretched, so the pushed foot is lifted only once the
   capture point is back (`step_timing.DoubleSupportHold`); a push away from it moves
   the next footstep sideways from the LIPM's predicted capture point at touchdown
   (`step_adjustment.CaptureStep`, the "stepping" path).

The walker knows nothing of the planner but `planner.plan.Plan`: footsteps come from the
plan's timed (x, y, theta) waypoints (`footsteps.plan_footsteps`).

A new plan (online replanning, sim/robots/humanoid_replan.py) is walked from a
standstill: `stop` brings the gait to an end double support through the re-anchoring
path above (the next single support re-plans with the other foot squaring up beside
the stance), and `switch_plan` then starts a new walk whose first footsteps are where
the feet stand and whose CoM trajectory starts from the current one, so no reference
jumps.

Two clocks: `t` is the simulation's time; `walk_time` is the walk trajectory's own
clock, `t - t_walk` clamped to the trajectory.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
import placo

from controllers.walking.body import SIDES, MeasuredBody
from controllers.walking.feedback import corner_forces, dcm_error, dcm_shift, lipm_zmp
from controllers.walking.footsteps import (
    Footstep,
    first_swing_side,
    other_side,
    plan_footsteps,
    preview_window,
    square_up,
)
from controllers.walking.placo_bridge import (
    PLACO_SIDE,
    JointMap,
    foot_as_placed,
    humanoid_parameters,
    make_supports,
    side_name,
    to_placo,
)
from controllers.walking.planar import Planar, flat, mean_planar, planar, wrap, yaw_of
from controllers.walking.replan import Replan, ReplanSchedule
from controllers.walking.standing import stand
from controllers.walking.step_adjustment import CaptureStep
from controllers.walking.step_timing import DoubleSupportHold
from controllers.walking.telemetry import Tick, telemetry
from controllers.walking.upper_body import UpperBody
from models.g1_params import G1_WALK, G1WalkParams
from planner.plan import Plan

FEEDBACK_PATHS = ("dcm", "torques", "reanchor", "timing", "stepping")
GRAVITY = 9.81
MAX_YAW_DRIFT = math.radians(2.0)   # a stance turned further from the plan is re-anchored


@dataclass(frozen=True)
class _SupportPart:
    """The support of one trajectory part: it holds from t_start to t_end (a support foot
    does not move in the plan), so it is read once per part."""

    trajectory: object
    t_start: float
    t_end: float
    side: str | None                # None: both feet
    feet: dict[str, Planar]         # planned (x, y, yaw) of the feet carrying the robot


class ZmpWalker:
    """placo walk pattern generator + kinematics solver, closed on a MuJoCo state.

    Call `initial_qpos` once to stand the robot, `start(plan)` once, then `control(t)`
    every `params.control_dt` seconds of simulated time before stepping the physics.
    `closed_loop=False` plays the same kinematic walk back with no feedback at all (no
    DCM feedback, no feed-forward torques, footsteps never re-anchored on the measured
    feet; the preview window still slides along the plan): the baseline the push test
    compares with. `feedback` switches the paths one by one (see `FEEDBACK_PATHS`),
    for ablations; closed_loop=False means none of them.

    While walking, the waist and both arms hold their posture rigidly (`upper_body`).
    Arms are pluggable: `set_hand_target` brings an arm into the QP with a hand position
    task (`clear_hand_target` gives it back its posture), and every callable in
    `task_hooks` is called as `hook(walker, t)` each tick before the solve, to update or
    add solver tasks (controllers/humanoid_arm.py reaches and grasps there).

    `D` is the transform from MuJoCo's world to placo's, re-estimated when the stance
    foot is re-anchored.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: placo.HumanoidRobot,
                 params: G1WalkParams = G1_WALK, closed_loop: bool = True,
                 feedback: tuple[str, ...] | None = None):
        if feedback is None:
            feedback = FEEDBACK_PATHS if closed_loop else ()
        unknown = set(feedback) - set(FEEDBACK_PATHS)
        if unknown:
            raise ValueError(f"unknown feedback paths {sorted(unknown)}; "
                             f"choose from {FEEDBACK_PATHS}")
        self.model, self.data, self.robot, self.params = model, data, robot, params
        self.feedback = frozenset(feedback)
        self.closed_loop = bool(self.feedback)
        self.omega = params.omega
        self.body = MeasuredBody(model, data, params)
        self.task_hooks: list[Callable[[ZmpWalker, float], None]] = []
        # placo's side: its parameters, kinematics solver and walk tasks (from initial_qpos)
        self._placo_params = humanoid_parameters(params)
        self.joint_names = list(robot.joint_names())
        self.joints = JointMap(model, data, robot, self.joint_names)
        self._zero_acc = np.zeros(len(self.joint_names))   # inverse dynamics at rest
        self.solver: placo.KinematicsSolver | None = None
        self.tasks: placo.WalkTasks | None = None
        self.upper_body: UpperBody | None = None
        self.body_to_foot: dict[str, np.ndarray] = {}   # sole centres in the pelvis floor frame
        # the walk (from start)
        self.plan: Plan | None = None
        self.t_walk = 0.0                 # simulation time at which the walk starts
        self.footsteps: list[Footstep] = []
        self.replaced_footsteps: list[list[Footstep]] = []  # of the plans switched from
        self.step_index = 0               # index in `footsteps` of the current stance foot
        self.walk: placo.WalkPatternGenerator | None = None
        self.trajectory = None
        self.D = np.eye(4)
        self.schedule = ReplanSchedule(every=params.replan_every)
        self.replans = 0
        self.drift_corrections = 0
        self.hold = DoubleSupportHold(params.push_hold_threshold, params.push_hold_stretch)
        self.capture = self._capture_step()
        self.holds = 0                    # double supports stretched against a push
        self.capture_steps = 0            # footsteps moved against a push
        self.push_replans = 0             # re-plans of the two above (also in `replans`)
        self._window_reaches_end = False  # the last window planned (kept or not) ends the plan
        self._stop_pending = False        # `stop`: re-plan at the next single support
        self.plan_switches = 0
        self._support_part: _SupportPart | None = None
        self._support_side: str | None = None   # what placo's robot was last told
        self._last_tick: Tick | None = None

    # ------------------------------------------------------------------ setup
    def initial_qpos(self, x: float, y: float, theta: float) -> np.ndarray:
        """Bring placo to its initial walking pose at (x, y, theta); return MuJoCo's qpos."""
        standing = stand(self.robot, self.params, self.joint_names, x, y, theta)
        self.solver, self.tasks = standing.solver, standing.tasks
        self.upper_body, self.body_to_foot = standing.upper_body, standing.body_to_foot
        return self.joints.qpos()

    # ------------------------------------------------------------------ planning
    def start(self, plan: Plan, t_start: float = 0.0) -> None:
        """Plan the footsteps along `plan` and the first CoM preview window."""
        self.D = np.eye(4)
        self._support_side = None
        self.walk = placo.WalkPatternGenerator(self.robot, self._placo_params)
        self._begin(plan, t_start, feet=None)

    def _begin(self, plan: Plan, t_start: float, feet: dict[str, Footstep] | None) -> None:
        """A walk along `plan` from sim time t_start, the feet standing where placo has
        them (`feet`: the same in MuJoCo's world; None: under the plan's first pose)."""
        p = self.params
        if self.footsteps:
            self.replaced_footsteps.append(self.footsteps)
        self.plan = plan
        self.t_walk = t_start
        first = first_swing_side(plan)
        self.footsteps = plan_footsteps(plan, p, first, self.body_to_foot, feet)
        self.schedule = ReplanSchedule(every=p.replan_every)
        self.hold = DoubleSupportHold(p.push_hold_threshold, p.push_hold_stretch)
        self.capture = self._capture_step()
        self._support_part = None
        self._stop_pending = False
        placed = [foot_as_placed(self.robot, first, p),
                  foot_as_placed(self.robot, other_side(first), p)]
        self.step_index = 0
        supports = self._supports(placed, 2, t_start=0.0, start=True)
        self.trajectory = self.walk.plan(supports, self.robot.com_world(), 0.0)

    # ------------------------------------------------------------------ stop and switch
    def stop(self, t: float) -> None:
        """Come to a balanced standstill on both feet from sim time t.

        A walk not begun yet does not begin. Walking, the footsteps end with the next
        stance foot and the other foot squared up beside it: the next single support
        re-plans the CoM from its current state onto that end (the re-anchoring path),
        and the walk ends in an end double support (`standing` then holds).
        """
        if t <= self.t_walk:
            self.t_walk = math.inf
            return
        k = self.step_index + 1  # the stance foot of the next single support
        if k + 1 < len(self.footsteps) - 1:  # else the plan's own end is as near
            self.footsteps = self.footsteps[:k + 1] + [square_up(self.footsteps[k],
                                                                 self.params)]
            self._stop_pending = True

    def standing(self, t: float) -> bool:
        """Both feet down and still in the references: the walk has not begun, or ended."""
        return t <= self.t_walk or self.finished(t)

    def switch_plan(self, plan: Plan, t: float, t_start: float | None = None) -> None:
        """Walk `plan` from sim time t_start (default t) on, from where the robot stands
        at sim time t.

        The new footsteps start from the feet as they stand (then one catch-up step at a
        time towards the plan's), the CoM trajectory from placo's current CoM, at rest;
        `D` (MuJoCo to placo) is kept, so the re-anchoring goes on from what it measured.
        Until t_start the robot stands. Call it only while `standing(t)`.
        """
        if not self.standing(t):
            raise RuntimeError("switch_plan needs the robot standing: call stop() first")
        t_start = t if t_start is None else max(t, t_start)
        to_world = np.linalg.inv(self.D)
        feet = {}
        for side in SIDES:
            T = to_world @ foot_as_placed(self.robot, side, self.params).frame
            feet[side] = Footstep(side, float(T[0, 3]), float(T[1, 3]), yaw_of(T))
        self._begin(plan, t_start, feet)
        self.plan_switches += 1

    def _capture_step(self) -> CaptureStep:
        p = self.params
        return CaptureStep(p.push_step_gain, p.push_step_threshold, p.push_step_clip)

    def _supports(self, feet: list[placo.Footstep], next_index: int, t_start: float,
                  start: bool, stance: Footstep | None = None, coarse: bool = True,
                  double_support_stretch: float | None = None) -> list:
        """placo's supports for `feet` and the preview window from footstep `next_index`.

        Re-planning (`stance` given) with `coarse`, the supports from the single support
        of the next scheduled re-plan on are planned coarser: they are re-planned at full
        resolution before they are walked. `double_support_stretch`: see `make_supports`.
        """
        window, self._window_reaches_end = preview_window(
            self.footsteps, next_index, self.params, self.D, stance)
        coarse_from = None
        if coarse and stance is not None and not self._window_reaches_end:
            coarse_from = 2 * self.params.replan_every  # supports alternate single, double
        return make_supports(feet, window, self.params, t_start, start, coarse_from,
                             double_support_stretch)

    def _follow_schedule(self, walk_time: float) -> None:
        """At the first tick of each single support: re-anchor, and re-plan if due."""
        if not self.schedule.due(walk_time):
            return
        traj = self.trajectory
        if traj.support_is_both(walk_time) or not self.walk.can_replan_supports(traj, walk_time):
            self.schedule.settle(traj.get_part_t_end(walk_time))
            return
        support = traj.get_support(walk_time)
        stance_side = side_name(support.side())
        self._advance_stance(stance_side)
        P = flat(support.footstep_frame(PLACO_SIDE[stance_side]))
        drifted = "reanchor" in self.feedback and self._reanchor(stance_side, P)
        if self.schedule.new_stance(drifted or self._stop_pending) is not Replan.KEEP:
            if self._replan(walk_time, support, stance_side, P):
                self._stop_pending = False
        self.schedule.settle(self.trajectory.get_part_t_end(walk_time))

    def _advance_stance(self, stance_side: str) -> None:
        """The current stance is the next footstep of the stance's side."""
        self.step_index += 1
        while (self.step_index < len(self.footsteps)
               and self.footsteps[self.step_index].side != stance_side):
            self.step_index += 1

    def _reanchor(self, stance_side: str, P: np.ndarray) -> bool:
        """Re-estimate D from the measured stance sole, so the next footsteps land where
        the plan wants them in the real world whatever the slips so far; True if D moved
        by more than `replan_threshold` (its translation) or 2 degrees since the last
        stance: re-plan at once. (Measured as the stance foot's own displacement, which
        re-plans less often, 4 of 16 pushes of 10 N s at max_speed fell.)

        Every stance, not only beyond the threshold: with D held until the drift passed
        2 cm, each step's touchdown error (a few mm ahead) added up, and a G1 stepping
        in place crept forward, feet and pelvis together, about 1 cm in 3 s."""
        M = self.body.sole_frame(stance_side)
        D_new = P @ np.linalg.inv(M)
        dpos = np.linalg.norm(D_new[:2, 3] - self.D[:2, 3])
        dyaw = abs(wrap(yaw_of(D_new) - yaw_of(self.D)))
        self.D = D_new
        if dpos > self.params.replan_threshold or dyaw > MAX_YAW_DRIFT:
            self.drift_corrections += 1
            return True
        return False

    def _replan(self, walk_time: float, support, stance_side: str, P: np.ndarray,
                double_support_stretch: float | None = None) -> bool:
        """Replace the trajectory from walk_time on: same CoM state, new footsteps after P
        (and the coming double support stretched, if asked).

        A failed coarse plan is retried at full resolution; if that fails too the walk
        goes on along the old trajectory.
        """
        nxt = self.step_index + 1
        if nxt >= len(self.footsteps):
            return False
        traj = self.trajectory
        stance = Footstep(stance_side, float(P[0, 3]), float(P[1, 3]), yaw_of(P))
        dur = self.walk.support_default_duration(support) * support.time_ratio
        elapsed = walk_time - max(traj.t_start, support.t_start)
        # the rest of the current support, at full resolution (time_ratio 1) whatever
        # the resolution it was planned at
        remaining = 1.0 - support.elapsed_ratio - elapsed / dur
        for coarse in (True, False):
            supports = self._supports([to_placo(stance, self.params)], nxt,
                                      t_start=support.t_start, start=False, stance=stance,
                                      coarse=coarse,
                                      double_support_stretch=double_support_stretch)
            supports[0].elapsed_ratio = 1.0 - remaining * support.time_ratio
            supports[0].time_ratio = 1.0
            new = self.walk.replan(supports, traj, walk_time)
            if new.replan_success:
                self.trajectory = new
                self.replans += 1
                return True
        return False

    # ------------------------------------------------------------------ arms hook
    def set_hand_target(self, side: str, position: np.ndarray, weight: float = 1.0) -> None:
        """Ask the solver to bring a hand to a world (MuJoCo frame) position while walking.

        The hook a reaching/grasping controller uses (see `upper_body`): the feet, CoM
        and trunk tasks keep the legs walking; the same QP shifts the CoM against the arm.
        """
        target = (self.D @ np.append(np.asarray(position, float), 1.0))[:3]
        self.upper_body.set_hand_target(side, target, weight)

    def clear_hand_target(self, side: str) -> None:
        """Drop the hand task; the arm travels back to its posture."""
        self.upper_body.clear_hand_target(side)

    # ------------------------------------------------------------------ control tick
    def walk_time(self, t: float) -> float:
        """The walk trajectory's clock at simulation time t."""
        return min(max(t - self.t_walk, 0.0), self.trajectory.t_end - 1e-6)

    def control(self, t: float) -> None:
        """One control tick at simulated time t: re-plan, feedback, IK, actuator targets."""
        walk_time = self.walk_time(t)
        self._follow_schedule(walk_time)
        com_m, vel_m = self.body.com()
        if self.feedback & {"timing", "stepping"}:
            self._recover_from_push(walk_time, com_m, vel_m)
        traj = self.trajectory
        self.tasks.update_tasks_from_trajectory(traj, walk_time)
        part = self._support(traj, walk_time)
        com_task = self.tasks.com_task
        com_ref = np.array(com_task.target_world)  # just set from the trajectory
        shift = (0.0, 0.0)
        if "dcm" in self.feedback:
            shift = self._dcm_shift(traj, walk_time, part, com_ref, com_m, vel_m)
            com_task.target_world = com_ref + (shift[0], shift[1], 0.0)
        for hook in self.task_hooks:
            hook(self, t)
        self.solver.solve(True)  # the kinematics are current since the last tick's update
        side = part.side
        if side is not None and side != self._support_side:
            # once per single support: the stance foot task holds it on the floor between
            self.robot.update_support_side(side)
            self.robot.ensure_on_floor()
            self._support_side = side
        self.robot.update_kinematics()
        self.joints.write_targets()
        zmp = lipm_zmp(com_ref, traj.get_a_world_CoM(walk_time).tolist(), self.omega)
        self.joints.write_torques(self._feedforward(zmp, part.feet)
                                  if "torques" in self.feedback else None)
        self._last_tick = Tick(0 if side is None else 1 + SIDES.index(side), com_ref, zmp,
                                shift, com_m, vel_m)

    def _recover_from_push(self, walk_time: float, com_m: np.ndarray,
                           vel_m: np.ndarray) -> None:
        """In single support, against a sideways push: toward the stance foot, stretch
        the coming double support (once per stance, `step_timing.DoubleSupportHold`);
        away from it, move the next footstep (`step_adjustment.CaptureStep`). Either
        re-plans the trajectory from now."""
        traj = self.trajectory
        if traj.support_is_both(walk_time) or not self.walk.can_replan_supports(traj, walk_time):
            return
        part = self._support(traj, walk_time)
        side = part.side
        measured = self.body.sole(side)
        _, lateral = dcm_error(part.feet[side], measured,
                               traj.get_p_world_CoM(walk_time).tolist(),
                               traj.get_v_world_CoM(walk_time).tolist(), com_m.tolist(),
                               vel_m.tolist(), self.omega)
        remaining = part.t_end - walk_time
        stretch = None
        if "timing" in self.feedback:
            stretch = self.hold.stretch_for(self.step_index, side, lateral, remaining)
        moved = False
        nxt = self.step_index + 1
        if "stepping" in self.feedback and nxt < len(self.footsteps) - 1:
            moved = self.capture.adjust(self.footsteps, nxt, side, measured[2], lateral,
                                        remaining, self.omega)
        if stretch is None and not moved:
            return
        support = traj.get_support(walk_time)
        P = flat(support.footstep_frame(PLACO_SIDE[side]))
        if self._replan(walk_time, support, side, P, double_support_stretch=stretch):
            self.holds += stretch is not None
            self.capture_steps += moved
            self.push_replans += 1

    def _support(self, traj, walk_time: float) -> _SupportPart:
        """The support of the trajectory part at walk_time (read once per part)."""
        part = self._support_part
        if part is not None and part.trajectory is traj and part.t_start <= walk_time < part.t_end:
            return part
        if traj.support_is_both(walk_time):
            side = None
            feet = {"left": planar(traj.get_T_world_left(walk_time)),
                    "right": planar(traj.get_T_world_right(walk_time))}
        else:
            side = "left" if traj.support_side(walk_time) == PLACO_SIDE["left"] else "right"
            feet = {side: planar(traj.get_T_world_left(walk_time) if side == "left"
                                 else traj.get_T_world_right(walk_time))}
        self._support_part = _SupportPart(traj, traj.get_part_t_start(walk_time),
                                          traj.get_part_t_end(walk_time), side, feet)
        return self._support_part

    def _dcm_shift(self, traj, walk_time: float, part: _SupportPart, com_ref: np.ndarray,
                   com_m: np.ndarray, vel_m: np.ndarray) -> tuple[float, float]:
        """DCM feedback relative to the stance (the mid-foot frame in double support)."""
        if part.side is None:
            planned = mean_planar(part.feet["left"], part.feet["right"])
            measured = mean_planar(*(self.body.sole(s) for s in SIDES))
        else:
            planned, measured = part.feet[part.side], self.body.sole(part.side)
        return dcm_shift(planned, measured, com_ref.tolist(),
                         traj.get_v_world_CoM(walk_time).tolist(), com_m.tolist(),
                         vel_m.tolist(), self.omega, self.params.dcm_gain, self.params.dcm_clip)

    def _feedforward(self, zmp: tuple[float, float], feet: dict[str, Planar]) -> np.ndarray:
        """Joint torques holding the planned contact forces (ZMP split over the corners)."""
        p = self.params
        forces = corner_forces(zmp, feet, self.body.mass * GRAVITY, p.foot_length, p.foot_width)
        torques = np.asarray(self.robot.get_torques(self._zero_acc, np.array(forces), False))
        return torques[-len(self.joint_names):]

    # ------------------------------------------------------------------ measurements
    def fallen(self, tilt: float | None = None) -> bool:
        """Pelvis too low or trunk tilted too far (pass `tilt` if already measured)."""
        return self.body.fallen(tilt)

    def tilt(self) -> float:
        """The trunk's angle from the vertical."""
        return self.body.tilt()

    def finished(self, t: float) -> bool:
        """The whole plan has been walked (its last footsteps planned and their time up)."""
        return (self.trajectory is not None and self._window_reaches_end
                and t - self.t_walk >= self.trajectory.t_end)

    def support_code(self, t: float) -> int:
        """0: double support, 1: left foot stance, 2: right foot stance."""
        walk_time = self.walk_time(t)
        if self.trajectory.support_is_both(walk_time):
            return 0
        return 1 if side_name(self.trajectory.support_side(walk_time)) == "left" else 2

    @property
    def telemetry(self) -> dict[str, float]:
        """The last tick's CoM, ZMP and DCM against the plan, in the MuJoCo world (built on
        demand: a recording reads it less often than the walker ticks)."""
        if self._last_tick is None:
            return {}
        return telemetry(self._last_tick, self.D, self.omega)
