"""CPU time of the locomotion primitive's calls, replayed from a plan, against a baseline
checkout: Steer (the first valid option, as the search takes it), connect, the Near-set
bounds (connect_costs), ChooseParent's and Rewire's connections, and ChooseParent and
Rewire over a whole Near set (choose_parent, rewiring; recorded with only the
candidates' rows of the tree).

    python benchmarks/locomotion_speed.py --baseline /work/main
    python benchmarks/locomotion_speed.py --baseline ../main --repeats 5 --iterations 1500

The calls are recorded once from plans of this checkout (both bundled scenarios,
parallel mode, seed 0); each repeat replays them in a fresh interpreter of the baseline
and then of this checkout (the same calls, the same primitive), and the ratio is of the
least CPU time of each. The replayed results must agree between the two trees.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENARIOS = ("mm_table_grasp", "humanoid_remove_object")
CALLS = ("steer", "connect", "connect_costs", "first_valid_connection", "valid_connections",
         "choose_parent", "rewiring")
HERE = Path(__file__).resolve().parent.parent


def record(iterations: int, out: str) -> None:
    """Plan each scenario with the locomotion calls recorded into `out`."""
    import numpy as np

    from planner.primitives.unicycle import UnicycleLocomotion
    from scenarios.problem import plan_scenario
    from scenarios.schema import load_scenario

    calls: dict[str, list] = {}
    recording: list = []
    for name in ("steer_options", *CALLS[1:]):
        real = getattr(UnicycleLocomotion, name)

        def wrapped(self, *args, _real=real, _name=name):
            kept = _near_set_rows(_name, args) if _name in CALLS[-2:] else \
                tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)
            recording.append((_name.replace("_options", ""), kept))
            return _real(self, *args)
        setattr(UnicycleLocomotion, name, wrapped)
    for scenario in SCENARIOS:
        recording.clear()
        plan_scenario(load_scenario(scenario), seed=0, mode="parallel",
                      max_iterations=iterations)
        calls[scenario] = list(recording)
    with open(out, "wb") as f:
        pickle.dump(calls, f)


def _near_set_rows(name: str, args: tuple) -> tuple:
    """A Near-set call's arguments with the tree cut to the candidates' rows (and the
    origins' names in the place of ChooseParent's `after`)."""
    import numpy as np

    if name == "choose_parent":
        z, states, costs, candidates, after, bar = args
        return (z.copy(), states[candidates], costs[candidates],
                np.arange(len(candidates)), after(candidates), bar)
    z, cost, states, costs, candidates, after = args
    return z.copy(), cost, states[candidates], costs[candidates], np.arange(len(candidates)), after


def replay(path: str) -> None:
    """Print, per scenario and call, the CPU seconds of replaying it and a digest."""
    from planner.primitives.unicycle import UnicycleLocomotion
    from scenarios.problem import build_problem
    from scenarios.schema import load_scenario

    with open(path, "rb") as f:
        calls = pickle.load(f)
    for scenario, rows in calls.items():
        problem, _ = build_problem(load_scenario(scenario), seed=0, mode="parallel")
        p = next(q for q in problem.primitives if isinstance(q, UnicycleLocomotion))
        run = {
            "steer": lambda a, b, p=p: next((e for e in p.steer_options(a, b)
                                             if p.valid(e, None)), None),
            "connect": p.connect,
            "connect_costs": p.connect_costs,
            "first_valid_connection": p.first_valid_connection,
            "valid_connections": p.valid_connections,
            "choose_parent": lambda z, states, costs, candidates, names, bar, p=p:
                p.choose_parent(z, states, costs, candidates, names.__getitem__, bar),
            "rewiring": p.rewiring,
        }
        for kind in CALLS:
            args = [a for k, a in rows if k == kind]
            for a in args[:20]:
                run[kind](*a)
            cpu = time.process_time()
            results = [run[kind](*a) for a in args]
            cpu = time.process_time() - cpu
            digest = hashlib.sha1(repr([_summary(r) for r in results]).encode()).hexdigest()
            print(scenario, kind, len(args), cpu, digest[:10])


def _summary(result) -> object:
    """What a result says, comparable between trees: costs, ends, chosen indices."""
    import numpy as np

    if result is None or isinstance(result, int):
        return result
    if isinstance(result, np.ndarray):
        return result.tolist()
    if isinstance(result, tuple):
        return _summary(result[0]), _summary(result[1])
    if isinstance(result, list):
        return [_summary(r) for r in result]
    return result.cost, result.end.tolist()


def _replay_in(tree: Path, calls: str) -> dict[tuple[str, str], tuple[int, float, str]]:
    out = subprocess.run([sys.executable, __file__, "--replay", calls], capture_output=True,
                         text=True, check=True, cwd=tree,
                         env=dict(os.environ, PYTHONPATH=str(tree))).stdout
    rows = {}
    for line in out.splitlines():
        scenario, kind, n, cpu, digest = line.split()
        rows[scenario, kind] = (int(n), float(cpu), digest)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, help="the checkout to compare against")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--iterations", type=int, default=1500)
    parser.add_argument("--replay", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.replay:
        return replay(args.replay)
    with tempfile.TemporaryDirectory() as tmp:
        calls = os.path.join(tmp, "calls.pkl")
        record(args.iterations, calls)
        trees = {"baseline": args.baseline.resolve(), "this": HERE} if args.baseline \
            else {"this": HERE}
        best: dict[str, dict] = {name: {} for name in trees}
        for _ in range(args.repeats):
            for name, tree in trees.items():
                for key, (n, cpu, digest) in _replay_in(tree, calls).items():
                    old = best[name].get(key)
                    best[name][key] = (n, min(cpu, old[1]) if old else cpu, digest)
    print(f"{'scenario':<24} {'call':<24} {'calls':>6} {'us/call':>8}"
          + (f" {'baseline':>9} {'ratio':>6} same" if args.baseline else ""))
    for key, (n, cpu, digest) in best["this"].items():
        line = f"{key[0]:<24} {key[1]:<24} {n:>6} {cpu / max(n, 1) * 1e6:>8.1f}"
        if args.baseline:
            _, base, base_digest = best["baseline"][key]
            line += f" {base / max(n, 1) * 1e6:>9.1f} {base / cpu:>6.2f} " \
                    f"{'yes' if digest == base_digest else 'NO'}"
        print(line)


if __name__ == "__main__":
    main()
