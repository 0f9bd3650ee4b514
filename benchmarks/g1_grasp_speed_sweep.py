"""The G1's grasp while walking past the table, over walking speed: success rate per speed.

Episodes are hand-built straight passes of scenarios/humanoid_remove_object.toml
(`sim.episodes.hand_plans.manipulation_walk_plan`, the shape of the planner's parallel plans): the
walk slows to the tested speed, tau rises over the manipulation's duration while it walks
on, then the walk goes on to the goal. Per episode the moment tau starts rising is timed
so that the pelvis passes the box at close_tau, jittered by +-`--jitter` m (the planner's
timing is not exact either), and the box itself is shifted along the table by up to
+-2 cm. The verdict is the physics' (sim/humanoid_metrics.py: held, lifted, at the goal,
no fall, no collision). models/g1_arm.py's max_base_speed is read from this table.

    .venv/bin/python benchmarks/g1_grasp_speed_sweep.py --speeds 0.1 0.15 0.2 --runs 10
"""

from __future__ import annotations

import argparse

import numpy as np

from models.g1_arm import G1_MANIPULATION
from models.g1_params import G1_WALK
from scenarios.schema import Scenario, load_scenario
from sim.episodes.hand_plans import manipulation_walk_plan
from sim.humanoid_runner import simulate_humanoid

SCENARIO = "humanoid_remove_object"
HAND_AHEAD = 0.0     # m: where along the walk, relative to the pelvis, the hand closes


def episode(scenario: Scenario, speed: float, x_offset: float, box_shift: float) -> dict:
    """One pass at `speed`; tau starts so the pelvis is at the box (+x_offset) at close."""
    m = G1_MANIPULATION
    box_x = scenario.object.position[0] - scenario.start.x
    x_tau = box_x - HAND_AHEAD - speed * m.close_tau * m.duration + x_offset
    cruise = max(G1_WALK.max_speed * 0.9, speed)
    plan = manipulation_walk_plan(scenario.goal.x - scenario.start.x, x_tau, cruise, speed,
                                  0.75 * G1_WALK.max_accel, m.duration,
                                  start=(scenario.start.x, scenario.start.y))
    run = simulate_humanoid(scenario, plan, object_shift=(box_shift, 0.0, 0.0))
    r = run.result
    t_weld = run.grasp.activation_time if run.grasp.activations else None
    return {"success": r.success, "failure": r.failure, "fell": r.fell,
            "weld_t": t_weld, "v_at_weld": plan.at(t_weld).v if t_weld is not None else None,
            "wall_s": r.wall_time_s}


def sweep(speeds: list[float], runs: int, jitter: float, seed: int = 0) -> list[dict]:
    scenario = load_scenario(SCENARIO)
    rng = np.random.default_rng(seed)
    rows = []
    for v in speeds:
        results = [episode(scenario, v, float(rng.uniform(-jitter, jitter)),
                           float(rng.uniform(-0.02, 0.02))) for _ in range(runs)]
        ok = sum(r["success"] for r in results)
        fails: dict[str, int] = {}
        for r in results:
            if not r["success"]:
                fails[r["failure"]] = fails.get(r["failure"], 0) + 1
        rows.append({"speed": v, "runs": runs, "success": ok, "rate": ok / runs,
                     "fell": sum(r["fell"] for r in results), "failures": fails})
        print(f"| {v:.2f} | {ok}/{runs} | {ok / runs:.2f} | {rows[-1]['fell']} | {fails} |",
              flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.10, 0.15, 0.20, 0.25])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--jitter", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print("| walking speed m/s | taken | rate | falls | failures |")
    print("|---|---|---|---|---|")
    sweep(args.speeds, args.runs, args.jitter, args.seed)


if __name__ == "__main__":
    main()
