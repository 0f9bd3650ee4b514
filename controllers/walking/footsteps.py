"""Footsteps along a Plan, and the preview window the walker hands to placo.

Pure geometry on the floor (no placo): the plan's timed (x, y, theta) waypoints give one
footstep per step period, so the plan's speed sets the step length, and every footstep
stays within one catch-up step of the one before.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.walking.planar import frame, yaw_of
from models.g1_params import G1WalkParams
from planner.plan import Plan


@dataclass(frozen=True)
class Footstep:
    """One planned foot placement in the world (MuJoCo) frame; xy is the sole centre."""

    side: str
    x: float
    y: float
    yaw: float

    def frame(self) -> np.ndarray:
        return frame(self.x, self.y, self.yaw)


def other_side(side: str) -> str:
    return "right" if side == "left" else "left"


def first_swing_side(plan: Plan) -> str:
    """Step first with the foot on the side of the first turn, which opens the stance."""
    head = plan.theta[: max(2, len(plan) // 4)]
    return "right" if float(head[-1] - head[0]) < -1e-3 else "left"


def plan_footsteps(plan: Plan, params: G1WalkParams, first_swing: str,
                   body_to_foot: dict[str, np.ndarray],
                   feet: dict[str, Footstep] | None = None) -> list[Footstep]:
    """Footsteps along the plan, one per step period, timed like placo's supports.

    Footstep k >= 2 is the stance foot of the k-th single support; it is placed under the
    plan's pose at the middle of that stance, so the step length is v * step_period.
    `body_to_foot[side]` is the sole centre in the pelvis' floor frame. The list ends with
    both feet squared up under the plan's final pose.

    The first two footsteps are where the feet stand: under the plan's first pose, or
    `feet` (by side) when a new plan starts from a robot already standing somewhere;
    every later one is then within one catch-up step of the one before.
    """
    t0 = float(plan.t[0])
    period, t_ss = params.step_period, params.single_support_duration
    t_se = params.startend_double_support_duration
    sides = [first_swing, other_side(first_swing)]

    def place(side: str, ref_t: float) -> Footstep:
        r = plan.at(ref_t)
        T = frame(r.x, r.y, r.theta) @ frame(*body_to_foot[side][:2], 0.0)
        return Footstep(side, T[0, 3], T[1, 3], r.theta)

    steps = ([place(sides[0], t0), place(sides[1], t0)] if feet is None
             else [feet[sides[0]], feet[sides[1]]])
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


def square_up(stance: Footstep, params: G1WalkParams) -> Footstep:
    """The other foot placed beside `stance`, parallel, `feet_spacing` apart: a stop."""
    out = 1.0 if stance.side == "right" else -1.0  # the other foot's side, from the stance
    T = stance.frame() @ frame(0.0, out * params.feet_spacing, 0.0)
    return Footstep(other_side(stance.side), float(T[0, 3]), float(T[1, 3]), stance.yaw)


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
    dyaw = float(np.clip(yaw_of(rel), -turn, turn))
    T = prev.frame() @ frame(dx, out * lateral, dyaw)
    return Footstep(want.side, float(T[0, 3]), float(T[1, 3]), yaw_of(T))


def preview_window(footsteps: list[Footstep], next_index: int, params: G1WalkParams,
                   world_to_placo: np.ndarray, stance: Footstep | None = None
                   ) -> tuple[list[Footstep], bool]:
    """The next `preview_steps` footsteps from `next_index`, moved into placo's world.

    `world_to_placo` is the MuJoCo-to-placo transform the walker has measured. When
    re-planning, `stance` is the current stance foot in placo's world: every footstep is
    then clipped to one catch-up step from the one before, so a re-anchoring after a slip
    or a push never asks for a leap. Also returns whether the window reaches the plan's
    last footstep.
    """
    last = len(footsteps)
    stop = min(last, next_index + params.preview_steps)
    window = []
    prev = stance
    for k in range(next_index, stop):
        T = world_to_placo @ footsteps[k].frame()
        want = Footstep(footsteps[k].side, float(T[0, 3]), float(T[1, 3]), yaw_of(T))
        if prev is not None:
            want = clip_step(prev, want, params)
            prev = want
        window.append(want)
    return window, stop == last
