"""Build a room in code and run it headless: the Python API instead of a TOML file.

    python scenarios/examples/build_room.py [--seed N] [--iterations K] [--rrd FILE]

A mobile manipulator drives from the door of a small room, past a cabinet, takes a cup
from a side table while still moving and carries it to the far wall. Exit code 0 when
the run succeeds, as `locoman run`.
"""

from __future__ import annotations

import argparse
import sys

from scenarios import api

TABLE_HEIGHT = 0.30
CUP = (0.04, 0.04, 0.06)


def room(iterations: int = 2000) -> api.Scenario:
    """The room: 4 m x 2.5 m, a cabinet by the door, a side table with the cup on it."""
    return api.scenario(
        name="scripted_room", robot="mobile_manipulator",
        description="built in scenarios/examples/build_room.py",
        workspace=api.Workspace((-0.5, 3.5), (-1.0, 1.5)),
        start=api.Start(0.0, 0.0),
        goal=api.Goal(3.0, 0.0, tau=1.0, tolerance=0.10),
        obstacles=[api.Box((0.6, -0.3), (0.9, 0.3), 0.40),                 # the cabinet
                   api.Box((1.5, 0.30), (1.8, 0.60), TABLE_HEIGHT)],       # the side table
        object=api.ObjectSpec((1.65, 0.33, 0.33), CUP, 0.05),  # centre: table top + half its height
        planner=api.PlannerSettings(max_iterations=iterations, time_limit=60.0))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--iterations", type=int, default=2000, help="planner iterations")
    p.add_argument("--rrd", default=None, help="record the run to this .rrd file")
    args = p.parse_args(argv)

    result = api.run(room(args.iterations), seed=args.seed, rrd=args.rrd)
    ex = result.execution
    print(f"{result.scenario.name} [seed {result.seed}]: "
          + ("SUCCESS" if result.success else f"FAILED ({ex.failure})")
          + f"; plan {result.plan.cost:.2f} s, task done at "
          + (f"{ex.completion_time_s:.2f} s" if ex.completion_time_s is not None else "-")
          + f" of {ex.sim_time_s:.2f} s simulated, goal error {ex.goal_error_m:.3f} m")
    return 0 if result.success else 1


if __name__ == "__main__":
    sys.exit(main())
