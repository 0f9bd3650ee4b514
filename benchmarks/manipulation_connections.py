"""ChooseParent's and Rewire's manipulation candidates: the batched path (every Near
pair's bound and arc in one compiled call, edges built only where one exists) against
asking each candidate in turn (`Primitive.choose_parent`, `Primitive.rewiring` and
`Primitive.valid_connections`, the readable defaults), on the calls one plan makes,
replayed in this process.

    python benchmarks/manipulation_connections.py [--repeats 5]

Prints the CPU seconds of each way (the best of the repeats) and their ratio.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from planner.primitive import Primitive
from planner.primitives.manipulation import Manipulation
from scenarios.problem import plan_scenario
from scenarios.schema import load_scenario

SCENARIOS = ("mm_table_grasp", "humanoid_remove_object")
MODES = ("parallel", "sequential")
BATCHED = ("choose_parent", "rewiring", "valid_connections")  # Manipulation's overrides


def record(name: str, mode: str) -> list[tuple[Manipulation, str, tuple]]:
    """The manipulation's choose_parent, rewiring and valid_connections calls of one plan
    (seed 0), with copies of their arguments."""
    calls = []
    methods = {m: getattr(Manipulation, m) for m in BATCHED}

    def recorder(method):
        def call(self, *args):
            copies = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
            if method == "choose_parent":  # the origins' names as they are now
                copies[4] = args[4](np.arange(len(args[1]))).__getitem__
            calls.append((self, method, tuple(copies)))
            return methods[method](self, *args)
        return call

    try:
        for method in methods:
            setattr(Manipulation, method, recorder(method))
        plan_scenario(load_scenario(name), seed=0, mode=mode)
    finally:
        for method, f in methods.items():
            setattr(Manipulation, method, f)
    return calls


def replay(calls: list[tuple[Manipulation, str, tuple]]) -> float:
    cpu = time.process_time()
    for primitive, method, args in calls:
        getattr(primitive, method)(*args)
    return time.process_time() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    print(f"{'scenario':<24} {'mode':<10} {'calls':>6} {'each s':>7} {'batch s':>8} "
          f"{'ratio':>6}")
    for name in SCENARIOS:
        for mode in MODES:
            calls = record(name, mode)
            primitive = calls[0][0]
            batched, each = [], []
            for _ in range(args.repeats):
                batched.append(replay(calls))
                for method in BATCHED:
                    setattr(primitive, method, getattr(Primitive, method).__get__(primitive))
                each.append(replay(calls))
                for method in BATCHED:
                    delattr(primitive, method)
            print(f"{name:<24} {mode:<10} {len(calls):>6} {min(each):>7.3f} "
                  f"{min(batched):>8.3f} {min(each) / min(batched):>6.2f}", flush=True)


if __name__ == "__main__":
    main()
