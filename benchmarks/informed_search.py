"""The effect of informed search (planner/informed.py) on plan cost: the same code with
`SearchSettings.informed` off and on, over seeds, both modes, at multiples of the
scenario's bundled iteration budget.

    python benchmarks/informed_search.py mm_table_grasp --seeds 10 --factors 1 2 5

One run per (mode, seed, setting) at the largest factor; the cost at a smaller budget is
read from its cost history (a search's first N iterations do not depend on how many
follow). Prints, per budget, the mean cost, its spread over seeds ((max - min) / mean)
and the parallel/sequential ratio; writes logs/informed_search_<scenario>_<settings>.csv.
The cost after 1 s of planning depends on the machine's load: compare it within one run
only.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

MODES = ("parallel", "sequential")
LOGS = Path(__file__).resolve().parent.parent / "logs"


def cost_at(history: list[tuple[float, int, float]], iteration: float = math.inf,
            seconds: float = math.inf) -> float:
    """The best cost after `iteration` iterations and `seconds` of planning."""
    return min((c for t, it, c in history if it <= iteration and t <= seconds),
               default=math.inf)


def one_run(job: tuple[str, str, int, bool, int]) -> dict:
    from planner.psearch import PSearch
    from scenarios.problem import build_problem
    from scenarios.schema import load_scenario

    name, mode, seed, informed, iterations = job
    problem, settings = build_problem(load_scenario(name), seed=seed, mode=mode,
                                      max_iterations=iterations, time_limit=1e9)
    settings = dataclasses.replace(settings, informed=informed)
    result = PSearch(problem, settings).solve()
    return dict(scenario=name, mode=mode, seed=seed, informed=informed,
                history=result.cost_history, nodes=len(result.tree),
                planning_time_s=result.planning_time_s)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--factors", type=float, nargs="+", default=[1.0, 2.0, 5.0])
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--settings", choices=("both", "on", "off"), default="both")
    args = parser.parse_args()
    from scenarios.schema import load_scenario

    budget = load_scenario(args.scenario).planner.max_iterations
    iterations = int(round(max(args.factors) * budget))
    flags = {"both": (False, True), "on": (True,), "off": (False,)}[args.settings]
    jobs = [(args.scenario, mode, seed, flag, iterations)
            for flag in flags for mode in MODES for seed in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        runs = []
        for r in pool.map(one_run, jobs):
            runs.append(r)
            print(f"{r['mode']} seed {r['seed']} informed={r['informed']}: "
                  f"{cost_at(r['history']):.3f} s, {r['nodes']} nodes, "
                  f"{r['planning_time_s']:.1f} s", flush=True)
    LOGS.mkdir(exist_ok=True)
    out = LOGS / f"informed_search_{args.scenario}_{args.settings}.csv"
    budgets = [int(round(f * budget)) for f in args.factors]
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["scenario", "mode", "seed", "informed", "cost_after_1s",
                    *[f"cost_at_{b}" for b in budgets], "planning_time_s", "nodes"])
        for r in runs:
            w.writerow([r["scenario"], r["mode"], r["seed"], r["informed"],
                        f"{cost_at(r['history'], seconds=1.0):.4f}",
                        *[f"{cost_at(r['history'], b):.4f}" for b in budgets],
                        f"{r['planning_time_s']:.2f}", r["nodes"]])
    for flag in flags:
        for b in budgets:
            means = {}
            for mode in MODES:
                c = np.array([cost_at(r["history"], b) for r in runs
                              if r["mode"] == mode and r["informed"] == flag])
                found = np.isfinite(c)
                means[mode] = c[found].mean() if found.any() else math.inf
                spread = (c[found].max() - c[found].min()) / means[mode] if found.any() \
                    else math.nan
                print(f"informed={flag} {b} it {mode}: found {found.sum()}/{c.size}, mean "
                      f"{means[mode]:.3f} s, min {c[found].min():.3f}, max "
                      f"{c[found].max():.3f}, spread {100 * spread:.1f}%")
            print(f"informed={flag} {b} it parallel/sequential "
                  f"{means['parallel'] / means['sequential']:.3f}")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
