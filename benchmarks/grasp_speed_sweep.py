"""Grasp-while-driving capability of the mobile manipulator: base speed -> success, grasp time.

Per base speed, `--runs` passes of sim/episodes/grasp_pass.py (the object jittered +-2 cm off the
position the plan was timed for, the path's lateral distance to it drawn from 0.25-0.30 m;
run i uses seed i at every speed, so the speeds see the same geometry). Success is judged
from MuJoCo state. The table goes to logs/grasp_speed_sweep.{csv,json} and stdout; the
highest speed with >= 95% success is what models/mobile_manipulator_params.py may let the
planner use (ManipulationParams.max_base_speed).

    .venv/bin/python benchmarks/grasp_speed_sweep.py [--runs N] [--speeds 0.1,0.2] [--jobs J]
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from sim.episodes.grasp_pass import JITTER, MASS, PassCase, PassOutcome, run_pass

SPEEDS = (0.05, 0.10, 0.15, 0.20, 0.25, 0.30)
REQUIRED_RATE = 0.95
LOGS = Path(__file__).resolve().parents[1] / "logs"


def _row(speed: float, outcomes: list[PassOutcome]) -> dict:
    ok = [o for o in outcomes if o.success]
    times = [o.grasp_time_s for o in ok if o.grasp_time_s is not None]
    rel = [o.grasp_rel_speed for o in outcomes if o.grasp_rel_speed is not None]
    failures = Counter(o.failure for o in outcomes if not o.success)
    return {
        "speed": speed, "runs": len(outcomes), "successes": len(ok),
        "success_rate": len(ok) / len(outcomes),
        "grasp_time_mean_s": float(np.mean(times)) if times else None,
        "grasp_time_max_s": float(np.max(times)) if times else None,
        "rel_speed_mean": float(np.mean(rel)) if rel else None,
        "rel_speed_max": float(np.max(rel)) if rel else None,
        "failures": dict(sorted(failures.items())),
        "failed_seeds": [i for i, o in enumerate(outcomes) if not o.success],
    }


def sweep(speeds: tuple[float, ...], runs: int, jobs: int = 1, jitter: float = JITTER,
          mass: float = MASS) -> list[dict]:
    cases = [PassCase.draw(s, seed, jitter, mass) for s in speeds for seed in range(runs)]
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            outcomes = list(pool.map(run_pass, cases))
    else:
        outcomes = [run_pass(c) for c in cases]
    return [_row(s, outcomes[i * runs:(i + 1) * runs]) for i, s in enumerate(speeds)]


def chosen_speed(rows: list[dict]) -> float | None:
    """The highest speed whose success rate, and every slower one's, is >= 95%."""
    best = None
    for row in sorted(rows, key=lambda r: r["speed"]):
        if row["success_rate"] < REQUIRED_RATE:
            break
        best = row["speed"]
    return best


def _fmt(v: float | None, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def print_table(rows: list[dict]) -> None:
    print(f"{'speed':>6} {'ok/runs':>8} {'rate':>5} {'grasp_s':>8} {'max_s':>6} "
          f"{'rel_v':>6} {'rel_max':>7}  failures")
    for r in rows:
        fails = ", ".join(f"{k} {v}" for k, v in r["failures"].items())
        print(f"{r['speed']:6.2f} {r['successes']:>3}/{r['runs']:<4} {r['success_rate']:5.2f} "
              f"{_fmt(r['grasp_time_mean_s'], '8.2f')} {_fmt(r['grasp_time_max_s'], '6.2f')} "
              f"{_fmt(r['rel_speed_mean'], '6.3f')} {_fmt(r['rel_speed_max'], '7.3f')}  {fails}")


def _speeds(text: str) -> tuple[float, ...]:
    try:
        speeds = tuple(float(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--speeds: not a comma-separated list of m/s: "
                                         f"{text!r}") from None
    if not speeds or any(not 0.0 < s <= 0.5 for s in speeds):
        raise argparse.ArgumentTypeError(f"--speeds: each speed must lie in (0, 0.5] m/s: "
                                         f"{text!r}")
    return speeds


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, not {text!r}")
    return n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=_positive, default=20, help="episodes per speed")
    ap.add_argument("--speeds", type=_speeds, default=SPEEDS, help="comma-separated m/s")
    ap.add_argument("--jitter", type=float, default=JITTER,
                    help="m, object off the planned position in x and y (uniform +-)")
    ap.add_argument("--mass", type=float, default=MASS, help="kg, the box's mass")
    ap.add_argument("--jobs", type=_positive, default=1, help="worker processes")
    ap.add_argument("--out", default=str(LOGS / "grasp_speed_sweep"),
                    help="output path without extension (.csv and .json are written)")
    args = ap.parse_args(argv)
    if not 0.0 <= args.jitter <= 0.1:
        ap.error(f"--jitter must lie in [0, 0.1] m, not {args.jitter}")
    if not 0.0 < args.mass <= 1.0:
        ap.error(f"--mass must lie in (0, 1] kg, not {args.mass}")
    rows = sweep(args.speeds, args.runs, args.jobs, args.jitter, args.mass)
    print_table(rows)
    best = chosen_speed(rows)
    print(f"highest speed with >= {REQUIRED_RATE:.0%} success: "
          f"{'none' if best is None else f'{best:.2f} m/s'}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%MZ")
    out.with_suffix(".json").write_text(json.dumps(
        {"date": stamp, "runs": args.runs, "jitter_m": args.jitter, "mass_kg": args.mass,
         "chosen_speed": best, "rows": rows}, indent=1))
    with out.with_suffix(".csv").open("w", newline="") as f:
        fields = [k for k in rows[0] if k not in ("failures", "failed_seeds")] + ["failures"]
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        for r in rows:
            writer.writerow({**r, "failures": ";".join(f"{k}:{v}"
                                                        for k, v in r["failures"].items())})
    print(f"wrote {out.with_suffix('.csv')} and {out.with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
