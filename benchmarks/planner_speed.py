"""Planner speed on the bundled grasp scenarios: iterations per second, time to the first
solution and the plan's cost, both modes; and the compiled kernels' cold-start cost.

    python benchmarks/planner_speed.py                 # seeds 0-3, bundled budgets
    python benchmarks/planner_speed.py --seeds 8 --cold

Times are wall clock and CPU time of this process (on a shared machine the CPU time is
the steadier of the two). `--cold` plans once in a fresh interpreter with an empty numba
cache (what the first `locoman plan` after an install pays) and once more with the cache
it left (what every later run pays).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

SCENARIOS = ("mm_table_grasp", "humanoid_remove_object")
MODES = ("parallel", "sequential")
COLD_SNIPPET = (
    "import time; t = time.perf_counter(); "
    "from scenarios.schema import load_scenario; from scenarios.problem import plan_scenario; "
    "plan_scenario(load_scenario('mm_table_grasp'), seed=0, max_iterations=50); "
    "print(time.perf_counter() - t)"
)


def measure(name: str, mode: str, seeds: int) -> dict:
    from scenarios.problem import plan_scenario
    from scenarios.schema import load_scenario

    scenario = load_scenario(name)
    plan_scenario(scenario, seed=0, mode=mode, max_iterations=20)  # load the kernels
    rows = []
    for seed in range(seeds):
        wall, cpu = time.perf_counter(), time.process_time()
        plan, result = plan_scenario(scenario, seed=seed, mode=mode)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        rows.append(dict(wall=wall, cpu=cpu, it=result.iterations, cost=result.cost,
                         first=result.first_solution_time_s, stopped=result.stopped_by))
    return dict(
        scenario=name, mode=mode, seeds=seeds, iterations=rows[0]["it"],
        wall_s=statistics.median(r["wall"] for r in rows),
        cpu_s=statistics.median(r["cpu"] for r in rows),
        it_per_s=statistics.median(r["it"] / r["wall"] for r in rows),
        first_s=statistics.median(r["first"] for r in rows),
        cost=statistics.mean(r["cost"] for r in rows),
        found=sum(r["cost"] < float("inf") for r in rows),
        by_time=sum(r["stopped"] == "time_limit" for r in rows))


def cold_start() -> tuple[float, float]:
    """Seconds to import and plan 50 iterations, with an empty numba cache and again."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        times = [float(subprocess.run([sys.executable, "-c", COLD_SNIPPET], env=env,
                                      capture_output=True, text=True, check=True).stdout)
                 for _ in range(2)]
    return times[0], times[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--cold", action="store_true", help="also measure the cold start")
    args = parser.parse_args()
    print(f"{'scenario':<24} {'mode':<10} {'it':>5} {'wall s':>7} {'cpu s':>7} {'it/s':>6} "
          f"{'first s':>8} {'cost s':>7} {'found':>6} {'by time':>7}")
    for name in SCENARIOS:
        for mode in MODES:
            r = measure(name, mode, args.seeds)
            print(f"{r['scenario']:<24} {r['mode']:<10} {r['iterations']:>5} {r['wall_s']:>7.2f} "
                  f"{r['cpu_s']:>7.2f} {r['it_per_s']:>6.0f} {r['first_s']:>8.3f} "
                  f"{r['cost']:>7.2f} {r['found']:>3}/{r['seeds']:<2} {r['by_time']:>7}",
                  flush=True)
    if args.cold:
        cold, warm = cold_start()
        print(f"import + 50 iterations: {cold:.2f} s with an empty numba cache, "
              f"{warm:.2f} s with the cache it left")


if __name__ == "__main__":
    main()
