"""The G1's reaching arm while the ZMP walker owns the legs: grasp while walking.

Why the walker's placo solver and not mink: the walker already solves one whole-body
kinematics QP per tick (feet, CoM, trunk). A hand task added to that same QP lets the CoM
task see the arm: when the arm reaches out sideways the solver shifts the pelvis against
it and the planned ZMP stays valid. mink with the legs frozen would solve the arm alone on
top of a walk that does not know an arm is out, and its joint targets would fight the
walker's CoM every tick. So this controller is a `task_hooks` entry of the walker
(controllers/walking/walker.py): each tick it computes a hand target and calls
`walker.set_hand_target`.

Each tick it reads the MEASURED object position from MuJoCo (never the planned one) and the
plan's tau (`plan.at(t).tau`), and follows the phases of models/g1_arm.G1_MANIPULATION:

- [0, engage): from the walking posture, up above the object's top, then over it
  (pelvis-frame path, so the hand clears the table edge before it moves out);
- [engage, close): down onto the object's top until the hand's geom touches it, only
  while the measured hand is above the object and the object within `descend_reach` of
  the shoulder (a hand lowered short of an object out of reach would land on its table);
  from the touch on it presses where it touched (the box moves with a pressing hand:
  re-targeting it dragged it off its table with the gait's sway), and the object counts
  as reached;
- [close, 1]: the weld (controllers/humanoid_grasp.py) is switched on, which it only
  allows while the hand touches the object; the hand then lifts it by `lift_height` where
  it grasped, as tau rises to 1 (the lift the planner's ZMP check assumed; from here on
  the object moves with the hand, so it no longer steers the target);
- after 1: hold, then draw the object in toward the pelvis to carry it while the walk
  goes on (pelvis-frame targets).

The executed tau follows the plan's but never passes close_tau before the weld is on:
claiming a grasp the hand has not made would be a false success. If the plan's tau has
reached 1 and the hand still has no grasp after `give_up` seconds, or the measured object
stays out of reach after engage_tau (where the planner promised reach) for `far_patience`
seconds, the arm goes back to its posture the way it came (the run will be judged
object_dropped).

The side is chosen like the planner's arm model: the object's y in the pelvis frame of
the plan's pose where tau first reaches engage_tau; >= 0 is the left arm.

placo's kinematic model and the simulated robot differ at the hand: the measured pelvis
sways, and a lateral push tips the whole robot over its stance foot (0.15 rad of roll
within 0.2 s, which drops a hand stretched 0.5 m out by 7 cm); the arm servos sag. The
target sent to placo is moved by the measured pelvis pose against placo's at once
(`_base_error`), then by the low-pass filtered difference between placo's hand, so
placed, and the measured one (the servos' sag), learnt slower than the gait while
carrying (`carry_offset_gain`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.easing import smoothstep
from controllers.humanoid_grasp import WeldGrasp
from controllers.zmp_walker import ZmpWalker
from models.g1 import HAND_SITES, PELVIS
from models.g1_arm import G1_MANIPULATION, G1ManipulationParams
from models.world import OBJECT_BODY, OBJECT_GEOM
from planner.plan import Plan
from planner.planar import yaw_of_matrix

PHASES = ("posture", "approach", "descend", "grasp", "carry", "retract", "aborted")


@dataclass(frozen=True)
class HumanoidArmSettings:
    hand_depth: float = G1_MANIPULATION.hand_depth  # m from the grip point down to the
                                     # hand's underside (the planner's reach assumes it)
    approach_clearance: float = 0.05  # m between hand and object top at the pre-grasp
    press: float = 0.005             # m the target goes below the touching point
    lift_height: float = G1_MANIPULATION.lift_height  # m, as tau goes close -> 1 (the
                                     # planner's ZMP check assumes this lift, then)
    settle_time: float = 0.5         # s holding the lifted object before drawing it in
    carry_lateral: float = 0.30      # m from the pelvis axis while carrying
    carry_forward: float = 0.15      # m ahead of the pelvis while carrying
    carry_time: float = 1.5          # s to draw the object in after the lift
    reach: float = 0.52              # m from the shoulder: targets are clipped to this
    descend_reach: float = 0.50      # m from the shoulder: farther, the hand does not go down
    over_tolerance: float = 0.03     # m: the hand goes down only this close above the object
    offset_gain: float = 0.1         # per tick, low-pass of the placo-vs-measured hand offset
    # ... while carrying: a time constant of 1 s, slower than the gait's 0.52 s step, whose
    # sway the offset chased at 0.1 with a lag and swung the loaded arm with (`_carry`)
    carry_offset_gain: float = 0.01
    max_offset: float = 0.08         # m
    catch_up: float = 1.5            # executed tau may rise this much faster than planned
    give_up: float = 1.5             # s after the plan's tau = 1 without a grasp
    far_patience: float = 0.5        # s with the object out of reach after engage_tau
    retract_time: float = 2.0        # s to bring an empty hand back up, in and down
    weight: float = 1.0              # hand task weight in the walker's QP (CoM, trunk: 1)
    carry_weight: float = 0.1        # ... while carrying or retracting: the walk comes first


ARM_SETTINGS = HumanoidArmSettings()


@dataclass
class ArmTelemetry:
    tau_planned: float = 0.0
    tau: float = 0.0
    phase: str = "posture"
    side: str = ""
    hand_error: float = 0.0          # measured grip point to (uncorrected) target, m
    hand_object_distance: float = math.nan
    welded: bool = False


class HumanoidArm:
    """Walker task hook: measured object -> hand target; switches the weld on contact."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, plan: Plan,
                 grasp: WeldGrasp, params: G1ManipulationParams = G1_MANIPULATION,
                 settings: HumanoidArmSettings = ARM_SETTINGS, t0_plan: float = 0.0):
        self.model, self.data, self.plan, self.grasp = model, data, plan, grasp
        self.p, self.s, self.t0 = params, settings, t0_plan
        self._obj = model.body(OBJECT_BODY).id
        self._obj_half_z = float(model.geom_size[model.geom(OBJECT_GEOM).id][2])
        self._pelvis = model.body(PELVIS).id
        self._site = {s: model.site(HAND_SITES[s]).id for s in HAND_SITES}
        self._shoulder = {s: model.body(f"{s}_shoulder_pitch_link").id for s in HAND_SITES}
        self.side = self._choose_side()
        self.tau = 0.0
        self.phase = "posture"
        self.telemetry = ArmTelemetry()
        self._offset = np.zeros(3)
        self._start_p: np.ndarray | None = None     # hand at manipulation start, pelvis frame
        self._touch_z: float | None = None          # grip height where the hand first touched
        self._touch_xy: np.ndarray | None = None    # object xy then, world frame
        self._grasp_w: np.ndarray | None = None     # grip point at the weld, world frame
        self._carry_p: np.ndarray | None = None     # grip point when the carry began, pelvis
        self._carry_t = 0.0
        self._stuck_since: float | None = None
        self._far_since: float | None = None
        self._retract_p: np.ndarray | None = None   # hand when the retract began, pelvis
        self._retract_t = 0.0
        self._last_target: np.ndarray | None = None

    # ------------------------------------------------------------------ public
    def __call__(self, walker: ZmpWalker, t: float) -> None:
        """The task hook: one tick at simulated time t."""
        data = self.data
        ref = self.plan.at(self.t0 + t)
        self._advance(t, ref.tau, walker.params.control_dt)
        hand = data.site_xpos[self._site[self.side]].copy()
        target = self._target(t, hand)
        if target is None:
            walker.clear_hand_target(self.side)
            err = 0.0
        else:
            target = self._clip(target)
            self._last_target = target.copy()
            # placo's hand carried onto the measured pelvis: what is left of its
            # difference to the measured hand is the servos' sag, which the offset learns
            base = self._base_error(walker)
            placo_hand = np.linalg.solve(base, np.linalg.inv(walker.D) @ np.append(
                walker.robot.get_T_world_frame(f"{self.side}_hand")[:3, 3], 1.0))
            gain = self.s.carry_offset_gain if self.phase == "carry" else self.s.offset_gain
            self._offset += gain * (placo_hand[:3] - hand - self._offset)
            n = float(np.linalg.norm(self._offset))
            if n > self.s.max_offset:
                self._offset *= self.s.max_offset / n
            weight = self._weight(t)
            walker.set_hand_target(self.side, (base @ np.append(target + self._offset, 1.0))[:3],
                                   weight)
            err = float(np.linalg.norm(hand - target))
        self.telemetry = ArmTelemetry(
            tau_planned=float(ref.tau), tau=self.tau, phase=self.phase, side=self.side,
            hand_error=err, hand_object_distance=self.grasp.hand_distance(data, self.side),
            welded=self.grasp.active)

    # ------------------------------------------------------------------ tau and phases
    def _choose_side(self) -> str:
        tau = np.asarray(self.plan.tau)
        hits = np.flatnonzero(tau >= self.p.engage_tau)
        i = int(hits[0]) if hits.size else int(np.argmax(tau))
        x, y, th = float(self.plan.x[i]), float(self.plan.y[i]), float(self.plan.theta[i])
        o = self.data.xpos[self._obj]
        lateral = -math.sin(th) * (o[0] - x) + math.cos(th) * (o[1] - y)
        return "left" if lateral >= 0.0 else "right"

    def _advance(self, t: float, tau_plan: float, dt: float) -> None:
        p, s = self.p, self.s
        if self.phase in ("retract", "aborted"):
            if self.phase == "retract" and t - self._retract_t > s.retract_time:
                self.phase = "aborted"
            return
        nxt = min(float(tau_plan), self.tau + s.catch_up / p.duration * dt)
        if nxt >= p.close_tau and not self.grasp.active:
            if self.phase in ("descend", "grasp"):
                self.grasp.activate(self.data, self.side)
            if not self.grasp.active:
                nxt = min(nxt, p.close_tau)
        self.tau = max(self.tau, nxt)
        stuck = tau_plan >= 1.0 and not self.grasp.active
        if stuck:
            self._stuck_since = t if self._stuck_since is None else self._stuck_since
        if (self.tau >= p.engage_tau and not self.grasp.active and self._touch_z is None
                and self._object_far()):
            # the plan promised the object within reach from engage_tau on: it is not
            # (a hand that touched it has reached it, though the gait sways it farther)
            self._far_since = t if self._far_since is None else self._far_since
        else:
            self._far_since = None
        if not self.grasp.active and self.phase in ("approach", "descend", "grasp"):
            if ((stuck and t - self._stuck_since > s.give_up)
                    or (self._far_since is not None and t - self._far_since > s.far_patience)):
                self.retract(t)
                return
        hand = self.data.site_xpos[self._site[self.side]]
        if self.grasp.active and self._grasp_w is None:
            self._grasp_w = hand.copy()
        if self.tau <= 0.0:
            self.phase = "posture"
        elif self.tau >= 1.0 and self.grasp.active:
            if self._carry_p is None:
                self._carry_p, self._carry_t = self._to_pelvis(hand), t
            self.phase = "carry"
        elif self.tau >= p.close_tau:
            self.phase = "grasp"
        elif self.tau >= p.engage_tau:
            self.phase = "descend"
        else:
            self.phase = "approach"

    def retract(self, t: float) -> None:
        """Give the grasp up at sim time t: an empty hand on its way to the object goes
        back the way it came (`_retract`); a hand at its posture or holding stays."""
        if self.grasp.active or self.phase not in ("approach", "descend", "grasp"):
            return
        self.phase = "retract"
        self._retract_t = t
        # from the last target, not the measured hand: a stretched arm sways with the
        # gait, and a retract begun at the bottom of a sway skims the table
        last = self._last_target if self._last_target is not None else \
            self.data.site_xpos[self._site[self.side]]
        self._retract_p = self._to_pelvis(last)

    @property
    def idle(self) -> bool:
        """The arm is at (or on its way back to) its posture and holds nothing."""
        return self.phase in ("posture", "aborted") and not self.grasp.active

    # ------------------------------------------------------------------ targets
    def _target(self, t: float, hand: np.ndarray) -> np.ndarray | None:
        """World-frame grip point target for this tick; None: the arm holds its posture."""
        s, p = self.s, self.p
        if self.phase in ("posture", "aborted"):
            self._start_p = None
            return None
        if self.phase == "carry":
            return self._carry(t)
        if self.phase == "retract":
            return self._retract(t)
        if self._grasp_w is not None:
            # welded: the object now moves with the hand, so it must not steer the target
            # any more (chasing it would be a runaway); the hand lifts where it grasped
            u = (self.tau - p.close_tau) / (1.0 - p.close_tau)
            return self._grasp_w + np.array([0.0, 0.0, s.lift_height * smoothstep(u)])
        obj = self.data.xpos[self._obj]
        top = float(obj[2]) + self._obj_half_z
        touch_z = top + s.hand_depth
        pre_z = touch_z + s.approach_clearance
        if self._start_p is None:
            self._start_p = self._to_pelvis(hand)
        if self.phase == "approach":
            u = self.tau / p.engage_tau
            start = self._start_p
            if self._object_far():
                # an arm stretched towards an object still out of reach sags and sways
                # with the gait: at pre_z its hand caught the near top edge and pushed
                # the box away; it comes over at the height the descent waits at
                pre_z += s.approach_clearance
            over = self._to_pelvis(np.array([obj[0], obj[1], pre_z]))
            lift = smoothstep(u / 0.6)
            move = smoothstep((u - 0.4) / 0.6)
            q = start + np.array([move * (over[0] - start[0]), move * (over[1] - start[1]),
                                  lift * (pre_z - start[2])])
            return self._to_world(q)
        # descend / grasp: straight down over the measured object until the hand touches
        far = self._object_far()
        off = math.hypot(hand[0] - obj[0], hand[1] - obj[1]) > s.over_tolerance
        if (self._touch_z is None and not (far or off)
                and self.grasp.touching(self.data, self.side)):
            self._touch_z, self._touch_xy = float(hand[2]), obj[:2].copy()
        u = min(1.0, (self.tau - p.engage_tau) / (p.close_tau - p.engage_tau))
        z = pre_z - smoothstep(u) * (s.approach_clearance + s.press)
        if self._touch_z is None and (far or off):
            # out of reach, or the hand is not above the object (yet): a hand lowered
            # short of the object would land on its table; a stretched arm sags and
            # sways with the gait, so it waits higher when the object is out of reach
            z = pre_z + (s.approach_clearance if far else 0.0)
        if self._touch_z is None:
            return np.array([obj[0], obj[1], z])
        # touching: the box moves with the pressing hand, so chasing the measured box
        # would be a runaway (the gait's sway dragged it off its table's edge); the hand
        # stays where it touched until the weld closes
        return np.array([*self._touch_xy, max(z, self._touch_z - s.press)])

    def _carry(self, t: float) -> np.ndarray:
        """Hold the lifted object, then draw it in beside the pelvis (pelvis frame)."""
        s = self.s
        g = self._carry_p
        tuck = smoothstep((t - self._carry_t - s.settle_time) / s.carry_time)
        sign = 1.0 if self.side == "left" else -1.0
        lateral = sign * min(abs(g[1]), s.carry_lateral)
        return self._to_world(np.array([g[0] + tuck * (s.carry_forward - g[0]),
                                        g[1] + tuck * (lateral - g[1]), g[2]]))

    def _weight(self, t: float) -> float:
        """The hand task's weight: full while reaching and lifting (the hand must not sag
        onto the table), then down to `carry_weight` as the object is drawn in, so that
        a carried load the arm cannot hold where asked never pulls the CoM off the walk."""
        s = self.s
        if self.phase == "retract":
            return s.carry_weight
        if self.phase != "carry":
            return s.weight
        u = min(1.0, max(0.0, (t - self._carry_t - s.settle_time) / s.carry_time))
        return s.weight + u * (s.carry_weight - s.weight)

    def _object_far(self) -> bool:
        """The measured object's touching point is beyond `descend_reach` of the shoulder."""
        obj = self.data.xpos[self._obj]
        touch = np.array([obj[0], obj[1], obj[2] + self._obj_half_z + self.s.hand_depth])
        shoulder = self.data.xpos[self._shoulder[self.side]]
        return float(np.linalg.norm(touch - shoulder)) > self.s.descend_reach

    def _retract(self, t: float) -> np.ndarray:
        """An empty hand goes back the way it came: in over the pelvis side at the height
        it waited at (above the table), then down to where the approach began, so it
        never sweeps across the table's edge."""
        u = (t - self._retract_t) / self.s.retract_time
        a, b = self._retract_p, self._start_p if self._start_p is not None else self._retract_p
        move, down = smoothstep(u / 0.6), smoothstep((u - 0.6) / 0.4)
        return self._to_world(np.array([a[0] + move * (b[0] - a[0]),
                                        a[1] + move * (b[1] - a[1]),
                                        a[2] + down * (b[2] - a[2])]))

    def _clip(self, target: np.ndarray) -> np.ndarray:
        """Keep the target within `reach` of the shoulder: an object out of reach is not
        chased with a stretched arm that pulls the trunk over."""
        shoulder = self.data.xpos[self._shoulder[self.side]]
        d = target - shoulder
        n = float(np.linalg.norm(d))
        return target if n <= self.s.reach else shoulder + d * (self.s.reach / n)

    # ------------------------------------------------------------------ frames
    def _base_error(self, walker: ZmpWalker) -> np.ndarray:
        """The world transform (4 x 4) taking the measured pelvis onto the one placo
        solves for: placo places the hand off its own upright pelvis, so a target sent
        through it lands on the measured, tipped body where it is meant to. Left to the
        offset filter (0.1 s), a push's roll dropped the stretched hand onto the object's
        edge, which tipped the box over out of reach (a 10 N s push during the grasp).
        Carrying too: the measured pelvis sways with every step against placo's, and the
        offset that was left to learn that sway lagged it, so the loaded arm swung 3-4 cm
        fore and aft with the gait; walking on at 0.35 m/s the G1 fell so in the carry
        (humanoid_remove_object seed 2, parallel, a grasp at 0.18 m/s)."""
        believed = np.linalg.inv(walker.D) @ walker.robot.get_T_world_frame("trunk")
        measured = np.eye(4)
        measured[:3, :3] = self.data.xmat[self._pelvis].reshape(3, 3)
        measured[:3, 3] = self.data.xpos[self._pelvis]
        return believed @ np.linalg.inv(measured)

    def _pelvis_frame(self) -> tuple[np.ndarray, np.ndarray]:
        yaw = yaw_of_matrix(self.data.xmat[self._pelvis])
        c, s = math.cos(yaw), math.sin(yaw)
        origin = np.array([self.data.xpos[self._pelvis][0], self.data.xpos[self._pelvis][1], 0.0])
        return origin, np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def _to_pelvis(self, p: np.ndarray) -> np.ndarray:
        """World point in the pelvis' floor frame (x ahead, y left, z up from the floor)."""
        origin, R = self._pelvis_frame()
        return R.T @ (np.asarray(p, float) - origin)

    def _to_world(self, q: np.ndarray) -> np.ndarray:
        origin, R = self._pelvis_frame()
        return origin + R @ q
