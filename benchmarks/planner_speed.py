"""Planner speed on the bundled grasp scenarios: iterations per second, time to the first
solution and the plan's cost, both modes; and the compiled kernels' cold-start cost.

    python benchmarks/planner_speed.py                 # seeds 0-3, bundled budgets
    python benchmarks/planner_speed.py --seeds 8 --cold
    python benchmarks/planner_speed.py --cold-only
    python benchmarks/planner_speed.py --iterations 2000   # the issue's budget for both

Times are wall clock and CPU time of this process (on a shared machine the CPU time is
the steadier of the two). `--cold` imports and plans 50 iterations in fresh interpreters:
with an empty numba cache (the raw compile: what a first plan pays when nothing compiled
the kernels before it), after the install's compile filled an empty cache (what `pip
install` runs, build_support/kernel_build.py: what the first `locoman plan` after an
install pays), and once more after that (what every later run pays); and the install's
compile itself.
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
    "print(time.perf_counter() - t, time.process_time())"
)

#: what `pip install` runs (build_support/kernel_build.py)
INSTALL_COMPILE = "from planner.kernel_cache import compile_kernels; compile_kernels()"


def measure(name: str, mode: str, seeds: int, iterations: int | None = None) -> dict:
    from scenarios.problem import plan_scenario
    from scenarios.schema import load_scenario

    scenario = load_scenario(name)
    plan_scenario(scenario, seed=0, mode=mode, max_iterations=20)  # load the kernels
    rows = []
    for seed in range(seeds):
        wall, cpu = time.perf_counter(), time.process_time()
        plan, result = plan_scenario(scenario, seed=seed, mode=mode, max_iterations=iterations)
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


def _cold_plan(cache: str) -> tuple[float, float]:
    """(wall s, CPU s) of a fresh interpreter importing and planning 50 iterations."""
    out = subprocess.run([sys.executable, "-c", COLD_SNIPPET], capture_output=True, text=True,
                         check=True, env=dict(os.environ, NUMBA_CACHE_DIR=cache)).stdout
    wall, cpu = out.split()[-2:]
    return float(wall), float(cpu)


def cold_start() -> dict[str, tuple[float, float]]:
    """(wall s, CPU s) of import + 50 iterations: empty cache, after the install's compile,
    later; and of the install's compile."""
    with tempfile.TemporaryDirectory() as empty, tempfile.TemporaryDirectory() as installed:
        raw = _cold_plan(empty)
        wall, cpu = time.perf_counter(), _children_cpu()
        subprocess.run([sys.executable, "-c", INSTALL_COMPILE], capture_output=True,
                       check=True, env=dict(os.environ, NUMBA_CACHE_DIR=installed))
        install = (time.perf_counter() - wall, _children_cpu() - cpu)
        return {"empty cache (raw compile)": raw,
                "the install's compile (pip install)": install,
                "first plan after the install": _cold_plan(installed),
                "a later plan": _cold_plan(installed)}


def _children_cpu() -> float:
    times = os.times()
    return times.children_user + times.children_system


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--iterations", type=int, default=None,
                        help="iterations per plan (default: each scenario's own budget)")
    parser.add_argument("--cold", action="store_true", help="also measure the cold start")
    parser.add_argument("--cold-only", action="store_true", help="only the cold start")
    args = parser.parse_args()
    if args.cold_only:
        return print_cold_start()
    print(f"{'scenario':<24} {'mode':<10} {'it':>5} {'wall s':>7} {'cpu s':>7} {'it/s':>6} "
          f"{'first s':>8} {'cost s':>7} {'found':>6} {'by time':>7}")
    for name in SCENARIOS:
        for mode in MODES:
            r = measure(name, mode, args.seeds, args.iterations)
            print(f"{r['scenario']:<24} {r['mode']:<10} {r['iterations']:>5} {r['wall_s']:>7.2f} "
                  f"{r['cpu_s']:>7.2f} {r['it_per_s']:>6.0f} {r['first_s']:>8.3f} "
                  f"{r['cost']:>7.2f} {r['found']:>3}/{r['seeds']:<2} {r['by_time']:>7}",
                  flush=True)
    if args.cold:
        print_cold_start()


def print_cold_start() -> None:
    print("import + 50 iterations of mm_table_grasp, fresh interpreter:")
    for what, (wall, cpu) in cold_start().items():
        print(f"  {what:<36} {wall:6.2f} s wall {cpu:6.2f} s CPU", flush=True)


if __name__ == "__main__":
    main()
