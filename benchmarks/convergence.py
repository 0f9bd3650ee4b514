"""The paper's claims as curves: success rate against iterations (Theorem 1,
probabilistic completeness) and best cost against planning time (Theorem 2, asymptotic
optimality), both modes, on the bundled grasp scenarios; and the saving of the parallel
composition against its analytic ideal.

    python benchmarks/convergence.py                  # 4 seeds, bundled budgets x 2
    python benchmarks/convergence.py --seeds 20 --iterations-factor 4
    python benchmarks/convergence.py --no-informed    # without informed search

Writes logs/convergence.csv (one row per run and cost improvement) and
logs/convergence.png (matplotlib, the `bench` extra).

The ideal saving: a run at top speed V with acceleration a loses (V - v)^2 / (2 a V)
against cruising for every change between V and speed v. Manipulating for T seconds at
the trim speed v_m instead of standing still covers v_m T metres meanwhile (v_m T / V
seconds less driving) and replaces a stop and a start (2 V / (2 a)) by a slow-down and a
speed-up (2 (V - v_m)^2 / (2 a V)). So ideal saving = v_m T / V + (V^2 - (V - v_m)^2) /
(a V), whatever the path's length, as long as the path reaches V before and after.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
from pathlib import Path

import numpy as np

SCENARIOS = ("mm_table_grasp", "humanoid_remove_object")
MODES = ("parallel", "sequential")
LOGS = Path(__file__).resolve().parent.parent / "logs"


def ideal_saving(top: float, accel: float, trim: float, duration: float) -> float:
    """Seconds the parallel composition saves over stopping to manipulate (see above)."""
    return trim * duration / top + (top * top - (top - trim) ** 2) / (accel * top)


def run(name: str, seeds: int, factor: float, informed: bool = True) -> list[dict]:
    from planner.psearch import PSearch
    from scenarios.problem import build_problem
    from scenarios.schema import load_scenario

    scenario = load_scenario(name)
    iterations = int(scenario.planner.max_iterations * factor)
    runs = []
    for mode in MODES:
        for seed in range(seeds):
            problem, settings = build_problem(scenario, seed=seed, mode=mode,
                                              max_iterations=iterations, time_limit=1e9)
            settings = dataclasses.replace(settings, informed=informed)
            result = PSearch(problem, settings).solve()
            runs.append(dict(scenario=name, mode=mode, seed=seed, iterations=iterations,
                             history=result.cost_history, cost=result.cost,
                             limits=(problem.primitives[0].limits,
                                     problem.primitives[1].task)))
            print(f"{name} {mode} seed {seed}: cost {result.cost:.3f} s after "
                  f"{result.planning_time_s:.1f} s", flush=True)
    return runs


def success_curve(runs: list[dict], grid: np.ndarray) -> np.ndarray:
    first = np.array([r["history"][0][1] if r["history"] else math.inf for r in runs])
    return (first[None, :] <= grid[:, None]).mean(axis=1)


def cost_curve(runs: list[dict], grid: np.ndarray) -> np.ndarray:
    """Mean over runs of the best cost at each time (NaN until every run has one)."""
    out = np.empty((len(runs), grid.size))
    for i, r in enumerate(runs):
        for j, t in enumerate(grid):
            out[i, j] = min((c for time, _, c in r["history"] if time <= t), default=math.nan)
    return out.mean(axis=0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--iterations-factor", type=float, default=2.0,
                        help="iterations as a multiple of the scenario's bundled budget")
    parser.add_argument("--no-informed", dest="informed", action="store_false",
                        help="search without informed sampling and pruning "
                             "(SearchSettings.informed)")
    args = parser.parse_args()
    LOGS.mkdir(exist_ok=True)
    all_runs = {name: run(name, args.seeds, args.iterations_factor, args.informed)
                for name in SCENARIOS}
    with open(LOGS / "convergence.csv", "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["scenario", "mode", "seed", "time_s", "iteration", "cost_s"])
        for runs in all_runs.values():
            for r in runs:
                for time, it, cost in r["history"]:
                    out.writerow([r["scenario"], r["mode"], r["seed"], f"{time:.4f}", it,
                                  f"{cost:.4f}"])
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(SCENARIOS), figsize=(6 * len(SCENARIOS), 8))
    for col, (name, runs) in enumerate(all_runs.items()):
        it_grid = np.linspace(0, runs[0]["iterations"], 200)
        t_end = max(r["history"][-1][0] for r in runs if r["history"])
        t_grid = np.linspace(0, t_end, 200)
        costs = {}
        for mode in MODES:
            mine = [r for r in runs if r["mode"] == mode]
            axes[0, col].plot(it_grid, success_curve(mine, it_grid), label=mode)
            axes[1, col].plot(t_grid, cost_curve(mine, t_grid), label=mode)
            costs[mode] = np.mean([r["cost"] for r in mine])
        loco, task = runs[0]["limits"]
        ideal = ideal_saving(loco.max_speed, loco.max_accel, task.max_base_speed,
                             task.duration)
        ratio = costs["parallel"] / costs["sequential"]
        ideal_ratio = 1 - ideal / costs["sequential"]
        print(f"{name}: converged cost parallel {costs['parallel']:.3f} s, sequential "
              f"{costs['sequential']:.3f} s, ratio {ratio:.3f}; ideal saving {ideal:.3f} s "
              f"(ratio {ideal_ratio:.3f} at this sequential cost)")
        axes[0, col].set(title=f"{name}: success rate", xlabel="iterations",
                         ylabel="share of seeds with a plan")
        axes[1, col].set(title=f"{name}: best cost (mean over seeds)",
                         xlabel="planning time (s)", ylabel="plan duration (s)")
        for ax in axes[:, col]:
            ax.legend()
            ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(LOGS / "convergence.png", dpi=110)
    print(f"wrote {LOGS / 'convergence.csv'} and {LOGS / 'convergence.png'}")


if __name__ == "__main__":
    main()
