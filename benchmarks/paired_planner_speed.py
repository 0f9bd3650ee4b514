"""Planner speed of this tree against another checkout of the project, plan by plan: the
ratio a change makes, on a machine whose speed drifts by more than the change.

    git worktree add /tmp/before <commit>
    python benchmarks/paired_planner_speed.py /tmp/before --seeds 4 --rounds 3
    python benchmarks/paired_planner_speed.py /tmp/before --scenarios humanoid_remove_object

Two interpreters stay up, one importing each tree (this venv's packages for both), and
plan the same scenario, mode, seed and budget one after the other, in turns (the order
flips every pair): each pair of plans ran within a second or two of each other, so the
machine's drift (here up to 1.5x over minutes) cancels in the pair's ratio. Reports each
tree's median CPU s per plan, mean cost and the median and quartiles of the per-pair
ratios (this tree over the other).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from planner_speed import MODES, SCENARIOS  # (a script beside this one: what it measures)

ROOT = Path(__file__).resolve().parents[1]
#: a worker: one line "scenario mode iterations seed" in, one line [cpu s, cost] out
WORKER = r"""
import json, sys, time
from scenarios.problem import plan_scenario
from scenarios.schema import load_scenario
loaded = {}
for line in sys.stdin:
    name, mode, iterations, seed = line.split()
    if name not in loaded:
        loaded[name] = load_scenario(name)
        plan_scenario(loaded[name], seed=0, max_iterations=20)  # (the kernels loaded)
    iterations = None if iterations == "bundled" else int(iterations)
    cpu = time.process_time()
    plan, result = plan_scenario(loaded[name], seed=int(seed), mode=mode,
                                 max_iterations=iterations)
    print(json.dumps([time.process_time() - cpu, result.cost]), flush=True)
"""


class Worker:
    """An interpreter planning with the project tree at `root`."""

    def __init__(self, root: Path):
        env = dict(os.environ, PYTHONPATH=str(root))
        self.process = subprocess.Popen([sys.executable, "-c", WORKER], cwd=root, env=env,
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        text=True)

    def plan(self, name: str, mode: str, iterations: str, seed: int) -> tuple[float, float]:
        self.process.stdin.write(f"{name} {mode} {iterations} {seed}\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise SystemExit(f"a worker died planning {name} {mode} seed {seed}")
        cpu, cost = json.loads(line)
        return cpu, cost

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()


def compare(this: Worker, other: Worker, name: str, mode: str, iterations: str, seeds: int,
            rounds: int) -> dict:
    """Per-plan CPU s and costs of both trees on the same plans, and the pairs' ratios."""
    ours, theirs = [], []
    for r in range(rounds):
        for seed in range(seeds):
            first_ours = (r + seed) % 2 == 0
            pair = [this, other] if first_ours else [other, this]
            a, b = (w.plan(name, mode, iterations, seed) for w in pair)
            ours.append(a if first_ours else b)
            theirs.append(b if first_ours else a)
    ratios = [o[0] / t[0] for o, t in zip(ours, theirs, strict=True)]
    q1, _, q3 = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else (ratios[0],) * 3
    return dict(ours_cpu=statistics.median(o[0] for o in ours),
                theirs_cpu=statistics.median(t[0] for t in theirs),
                ours_cost=statistics.mean(o[1] for o in ours),
                theirs_cost=statistics.mean(t[1] for t in theirs),
                ratio=statistics.median(ratios), q1=q1, q3=q3, pairs=len(ratios))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("other", type=Path, help="the other checkout's root")
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=3, help="passes over the seeds")
    parser.add_argument("--iterations", default="bundled",
                        help="iterations per plan (default: each scenario's own budget)")
    args = parser.parse_args()
    if not (args.other / "planner" / "psearch.py").is_file():
        parser.error(f"{args.other}: not a checkout of this project (no planner/psearch.py)")
    this, other = Worker(ROOT), Worker(args.other.resolve())
    print(f"this tree over {args.other}: per plan CPU s (median), mean cost, per-pair ratio")
    try:
        for name in args.scenarios:
            for mode in MODES:
                r = compare(this, other, name, mode, args.iterations, args.seeds, args.rounds)
                print(f"{name:<24} {mode:<10} this {r['ours_cpu']:.3f} s cost "
                      f"{r['ours_cost']:.3f} | other {r['theirs_cpu']:.3f} s cost "
                      f"{r['theirs_cost']:.3f} | ratio {r['ratio']:.3f} (quartiles "
                      f"{r['q1']:.3f}-{r['q3']:.3f}, {r['pairs']} pairs)", flush=True)
    finally:
        this.close()
        other.close()


if __name__ == "__main__":
    main()
