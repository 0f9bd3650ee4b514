"""`locoman warmup`: every kernel compiled into the cache, so that a later plan compiles none."""

import os
import subprocess
import sys

import pytest

from scenarios.cli import main
from scenarios.schema import SCENARIO_DIR, load_scenario
from scenarios.warmup import NOT_SCENARIOS, one_scenario_per_robot, project_kernels, warm_up

# a fresh interpreter that plans, then counts the kernel signatures it had to compile
COMPILES_OF_A_PLAN = (
    "from scenarios.problem import plan_scenario; from scenarios.schema import load_scenario; "
    "from scenarios.warmup import project_kernels; "
    "[plan_scenario(load_scenario(n), seed=1, mode=m, max_iterations=40) "
    " for n in ('mm_table_grasp', 'humanoid_remove_object') for m in ('parallel', 'sequential')]; "
    "print(sum(sum(k.stats.cache_misses.values()) for _, k in project_kernels()))"
)


def exit_code(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as stop:
        return stop.code


def test_warmup_plans_every_robot_and_exits_0(capsys):
    assert main(["warmup", "--iterations", "3"]) == 0
    out = capsys.readouterr().out
    names = one_scenario_per_robot()
    assert all(name in out for name in names)
    robots = {load_scenario(p).robot for p in SCENARIO_DIR.glob("*.toml")
              if p.stem not in NOT_SCENARIOS}
    assert {load_scenario(name).robot for name in names} == robots
    assert f"{len(project_kernels())} kernels ready" in out


def test_warmup_finds_the_planner_kernels():
    report = warm_up(iterations=2)
    names = {k.name for k in report.kernels}
    assert "planner.collision.polyline_free" in names
    assert "planner.primitives.dubins.word_lengths" in names
    # a kernel with a signature is compiled or loaded at import: it is always ready
    assert all(k.signatures >= 1 for k in report.kernels if k.name.endswith(".polyline_free"))


@pytest.mark.parametrize("argv", [["warmup", "--iterations", "0"],
                                  ["warmup", "--iterations", "many"],
                                  ["warmup", "--iterations", "-5"],
                                  ["warmup", "--bogus"],
                                  ["warmup", "mm_table_grasp"]])
def test_warmup_bad_flags_exit_2_naming_them(argv, capsys):
    assert exit_code(argv) == 2
    err = capsys.readouterr().err
    assert ("--iterations" in err or "unrecognized arguments" in err) and "Traceback" not in err


@pytest.mark.slow
def test_after_warmup_a_plan_compiles_nothing(tmp_path):
    """From an empty cache: warmup reaches every kernel (no warning) and a later plan of
    each bundled robot, in a fresh interpreter, compiles no signature."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    warm = subprocess.run([sys.executable, "-m", "scenarios", "warmup"], env=env,
                          capture_output=True, text=True, timeout=900)
    assert warm.returncode == 0, warm.stderr
    assert "not reached" not in warm.stderr
    later = subprocess.run([sys.executable, "-c", COMPILES_OF_A_PLAN], env=env,
                           capture_output=True, text=True, timeout=300)
    assert later.returncode == 0, later.stderr
    assert later.stdout.split()[-1] == "0"
