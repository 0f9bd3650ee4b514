"""Informed sampling's hot calls against a baseline revision, replayed in one process:
`InformedSearch.admit`, `InformedSearch.near_best` and `EntryPlacement.sample`
(`ImageSpace.sample_uniform` through the locomotion's samples), recorded from one plan
per scenario
and mode, then run by this checkout's code and by the baseline's (its geodesic.py,
informed_bounds.py where it has one, informed.py, manipulation_entries.py and arc.py,
loaded from git beside this checkout's modules; the primitives, their trigger and
checks are this checkout's).

    python benchmarks/sampling_speed.py                 # baseline: main
    python benchmarks/sampling_speed.py --baseline HEAD~3 --iterations 800

Prints CPU time per call and the ratio baseline / this checkout, and whether both gave
the same samples (entry samples: the same states and the same generator state after).
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ("mm_table_grasp", "humanoid_remove_object")
MODES = ("parallel", "sequential")
#: the baseline's modules, as they import one another (each before its importers)
BASELINE = (("arc_baseline", "planner.primitives.arc"),
            ("geodesic_baseline", "planner.geodesic"),
            ("bounds_baseline", "planner.informed_bounds"),
            ("informed_baseline", "planner.informed"),
            ("entries_baseline", "planner.primitives.manipulation_entries"))


def load_baseline(rev: str, folder: Path) -> dict:
    """The baseline's modules under their own names, each importing the others' baseline
    in place of this checkout's (a module the baseline does not have is left out)."""
    out = {}
    for name, module in BASELINE:
        path = module.replace(".", "/") + ".py"
        shown = subprocess.run(["git", "show", f"{rev}:{path}"], cwd=ROOT,
                               capture_output=True, text=True)
        if shown.returncode != 0:
            continue
        text = shown.stdout
        for loaded, of in BASELINE:
            if loaded in out:
                text = text.replace(f"from {of} import", f"from {loaded} import")
        (folder / f"{name}.py").write_text(text)
        spec = importlib.util.spec_from_file_location(name, folder / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        out[name] = module
    return out


def record(name: str, mode: str, iterations: int | None) -> tuple[list, list, list]:
    """The admit calls, the steps near the best plan (the plan's states, entries and
    joints they were drawn from) and the entry samples (generator state before and
    after) of one plan of seed 0."""
    from planner.informed import InformedSearch
    from planner.primitives.manipulation_entries import EntryPlacement
    from scenarios.problem import plan_scenario
    from scenarios.schema import load_scenario

    admits, nears, entries = [], [], []
    admit, near_best, sample = InformedSearch.admit, InformedSearch.near_best, \
        EntryPlacement.sample

    def recorded_admit(self, pi, batch, best):
        out = admit(self, pi, batch, best)
        admits.append((self, pi, [(z.copy(), e) for z, e in batch], best, out))
        return out

    def recorded_near_best(self, pi, rng):
        before = copy.deepcopy(rng.bit_generator.state)
        out = near_best(self, pi, rng)
        nears.append((self._along, self._entries, self._joints, pi, before, out,
                      copy.deepcopy(rng.bit_generator.state)))
        return out

    def recorded_sample(self, rng, tries=400):
        before = copy.deepcopy(rng.bit_generator.state)
        out = sample(self, rng, tries)
        entries.append((self, before, tries, out, copy.deepcopy(rng.bit_generator.state)))
        return out

    InformedSearch.admit, InformedSearch.near_best, EntryPlacement.sample = \
        recorded_admit, recorded_near_best, recorded_sample
    try:
        plan_scenario(load_scenario(name), seed=0, mode=mode, max_iterations=iterations)
    finally:
        InformedSearch.admit, InformedSearch.near_best, EntryPlacement.sample = \
            admit, near_best, sample
    return admits, nears, entries


def same_sample(a, b) -> bool:
    return (a is None) == (b is None) and (a is None or (
        np.array_equal(a[0], b[0], equal_nan=True) and a[1] == b[1]))


def cpu_per_call(run, calls: list, repeats: int = 3) -> float:
    """Least CPU seconds per call over `repeats` replays."""
    best = np.inf
    for _ in range(repeats):
        t = time.process_time()
        run()
        best = min(best, time.process_time() - t)
    return best / max(len(calls), 1)


def compare(baseline: dict, name: str, mode: str, iterations: int | None) -> None:
    from scenarios.problem import build_problem
    from scenarios.schema import load_scenario

    admits, nears, entries = record(name, mode, iterations)
    informed = baseline["informed_baseline"]
    new = admits[0][0]
    goal = build_problem(load_scenario(name), seed=0, mode=mode)[0].goal
    # time_bounds moved from informed.py to informed_bounds.py: a baseline may hold either
    bounds_of = getattr(informed, "time_bounds", None) or baseline["bounds_baseline"].time_bounds
    old = informed.InformedSearch(bounds_of(new.bounds.start, new.prims, goal), new.prims, None)
    same = all(same_sample(old.admit(pi, batch, best), out)
               for _, pi, batch, best, out in admits)

    def admit_all(searcher):
        return lambda: [searcher.admit(pi, batch, best) for _, pi, batch, best, _ in admits]

    t_old, t_new = cpu_per_call(admit_all(old), admits), cpu_per_call(admit_all(new), admits)
    print(f"{name:<24} {mode:<10} admit        {len(admits):5d} calls: baseline "
          f"{t_old * 1e6:7.1f} us, now {t_new * 1e6:7.1f} us, ratio {t_old / t_new:4.2f}, "
          f"same samples {same}", flush=True)
    rng = np.random.default_rng()

    def replay_near(searcher, check=False):
        ok = True
        for along, entries_of, joints, pi, before, out, after in nears:
            searcher._along, searcher._entries, searcher._joints = along, entries_of, joints
            rng.bit_generator.state = before
            z = searcher.near_best(pi, rng)
            ok = ok and (not check or (same_sample(z, out)
                                       and rng.bit_generator.state == after))
        return ok

    _compare(f"{name:<24} {mode:<10} near_best   ", replay_near, old, new, nears)
    if not entries:
        return
    placement = entries[0][0]
    old_placement = baseline["entries_baseline"].EntryPlacement(
        placement.primitive, placement.toward, placement.stop_share)

    def replay(p, check=False):
        ok = True
        for _, before, tries, out, after in entries:
            rng.bit_generator.state = before
            z = p.sample(rng, tries)
            ok = ok and (not check or (np.array_equal(z, out)
                                       and rng.bit_generator.state == after))
        return ok

    _compare(f"{name:<24} {mode:<10} entry_sample", replay, old_placement, placement, entries)


def _compare(label: str, replay, old, new, calls: list) -> None:
    """Replay the recorded calls on the baseline (checking its samples) and on ours."""
    same = replay(old, check=True)
    t_old = cpu_per_call(lambda: replay(old), calls)
    t_new = cpu_per_call(lambda: replay(new), calls)
    print(f"{label} {len(calls):5d} calls: baseline {t_old * 1e6:7.1f} us, now "
          f"{t_new * 1e6:7.1f} us, ratio {t_old / t_new:4.2f}, same samples {same}",
          flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="main", help="git revision to compare with")
    ap.add_argument("--iterations", type=int, default=None,
                    help="iterations of each recorded plan (default: the scenario's)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        baseline = load_baseline(args.baseline, Path(folder))
        for name in SCENARIOS:
            for mode in MODES:
                compare(baseline, name, mode, args.iterations)


if __name__ == "__main__":
    main()
