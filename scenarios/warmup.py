"""Compile every numba kernel into the on-disk cache once, at install, so that the first
`locoman plan` afterwards only loads them.

No list of kernels to keep up to date: every module of the packages that may hold kernels
is imported (a kernel with a signature compiles at import), then one bundled scenario per
robot is planned for a few iterations in each mode (a kernel without one compiles at its
first call). What is left uncompiled after that is named, so a kernel that the warm-up
cannot reach shows up instead of costing the first user its compile time.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field

from numba.core.registry import CPUDispatcher

from planner.kernel_cache import (  # where kernels may be (scenarios calls them)
    KERNEL_PACKAGES,
    compile_kernels,
)
from scenarios.problem import plan_scenario
from scenarios.schema import MODES, SCENARIO_DIR, load_scenario

#: iterations planned per scenario and mode: enough to reach every kernel of the search
DEFAULT_ITERATIONS = 60
#: bundled files that are not scenarios
NOT_SCENARIOS = ("regression",)


@dataclass
class Kernel:
    """One numba dispatcher of the project and what the warm-up did with it."""

    name: str
    signatures: int  # ready in this process (0: the warm-up did not reach it)
    compiled: int    # of those, compiled (the others were loaded from the cache)
    cache_dir: str | None


@dataclass
class WarmupReport:
    cpu_s: float  # CPU time of the process so far (kernels with signatures compile at import)
    scenarios: list[str]
    kernels: list[Kernel] = field(default_factory=list)

    @property
    def unreached(self) -> list[str]:
        """Kernels with no signature ready. Meaningful when nothing came from the cache: a
        helper called only inside a kernel loaded from the cache is never compiled on its
        own (its code is in that kernel's)."""
        return [k.name for k in self.kernels if k.signatures == 0]

    @property
    def cold(self) -> bool:
        return all(k.signatures == k.compiled for k in self.kernels)

    def format(self) -> str:
        compiled = sum(k.compiled for k in self.kernels)
        loaded = sum(k.signatures - k.compiled for k in self.kernels)
        dirs = [k.cache_dir for k in self.kernels if k.cache_dir]  # one per source file
        return (f"warmup: {len(self.kernels)} kernels ready after {self.cpu_s:.1f} s CPU "
                f"({compiled} signatures compiled, {loaded} loaded from the cache) "
                f"by planning {', '.join(self.scenarios)}; cache: "
                f"{os.path.commonpath(dirs) if dirs else 'none'}")


def one_scenario_per_robot() -> list[str]:
    """The first bundled scenario (by name) of each robot."""
    by_robot: dict[str, str] = {}
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        if path.stem not in NOT_SCENARIOS:
            by_robot.setdefault(load_scenario(path).robot, path.stem)
    return list(by_robot.values())


def project_kernels() -> list[tuple[str, CPUDispatcher]]:
    """Every numba dispatcher defined in a loaded module of KERNEL_PACKAGES."""
    found: dict[int, tuple[str, CPUDispatcher]] = {}
    for module_name, module in list(sys.modules.items()):
        if module_name.split(".")[0] not in KERNEL_PACKAGES:
            continue
        for attr, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value.py_func.__module__ == module_name:
                found.setdefault(id(value), (f"{module_name}.{attr}", value))
    return sorted(found.values(), key=lambda item: item[0])


def warm_up(iterations: int = DEFAULT_ITERATIONS) -> WarmupReport:
    """Compile (or load from the cache) every kernel a plan or a run uses."""
    compile_kernels(KERNEL_PACKAGES)
    names = one_scenario_per_robot()
    for name in names:
        scenario = load_scenario(name)
        for mode in MODES:
            plan_scenario(scenario, seed=0, mode=mode, max_iterations=iterations)
    report = WarmupReport(cpu_s=time.process_time(), scenarios=names)
    for name, kernel in project_kernels():
        stats = kernel.stats
        report.kernels.append(Kernel(name=name, signatures=len(kernel.signatures),
                                     compiled=sum(stats.cache_misses.values()),
                                     cache_dir=stats.cache_path))
    return report
