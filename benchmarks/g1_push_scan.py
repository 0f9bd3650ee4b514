"""Lateral push margin of the G1 walker at one walking speed: phases of a step x sides.

A straight walk at cruise speed is pushed once on the pelvis, sideways, for 0.1 s, at
`--phases` evenly spaced moments of one step period in the middle of the walk, from the
left and from the right; a case holds if the robot neither falls nor misses the goal
(the physics' verdict). Each impulse in `--impulses` is scanned; the margin is the
largest impulse held at every phase and side.

    .venv/bin/python benchmarks/g1_push_scan.py --speed 0.45 [--impulses 10 12] [--phases 8]
"""

from __future__ import annotations

import argparse

from benchmarks.g1_speed_sweep import gait, walk
from models.g1_params import G1_WALK, G1WalkParams
from sim.humanoid_runner import Push

PUSH_DURATION = 0.1   # s
WALK_LENGTH = 3.0     # m


def push_times(speed: float, params: G1WalkParams, phases: int, length: float) -> list[float]:
    """`phases` moments across one step period, starting at a footfall near mid-walk."""
    t_se, period = params.startend_double_support_duration, params.step_period
    mid = 0.5 * length / speed
    k = max(1, round((mid - t_se) / period))
    t0 = t_se + k * period
    return [t0 + period * j / phases for j in range(phases)]


def scan(speed: float, params: G1WalkParams, impulse: float, phases: int = 8,
         length: float = WALK_LENGTH) -> list[dict]:
    """One row per (phase, side): did the walk survive a lateral push of `impulse` N s."""
    rows = []
    force = impulse / PUSH_DURATION
    for j, t in enumerate(push_times(speed, params, phases, length)):
        for side, sign in (("+y", 1.0), ("-y", -1.0)):
            push = (Push(t=t, force=(0.0, sign * force, 0.0), duration=PUSH_DURATION),)
            row = walk(speed, params, length, pushes=push)
            rows.append({"phase": j / phases, "t": t, "from": side, **row})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, required=True)
    ap.add_argument("--impulses", type=float, nargs="+", default=[10.0])
    ap.add_argument("--phases", type=int, default=8)
    ap.add_argument("--single-support", type=float, default=None)
    ap.add_argument("--double-support-ratio", type=float, default=None)
    ap.add_argument("--current", action="store_true",
                    help="scan models/g1_params.py's gait as it is (no step stretching)")
    args = ap.parse_args()
    params = G1_WALK if args.current else gait(args.speed, args.single_support,
                                               args.double_support_ratio)
    print(f"speed {args.speed:.2f} m/s, step {params.max_step_length:.3f} m every "
          f"{params.step_period:.3f} s")
    for impulse in args.impulses:
        rows = scan(args.speed, params, impulse, args.phases)
        held = sum(r["success"] for r in rows)
        cells = " ".join(f"{r['phase']:.3f}{r['from']}:{'ok' if r['success'] else 'X'}"
                         for r in rows)
        print(f"{impulse:5.1f} N s: {held}/{len(rows)} held  {cells}", flush=True)


if __name__ == "__main__":
    main()
