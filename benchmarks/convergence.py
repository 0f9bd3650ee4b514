"""The paper's claims as curves: success rate against iterations (Theorem 1,
probabilistic completeness) and best cost against planning time (Theorem 2, asymptotic
optimality), both modes, on the bundled grasp scenarios; and the saving of the parallel
composition against its analytic ideal.

    python benchmarks/convergence.py                  # 4 seeds, bundled budgets x 2
    python benchmarks/convergence.py --seeds 20 --iterations-factor 3 --workers 2
    python benchmarks/convergence.py --scenarios mm_table_grasp --checkpoints 700 2000
    python benchmarks/convergence.py --no-informed    # without informed search

Writes logs/convergence.csv (one row per run and cost improvement: planning time,
iteration, cost), logs/convergence_runs.csv (one row per run: cost at each checkpoint,
CPU seconds per iteration) and logs/convergence.png (matplotlib, the `bench` extra);
`--name` renames them.
Planning time depends on the machine's load; iterations do not (a search's first N
iterations are the same whatever follows), so the convergence summary is per
iteration checkpoint, and the CPU time per iteration converts it to seconds on an idle
core. Per checkpoint and mode it prints the seeds with a plan, the mean cost, its spread
over seeds ((max - min) / mean) and the worst seed's gap to the best cost any run of the
mode reached (`--reference` lowers that reference to a cost found elsewhere, e.g. in a
long run).

The ideal saving: a run at top speed V with acceleration a loses (V - v)^2 / (2 a V)
against cruising for every change between V and speed v. Manipulating for T seconds at
the trim speed v_m instead of standing still covers v_m T metres meanwhile (v_m T / V
seconds less driving) and replaces a stop and a start (2 V / (2 a)) by a slow-down and a
speed-up (2 (V - v_m)^2 / (2 a V)). So ideal saving = v_m T / V + (V^2 - (V - v_m)^2) /
(a V), whatever the path's length, as long as the path reaches V before and after. The
ideal ratio is 1 - saving / (the mean converged sequential cost).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

SCENARIOS = ("mm_table_grasp", "humanoid_remove_object")
MODES = ("parallel", "sequential")
LOGS = Path(__file__).resolve().parent.parent / "logs"


def ideal_saving(top: float, accel: float, trim: float, duration: float) -> float:
    """Seconds the parallel composition saves over stopping to manipulate (see above)."""
    return trim * duration / top + (top * top - (top - trim) ** 2) / (accel * top)


def one_run(job: tuple[str, str, int, int, bool]) -> dict:
    """One search; its cost history with the CPU time of each improvement."""
    from planner.psearch import PSearch
    from scenarios.problem import build_problem
    from scenarios.schema import load_scenario

    name, mode, seed, iterations, informed = job
    problem, settings = build_problem(load_scenario(name), seed=seed, mode=mode,
                                      max_iterations=iterations, time_limit=1e9)
    settings = dataclasses.replace(settings, informed=informed)
    cpu0 = time.process_time()
    result = PSearch(problem, settings).solve()
    cpu = time.process_time() - cpu0
    loco, task = problem.primitives[0].limits, problem.primitives[1].task
    return dict(scenario=name, mode=mode, seed=seed, iterations=iterations,
                history=result.cost_history, cost=result.cost, cpu_s=cpu,
                wall_s=result.planning_time_s,
                ideal=ideal_saving(loco.max_speed, loco.max_accel, task.max_base_speed,
                                   task.duration))


def cost_at(history: list[tuple[float, int, float]], iteration: float = math.inf,
            seconds: float = math.inf) -> float:
    """The best cost after `iteration` iterations and `seconds` of planning."""
    return min((c for t, it, c in history if it <= iteration and t <= seconds),
               default=math.inf)


def success_curve(runs: list[dict], grid: np.ndarray) -> np.ndarray:
    first = np.array([r["history"][0][1] if r["history"] else math.inf for r in runs])
    return (first[None, :] <= grid[:, None]).mean(axis=1)


def cost_curve(runs: list[dict], grid: np.ndarray) -> np.ndarray:
    """Mean over runs of the best cost at each time (NaN until every run has one)."""
    out = np.array([[cost_at(r["history"], seconds=t) for t in grid] for r in runs])
    out[~np.isfinite(out)] = np.nan
    return out.mean(axis=0)


def summary(runs: list[dict], checkpoints: list[int], reference: float) -> list[str]:
    """Per checkpoint: seeds with a plan, mean cost, spread, worst gap to the best."""
    finals = [r["cost"] for r in runs if math.isfinite(r["cost"])]
    best = min([reference, *finals])
    lines = []
    for it in checkpoints:
        c = np.array([cost_at(r["history"], it) for r in runs])
        found = np.isfinite(c)
        if not found.any():
            lines.append(f"  {it:6d} it: no plan in {c.size} runs")
            continue
        mean = c[found].mean()
        spread = (c[found].max() - c[found].min()) / mean
        gap = c[found].max() / best - 1
        within = np.count_nonzero(c[found] <= 1.02 * best)
        lines.append(f"  {it:6d} it: found {found.sum()}/{c.size}, mean {mean:.3f} s, "
                     f"min {c[found].min():.3f}, max {c[found].max():.3f}, spread "
                     f"{100 * spread:.1f}%, worst {100 * gap:+.1f}% over the best "
                     f"{best:.3f} s, {within} within 2%")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    parser.add_argument("--iterations-factor", type=float, default=2.0,
                        help="iterations as a multiple of the scenario's bundled budget")
    parser.add_argument("--checkpoints", type=int, nargs="+", default=[700, 2000, 6000],
                        help="iteration counts the summary reports (the run's own added)")
    parser.add_argument("--reference", type=float, default=math.inf,
                        help="a best parallel cost found elsewhere (a long run), seconds")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--name", default="convergence",
                        help="stem of the files written under logs/")
    parser.add_argument("--no-informed", dest="informed", action="store_false",
                        help="search without informed sampling and pruning "
                             "(SearchSettings.informed)")
    args = parser.parse_args()
    from scenarios.schema import load_scenario

    jobs = []
    for name in args.scenarios:
        iterations = int(load_scenario(name).planner.max_iterations * args.iterations_factor)
        jobs += [(name, mode, seed, iterations, args.informed)
                 for mode in MODES for seed in range(args.seeds)]
    all_runs: dict[str, list[dict]] = {name: [] for name in args.scenarios}
    with ProcessPoolExecutor(args.workers) as pool:
        for r in pool.map(one_run, jobs):
            all_runs[r["scenario"]].append(r)
            print(f"{r['scenario']} {r['mode']} seed {r['seed']}: cost {r['cost']:.3f} s, "
                  f"{r['cpu_s']:.1f} s CPU for {r['iterations']} iterations", flush=True)
    LOGS.mkdir(exist_ok=True)
    with open(LOGS / f"{args.name}.csv", "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["scenario", "mode", "seed", "time_s", "iteration", "cost_s"])
        for runs in all_runs.values():
            for r in runs:
                for t, it, cost in r["history"]:
                    out.writerow([r["scenario"], r["mode"], r["seed"], f"{t:.4f}", it,
                                  f"{cost:.4f}"])
    with open(LOGS / f"{args.name}_runs.csv", "w", newline="") as f:
        out = csv.writer(f)
        marks = sorted(set(args.checkpoints))
        out.writerow(["scenario", "mode", "seed", "iterations", "cpu_s", "cpu_ms_per_it",
                      *[f"cost_at_{m}" for m in marks], "cost_s"])
        for runs in all_runs.values():
            for r in runs:
                out.writerow([r["scenario"], r["mode"], r["seed"], r["iterations"],
                              f"{r['cpu_s']:.2f}", f"{1e3 * r['cpu_s'] / r['iterations']:.3f}",
                              *[f"{cost_at(r['history'], m):.4f}" for m in marks],
                              f"{r['cost']:.4f}"])
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(all_runs), figsize=(6 * len(all_runs), 8), squeeze=False)
    for col, (name, runs) in enumerate(all_runs.items()):
        iterations = runs[0]["iterations"]
        marks = sorted({m for m in args.checkpoints if m < iterations} | {iterations})
        it_grid = np.linspace(0, iterations, 200)
        t_end = max(r["history"][-1][0] for r in runs if r["history"])
        t_grid = np.linspace(0, t_end, 200)
        costs = {}
        for mode in MODES:
            mine = [r for r in runs if r["mode"] == mode]
            axes[0, col].plot(it_grid, success_curve(mine, it_grid), label=mode)
            axes[1, col].plot(t_grid, cost_curve(mine, t_grid), label=mode)
            found = [r["cost"] for r in mine if math.isfinite(r["cost"])]
            costs[mode] = np.mean(found) if found else math.inf
            ms = 1e3 * np.median([r["cpu_s"] / r["iterations"] for r in mine])
            print(f"{name} {mode}: {ms:.2f} ms CPU per iteration (median over seeds)")
            ref = args.reference if mode == "parallel" else math.inf
            print("\n".join(summary(mine, marks, ref)))
        ideal = runs[0]["ideal"]
        ratio = costs["parallel"] / costs["sequential"]
        ideal_ratio = 1 - ideal / costs["sequential"]
        print(f"{name}: converged cost parallel {costs['parallel']:.3f} s, sequential "
              f"{costs['sequential']:.3f} s, ratio {ratio:.3f}; ideal saving {ideal:.3f} s "
              f"(ratio {ideal_ratio:.3f} at this sequential cost, "
              f"{100 * (ratio - ideal_ratio):+.1f} points)")
        axes[0, col].set(title=f"{name}: success rate", xlabel="iterations",
                         ylabel="share of seeds with a plan")
        axes[1, col].set(title=f"{name}: best cost (mean over seeds)",
                         xlabel="planning time (s)", ylabel="plan duration (s)")
        for ax in axes[:, col]:
            ax.legend()
            ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(LOGS / f"{args.name}.png", dpi=110)
    print(f"wrote {LOGS / args.name}.csv, _runs.csv and .png")


if __name__ == "__main__":
    main()
