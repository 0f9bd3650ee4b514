"""Sweep one parameter of a scenario and print a table: how far from the path can the
object stand before the mobile manipulator stops taking it on the move?

    python scenarios/examples/sweep.py [--offsets 0.25,0.33,0.41] [--seeds N] [--iterations K]

The bundled mm_table_grasp scenario is loaded, its object and table moved sideways by
each offset (scenario data are frozen: `dataclasses.replace` makes the variants), and
every variant planned and run for each seed through the Python API.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from scenarios import api


def variant(base: api.Scenario, offset: float, iterations: int) -> api.Scenario:
    """`base` with its object at y = offset and its table moved along with it."""
    obj, table = base.object, base.support
    dy = offset - obj.position[1]
    moved = replace(table, min=(table.min[0], table.min[1] + dy),
                    max=(table.max[0], table.max[1] + dy))
    obstacles = tuple(moved if b is table else b for b in base.obstacles)
    return replace(base, name=f"{base.name}_y{offset:.2f}", obstacles=obstacles,
                   object=replace(obj, position=(obj.position[0], offset, obj.position[2])),
                   planner=replace(base.planner, max_iterations=iterations))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--offsets", default="0.25,0.33,0.41", help="object y, comma-separated (m)")
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--iterations", type=int, default=2000, help="planner iterations")
    args = p.parse_args(argv)

    base = api.load("mm_table_grasp")
    offsets = [float(v) for v in args.offsets.split(",")]
    print(f"{'object y':>8} {'runs':>4} {'success':>8} {'plan s':>7} {'done s':>7}")
    for offset in offsets:
        scenario = variant(base, offset, args.iterations)
        runs = [api.run(scenario, seed=seed) for seed in range(args.seeds)]
        ok = [r for r in runs if r.success]
        cost = sum(r.plan.cost for r in ok) / len(ok) if ok else float("nan")
        done = (sum(r.execution.completion_time_s for r in ok) / len(ok)) if ok else float("nan")
        print(f"{offset:>8.2f} {len(runs):>4} {len(ok) / len(runs):>8.0%} {cost:>7.2f} "
              f"{done:>7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
