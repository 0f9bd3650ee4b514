"""How fast the G1 walker walks: 5 m straight walks over plan speeds and gait settings.

Each case walks a rest-to-rest straight line (trapezoid at `max_accel`) with a gait whose
step length is the cruise speed times the step period; the verdict comes from the physics
(no fall, pelvis within the goal tolerance). The largest speed that holds, with its gait,
is what models/g1_params.py may promise the planner.

    .venv/bin/python benchmarks/g1_speed_sweep.py --speeds 0.2 0.3 0.35 0.4 \
        [--single-support 0.4] [--double-support-ratio 0.25] [--length 5]
"""

from __future__ import annotations

import argparse
import dataclasses
import math

from models.g1_params import G1_WALK, G1WalkParams
from scenarios.schema import Goal, Scenario, Start, Workspace
from sim.episodes.hand_plans import unicycle_plan
from sim.humanoid_runner import simulate_humanoid

TOLERANCE = 0.15   # m, the scenarios' goal tolerance


def gait(speed: float, single_support: float | None = None,
         double_support_ratio: float | None = None, base: G1WalkParams = G1_WALK
         ) -> G1WalkParams:
    """`base` with the step period changed (if asked) and steps long enough for `speed`."""
    ss = base.single_support_duration if single_support is None else single_support
    ratio = base.double_support_ratio if double_support_ratio is None else double_support_ratio
    p = dataclasses.replace(base, single_support_duration=ss, double_support_ratio=ratio,
                            planned_timesteps=math.ceil(base.planned_timesteps
                                                        * base.planning_dt
                                                        * base.single_support_timesteps / ss))
    step = max(base.max_step_length, speed * p.step_period)
    accel = max(base.max_accel, step / p.step_period ** 2)  # a full step change per step
    return dataclasses.replace(p, max_step_length=step, max_accel=accel, max_speed=0.0,
                               max_turn_rate=0.0)


def straight_scenario(length: float) -> Scenario:
    return Scenario(name="g1_speed_sweep", robot="humanoid",
                    workspace=Workspace((-1.0, length + 1.0), (-2.0, 2.0)),
                    start=Start(0.0, 0.0, 0.0),
                    goal=Goal(length, 0.0, tau=0.0, tolerance=TOLERANCE), obstacles=())


def walk(speed: float, params: G1WalkParams, length: float = 5.0, pushes=()) -> dict:
    """One straight walk; the physics' verdict and a few measures."""
    plan = unicycle_plan([("line", length)], speed, 0.75 * params.max_accel,
                          params.max_turn_rate)
    run = simulate_humanoid(straight_scenario(length), plan, params=params, pushes=pushes)
    r = run.result
    return {"speed": speed, "success": r.success, "fell": r.fell,
            "goal_error_m": r.goal_error_m, "failure": r.failure,
            "max_tilt": run.max_tilt, "plan_s": plan.duration, "wall_s": r.wall_time_s,
            "replans": run.walker.replans, "drift": run.walker.drift_corrections}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.2, 0.3, 0.35, 0.4])
    ap.add_argument("--single-support", type=float, default=None)
    ap.add_argument("--double-support-ratio", type=float, default=None)
    ap.add_argument("--length", type=float, default=5.0)
    args = ap.parse_args()
    print("| speed m/s | step period s | step m | result | goal error m | max tilt rad "
          "| re-plans | drift | wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for v in args.speeds:
        p = gait(v, args.single_support, args.double_support_ratio)
        row = walk(v, p, args.length)
        verdict = "ok" if row["success"] else row["failure"]
        print(f"| {v:.2f} | {p.step_period:.3f} | {p.max_step_length:.3f} | {verdict} "
              f"| {row['goal_error_m']:.3f} | {row['max_tilt']:.3f} | {row['replans']} "
              f"| {row['drift']} | {row['wall_s']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
