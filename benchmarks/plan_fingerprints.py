"""Plan fingerprints: one line per scenario, mode and seed that changes when the plan
changes in any bit (cost to the last digit, iterations, nodes, a hash of the tree's states
and parents, the iterations of the cost history). A pure speed-up keeps every line:

    python benchmarks/plan_fingerprints.py > before.txt      # on the base revision
    python benchmarks/plan_fingerprints.py > after.txt       # on the change
    diff <(cut -d' ' -f1-8 before.txt) <(cut -d' ' -f1-8 after.txt)   # CPU s left out

`--quick`: the two grasp scenarios, seeds 0-1 (~20 s warm); else the four planning
scenarios, seeds 0-3. Each line ends with the plan's CPU seconds, which the diff ignores.
"""

from __future__ import annotations

import argparse
import hashlib
import time

QUICK = ("mm_table_grasp", "humanoid_remove_object")
FULL = QUICK + ("mm_wide_table_grasp", "humanoid_walk")
MODES = ("parallel", "sequential")


def fingerprint(name: str, mode: str, seed: int) -> str:
    """The plan's fingerprint line (CPU seconds last)."""
    from scenarios.problem import plan_scenario
    from scenarios.schema import load_scenario

    cpu = time.process_time()
    _, result = plan_scenario(load_scenario(name), seed=seed, mode=mode)
    cpu = time.process_time() - cpu
    tree, n = result.tree, len(result.tree)
    digest = hashlib.sha1(tree.states[:n].tobytes() + tree.parent[:n].tobytes()).hexdigest()
    history = ",".join(str(it) for _, it, _ in result.cost_history)
    return (f"{name} {mode} seed={seed} cost={result.cost!r} iterations={result.iterations} "
            f"nodes={n} tree={digest[:16]} history={history} cpu_s={cpu:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two scenarios, seeds 0-1")
    args = parser.parse_args()
    names, seeds = (QUICK, 2) if args.quick else (FULL, 4)
    for name in names:
        for mode in MODES:
            for seed in range(seeds):
                print(fingerprint(name, mode, seed), flush=True)


if __name__ == "__main__":
    main()
