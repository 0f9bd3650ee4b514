"""P-Search* versus OMPL RRTstar on the same 4-D locomotion problem, side by side.

Both planners see exactly the reference problem of shared/notes/rerun-and-ompl.md: a disc
of radius 0.17 m in a 5 x 5 m room with three boxes, state [x y theta v] as a plain
Euclidean box, path-length cost, goal ball of 0.05, k-nearest RRT* with rewire factor 1.1,
goal bias 0.05 and range 0.2 * maximum extent. P-Search* runs with one StraightLine
primitive (so it is an RRT* here); what differs is the implementation: exact swept-disc
segment checks (compiled) and a compiled grid neighbour index (planner/neighbour_index.py,
from 2048 nodes on) against OMPL's C++ loop, its nearest-neighbour structure and a Python
validity checker called every 0.005 * extent.

Why one process per (planner, seed, budget): `ou.RNG.setSeed` only takes once per
process, and a fresh interpreter gives both planners the same cold start. Runs go one at
a time (multiprocessing 'spawn') so they never compete for the machine's cores.

Both use OMPL's k-nearest rule, k = ceil(1.1 * 2^(d+1) e (1 + 1/d) ln(n+1)) (about 1,000
neighbours here), drop neighbours beyond the range, and stop goal biasing once a goal
vertex exists. What remains different is the work per iteration: P-Search*'s
ChooseParent and Rewire each judge the whole Near set (k exceeds the tree until ~600
nodes, so Near is every node within range) in one compiled call (StraightLine's
`choose_parent` and `rewiring`), and around them its loop makes a few dozen
Python-level calls per iteration.

Two measurements:
- Budget runs (`--seeds`, `--budgets`): vertices and cost after each budget. Vertices are
  OMPL's PlannerData vertex count and len(tree) for P-Search*; vertices/s is vertices
  over the budget. Their first solution (wall time from the call to solve(); OMPL's
  stamped by a termination condition polling `planner.bestCost()` once per iteration,
  P-Search*'s own `first_solution_time_s` plus the set-up before its clock) is shown in
  the table only: it is no ratio, see the next.
- First-solution runs (`--first-seeds`, 30 by default): seeds 1-N for each planner, each
  run stopping at its first solution (P-Search*: `iterations_after_solution=0`; OMPL:
  the termination condition returns true once the best cost is finite), so they are
  cheap. The time is the CPU time of the solve() call, which ends right after that
  iteration on both sides. Nothing differs between the planners but the implementation:
  the same goal bias (drawn only while no goal vertex exists), the same range, no direct
  goal connection (a BallGoal offers none), so the number of iterations to the first
  solution is a draw from the same distribution on both sides. That number spreads
  from ~100 to ~900 per seed, and equal seeds are not equal draws (the random streams
  differ): with five seeds the median of either side is mostly luck (seeds 1-5 need
  530 and 390). Hence the summary puts beside the time ratio what it is made of: the
  median iterations to the first solution and the CPU time per iteration up to it (all
  runs' time over all their iterations), and a 90% bootstrap interval of the time
  ratio (seeds resampled apart for each planner).

The last line is machine-readable; `vertices_per_s_ratio` uses the longest budget,
`cost_ratio_<b>s` exists for every budget (1 s and 5 s by default), `first_solution_ratio`
(with `first_solution_seeds`, `_p05`, `_p95`), `iterations_to_first_ratio` and
`time_per_iteration_ratio` come from the first-solution runs. All ratios are P-Search*
over OMPL, of medians but the time per iteration.

    .venv/bin/python benchmarks/planner_vs_ompl.py [--seeds 5] [--budgets 1 5]
        [--first-seeds 30] [--quick]
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import statistics
import time
from typing import Any

import numpy as np

RADIUS = 0.17
ROOM = 5.0
BOXES = ((1.5, 0.0, 2.0, 3.5), (3.0, 1.5, 3.5, 5.0), (3.9, 2.8, 4.3, 3.2))  # x0 y0 x1 y1
BOUNDS = ((0.0, ROOM), (0.0, ROOM), (-math.pi, math.pi), (0.0, 0.5))
START = (0.5, 0.5, 0.0, 0.0)
GOAL = (4.5, 4.5, math.pi / 2, 0.0)
GOAL_TOLERANCE = 0.05
GOAL_BIAS = 0.05
REWIRE_FACTOR = 1.1
CHECK_RESOLUTION = 0.005  # OMPL's share of the maximum extent between checked states
RANGE_SHARE = 0.2  # OMPL's default steering range: this share of the maximum extent
PLANNERS = ("psearch", "ompl")
FIRST_SOLUTION_CAP = 30.0  # seconds: a first-solution run that finds none stops here

Run = dict[str, Any]


def max_extent() -> float:
    """The diagonal of the state box, which OMPL's RealVectorStateSpace reports."""
    return math.sqrt(sum((hi - lo) ** 2 for lo, hi in BOUNDS))


def run_psearch(seed: int, budget: float, first_only: bool = False) -> Run:
    """P-Search* with a single straight-line primitive: the same RRT* OMPL runs.
    `first_only`: stop at the first solution (`budget` is then only a cap)."""
    from planner.psearch import PSearch, SearchSettings

    ps = PSearch(reference_problem(), SearchSettings(
        seed=seed, time_limit=budget, max_iterations=10**9, neighbours="k_nearest",
        goal_bias=GOAL_BIAS, rewire_factor=REWIRE_FACTOR, max_neighbours=10**9,
        neighbour_range=RANGE_SHARE * max_extent(),
        iterations_after_solution=0 if first_only else None))
    cpu, t0 = time.process_time(), time.perf_counter()
    r = ps.solve()
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu
    setup = wall - r.planning_time_s  # our call to solve() -> its internal clock, ~0.1 ms
    return dict(planner="psearch", seed=seed, budget=budget, first_only=first_only,
                found=r.found,
                first_solution_s=r.first_solution_time_s + setup if r.found else math.inf,
                first_solution_it=r.cost_history[0][1] if r.found else math.inf,
                vertices=len(r.tree), iterations=r.iterations, cost=r.cost, wall_s=wall,
                cpu_s=cpu)


def reference_problem() -> Any:
    """The shared reference problem as a P-Search* Problem (also used by the tests)."""
    from planner.collision import DiscWorld
    from planner.goal import BallGoal
    from planner.image_space import ImageSpace
    from planner.primitives.straight_line import StraightLine
    from planner.psearch import Problem

    world = DiscWorld((RADIUS, ROOM - RADIUS, RADIUS, ROOM - RADIUS), np.array(BOXES), RADIUS)
    space = ImageSpace("xytv", (0, 1, 2, 3), np.array(BOUNDS), world, circular=(False,) * 4)
    prim = StraightLine(space, RANGE_SHARE * max_extent())
    goal = BallGoal(np.array([*GOAL, 0.0]), GOAL_TOLERANCE)
    return Problem(np.array([*START, 0.0]), [prim], goal)


def disc_free(x: float, y: float) -> bool:
    """The disc at (x, y) lies inside the room and off every box (OMPL's checker)."""
    if not (RADIUS <= x <= ROOM - RADIUS and RADIUS <= y <= ROOM - RADIUS):
        return False
    r2 = RADIUS * RADIUS
    for x0, y0, x1, y1 in BOXES:
        dx = max(x0 - x, 0.0, x - x1)
        dy = max(y0 - y, 0.0, y - y1)
        if dx * dx + dy * dy < r2:
            return False
    return True


def run_ompl(seed: int, budget: float, first_only: bool = False) -> Run:
    """OMPL RRTstar with its defaults, path length, a Python validity checker.
    `first_only`: stop at the first solution (`budget` is then only a cap)."""
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    ou.RNG.setSeed(seed)
    space = ob.RealVectorStateSpace(4)
    bounds = ob.RealVectorBounds(4)
    for k, (lo, hi) in enumerate(BOUNDS):
        bounds.setLow(k, lo)
        bounds.setHigh(k, hi)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: disc_free(s[0], s[1]))
    si.setStateValidityCheckingResolution(CHECK_RESOLUTION)
    si.setup()
    start, goal_state = space.allocState(), space.allocState()
    for k in range(4):
        start[k], goal_state[k] = START[k], GOAL[k]
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal_state, GOAL_TOLERANCE)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    planner = og.RRTstar(si)
    planner.setProblemDefinition(pdef)
    planner.setup()

    first = [math.inf, math.inf]  # seconds, iterations
    t0 = 0.0

    def stop() -> bool:
        now = time.perf_counter()
        if first[0] == math.inf and math.isfinite(planner.bestCost().value()):
            first[:] = now - t0, planner.numIterations()
        return now - t0 >= budget or (first_only and first[0] < math.inf)

    cpu, t0 = time.process_time(), time.perf_counter()
    planner.solve(ob.PlannerTerminationCondition(stop))
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu
    pd = ob.PlannerData(si)
    planner.getPlannerData(pd)
    cost = planner.bestCost().value()
    return dict(planner="ompl", seed=seed, budget=budget, first_only=first_only,
                found=math.isfinite(cost), first_solution_s=first[0],
                first_solution_it=first[1], vertices=pd.numVertices(),
                iterations=planner.numIterations(), cost=cost, wall_s=wall, cpu_s=cpu,
                range=planner.getRange(), extent=si.getMaximumExtent())


def _child(planner: str, seed: int, budget: float, first_only: bool, out: Any) -> None:
    out.put((run_psearch if planner == "psearch" else run_ompl)(seed, budget, first_only))


def run_isolated(ctx: Any, planner: str, seed: int, budget: float,
                 first_only: bool = False) -> Run:
    """One (planner, seed, budget) in a fresh spawned interpreter; waits for it."""
    q = ctx.Queue()
    proc = ctx.Process(target=_child, args=(planner, seed, budget, first_only, q))
    proc.start()
    result = q.get(timeout=budget + 120)
    proc.join()
    return result


def median(values: list[float]) -> float:
    return float(statistics.median(values)) if values else math.nan


def ratio(a: float, b: float) -> float:
    return a / b if b and math.isfinite(b) else math.nan


def summarise(runs: list[Run], budgets: list[float]) -> tuple[str, list[str]]:
    """The budget runs' table and ratios, and their machine-readable fields."""
    def pick(planner: str, budget: float) -> list[Run]:
        return [r for r in runs if r["planner"] == planner and r["budget"] == budget]

    lines = [f"{'budget':>7} {'planner':>8} {'found':>6} {'first sol ms':>13} {'(iter)':>7} "
             f"{'vertices':>9} {'vertices/s':>11} {'iterations':>11} {'cost':>8}"]
    med: dict[tuple[str, float], dict[str, float]] = {}
    for b in budgets:
        for p in PLANNERS:
            rs = pick(p, b)
            m = dict(first=median([r["first_solution_s"] for r in rs]),
                     first_it=median([r["first_solution_it"] for r in rs]),
                     vertices=median([r["vertices"] for r in rs]),
                     vps=median([r["vertices"] / b for r in rs]),
                     iterations=median([r["iterations"] for r in rs]),
                     cost=median([r["cost"] for r in rs]))
            med[p, b] = m
            found = sum(r["found"] for r in rs)
            lines.append(f"{b:>6g}s {p:>8} {found:>3}/{len(rs):<2} {1e3 * m['first']:>13.1f} "
                         f"{m['first_it']:>7.0f} "
                         f"{m['vertices']:>9.0f} {m['vps']:>11.0f} {m['iterations']:>11.0f} "
                         f"{m['cost']:>8.3f}")
    lines.append("medians over seeds; ratios are P-Search* / OMPL")
    vps = {b: ratio(med["psearch", b]["vps"], med["ompl", b]["vps"]) for b in budgets}
    cost = {b: ratio(med["psearch", b]["cost"], med["ompl", b]["cost"]) for b in budgets}
    for b in budgets:
        lines.append(f"  {b:g} s: vertices/s x{vps[b]:.3f}  cost x{cost[b]:.4f}")
    fields = [f"vertices_per_s_ratio={vps[max(budgets)]:.4f}"]
    fields += [f"cost_ratio_{b:g}s={cost[b]:.4f}" for b in budgets]
    return "\n".join(lines), fields


def summarise_first(runs: list[Run], resamples: int = 2000) -> tuple[str, list[str]]:
    """The first-solution measurement: per planner the median CPU time to the first
    solution, the median iterations to it and the CPU time per iteration up to it
    (all runs' time over all their iterations); their ratios, and a 90% bootstrap
    interval of the time ratio (seeds resampled for each planner apart: equal seeds do
    not mean equal draws, so the runs are not pairs)."""
    def of(planner: str, key: str) -> np.ndarray:
        return np.array([r[key] if r["found"] else math.inf
                         for r in runs if r["planner"] == planner], dtype=float)

    n = len(of("ompl", "cpu_s"))
    lines = [f"first solution, runs that stop there, seeds 1-{n} (CPU time of solve()):",
             f"{'planner':>8} {'found':>6} {'median ms':>10} {'median iter':>12} "
             f"{'us/iteration':>13}"]
    m: dict[str, dict[str, float]] = {}
    for p in PLANNERS:
        cpu, its = of(p, "cpu_s"), of(p, "first_solution_it")  # (inf: none found)
        found = np.isfinite(its)
        m[p] = dict(cpu=median(cpu.tolist()), it=median(its.tolist()),
                    per_it=cpu[found].sum() / its[found].sum())
        lines.append(f"{p:>8} {found.sum():>3}/{n:<2} {1e3 * m[p]['cpu']:>10.1f} "
                     f"{m[p]['it']:>12.0f} {1e6 * m[p]['per_it']:>13.1f}")
    t, it, per_it = (ratio(m["psearch"][k], m["ompl"][k]) for k in ("cpu", "it", "per_it"))
    rng = np.random.default_rng(0)
    draws = {p: of(p, "cpu_s")[rng.integers(0, n, (resamples, n))] for p in PLANNERS}
    boot = np.median(draws["psearch"], axis=1) / np.median(draws["ompl"], axis=1)
    lo, hi = np.quantile(boot, [0.05, 0.95])
    lines.append(f"  first solution x{t:.3f} (90% interval {lo:.2f}-{hi:.2f}) = per iteration "
                 f"x{per_it:.3f} with median iterations x{it:.3f} ({n} seeds)")
    fields = [f"first_solution_ratio={t:.4f}", f"first_solution_seeds={n}",
              f"first_solution_ratio_p05={lo:.4f}", f"first_solution_ratio_p95={hi:.4f}",
              f"iterations_to_first_ratio={it:.4f}", f"time_per_iteration_ratio={per_it:.4f}"]
    return "\n".join(lines), fields


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds 1 .. N (default 5)")
    ap.add_argument("--budgets", type=float, nargs="+", default=[1.0, 5.0],
                    help="time budgets in seconds (default 1 5)")
    ap.add_argument("--first-seeds", type=int, default=30,
                    help="seeds 1 .. N of the first-solution runs (default 30)")
    ap.add_argument("--quick", action="store_true",
                    help="smoke test: 2 seeds, 0.5 s, 2 first-solution seeds")
    ap.add_argument("--ompl-log", default=None, metavar="FILE",
                    help="also write the budget runs in OMPL's benchmark log format")
    args = ap.parse_args(argv)
    seeds = list(range(1, (2 if args.quick else args.seeds) + 1))  # OMPL refuses seed 0
    first_seeds = list(range(1, (2 if args.quick else args.first_seeds) + 1))
    budgets = [0.5] if args.quick else sorted(args.budgets)
    ctx = mp.get_context("spawn")
    runs: list[Run] = []
    for b in budgets:
        for seed in seeds:
            for p in PLANNERS:  # alternate, so drifting machine load hits both alike
                r = run_isolated(ctx, p, seed, b)
                runs.append(r)
                print(f"{p:>8} seed {seed} {b:g}s: first {1e3 * r['first_solution_s']:.1f} ms "
                      f"(iteration {r['first_solution_it']}), "
                      f"{r['vertices']} vertices, {r['iterations']} iterations, "
                      f"cost {r['cost']:.4f}", flush=True)
    firsts: list[Run] = []
    for seed in first_seeds:
        for p in PLANNERS:
            r = run_isolated(ctx, p, seed, FIRST_SOLUTION_CAP, first_only=True)
            firsts.append(r)
            print(f"{p:>8} seed {seed} to the first solution: {1e3 * r['cpu_s']:.1f} ms CPU, "
                  f"iteration {r['first_solution_it']}", flush=True)
    table, fields = summarise(runs, budgets)
    first_table, first_fields = summarise_first(firsts)
    print(table)
    print(first_table)
    print(" ".join(fields + first_fields))
    if args.ompl_log:
        from scenarios.comparison_ompl import write_comparison_log

        write_comparison_log(args.ompl_log, runs, __doc__, seeds)


if __name__ == "__main__":
    main()
