"""How the time per iteration grows with the tree, on the reference problem of
benchmarks/planner_vs_ompl.py (OMPL's k-nearest RRT* settings, one straight-line
primitive), in one process.

RRT*'s own work per iteration grows like k ~ log n (k-nearest Near); anything faster
than that is the neighbour index's doing. The search runs once, by iterations, until the
tree holds the largest size asked for; the CPU time between consecutive LocalRRT* calls
(sampling and the loop included) is averaged over the iterations during which the tree
held between 0.9 and 1.1 times each size. Then, apart, the neighbour index alone: its
Near query (k nearest within the range, k of that size) on the grown tree's first n
members, at points near random members. The last line is machine-readable; the ratios
are against the smallest size.

    .venv/bin/python benchmarks/neighbour_scaling.py [--sizes 1000 10000 100000] [--seed 1]
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

import numpy as np

from planner.neighbour_index import NeighbourIndex
from planner.psearch import PSearch, SearchSettings

WINDOW = 0.1  # an iteration counts for size n while the tree holds n (1 +- WINDOW) nodes


def _reference() -> object:
    """benchmarks/ is no package: load planner_vs_ompl.py by path."""
    path = Path(__file__).with_name("planner_vs_ompl.py")
    spec = importlib.util.spec_from_file_location("planner_vs_ompl", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class TimedSearch(PSearch):
    """P-Search* that stamps the CPU clock and the tree size at every LocalRRT* call."""

    def __init__(self, *args, stop_at: int, **kwargs):
        super().__init__(*args, **kwargs)
        self.stamps: list[tuple[int, float]] = []
        self.stop_at = stop_at

    def _local_rrt_star(self, pi, z_rand, exact=False):  # noqa: ANN001, ANN202
        self.stamps.append((len(self.tree), time.process_time()))
        if len(self.tree) >= self.stop_at:
            raise _Done
        return super()._local_rrt_star(pi, z_rand, exact)


class _Done(Exception):
    """The tree reached the largest size asked for."""


def per_iteration(stamps: list[tuple[int, float]], sizes: list[int]) -> dict[int, float]:
    """Mean CPU seconds per iteration while the tree held each size (+- WINDOW)."""
    n = np.array([s[0] for s in stamps[:-1]])
    dt = np.diff([s[1] for s in stamps])
    out = {}
    for size in sizes:
        sel = (n >= size * (1 - WINDOW)) & (n <= size * (1 + WINDOW))
        out[size] = float(dt[sel].mean()) if sel.any() else float("nan")
    return out


def query_time(search: PSearch, size: int, queries: int = 300, seed: int = 0) -> float:
    """Mean CPU seconds of one Near query of the index over the tree's first `size`
    members of the reference problem's one image space."""
    ids, coords = search.tree.members(0)
    space, s = search.prims[0].space, search.settings
    index = NeighbourIndex(coords.shape[1], space.periods)
    for node, coord in zip(ids[:size], coords[:size], strict=True):
        index.add(int(node), coord, search.tree.states[node])
    rng = np.random.default_rng(seed)
    points = coords[rng.integers(0, size, queries)] + rng.normal(0.0, 0.1, (queries, 4))
    k = min(int(np.ceil(search._k_rrt * np.log(size + 1))), size)
    index.nearest(points[0], k, s.neighbour_range)  # (builds the grid)
    start = time.process_time()
    for w in points:
        index.nearest(w, k, s.neighbour_range)
    return (time.process_time() - start) / queries


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    sizes = sorted(args.sizes)
    bench = _reference()
    stop_at = int(sizes[-1] * (1 + WINDOW)) + 1
    search = TimedSearch(bench.reference_problem(), SearchSettings(
        seed=args.seed, time_limit=1e9, max_iterations=10**9, neighbours="k_nearest",
        goal_bias=bench.GOAL_BIAS, rewire_factor=bench.REWIRE_FACTOR, max_neighbours=10**9,
        neighbour_range=bench.RANGE_SHARE * bench.max_extent()), stop_at=stop_at)
    wall = time.perf_counter()
    try:
        search.solve()
    except _Done:
        pass
    wall = time.perf_counter() - wall
    times = per_iteration(search.stamps, sizes)
    base = times[sizes[0]]
    queries = {size: query_time(search, size) for size in sizes}
    print(f"seed {args.seed}: {len(search.stamps)} iterations, {len(search.tree)} nodes, "
          f"{wall:.1f} s wall")
    for size in sizes:
        print(f"  {size:>7} nodes: {1e6 * times[size]:8.1f} us/iteration "
              f"x{times[size] / base:.2f}; index Near query {1e6 * queries[size]:7.1f} us")
    print(" ".join(f"us_per_iteration_{s}={1e6 * times[s]:.1f}" for s in sizes) + " "
          + " ".join(f"ratio_{s}={times[s] / base:.3f}" for s in sizes[1:]) + " "
          + " ".join(f"us_per_query_{s}={1e6 * queries[s]:.1f}" for s in sizes))


if __name__ == "__main__":
    main()
