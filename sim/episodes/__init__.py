"""Hand-made plans and episodes for tests and benchmarks, not used by a run of a scenario.

Lines, arcs and a table beside a straight path whose geometry is known without running
the planner, and the measured grasp-while-driving pass. They live in the package rather
than under tests/ because the benchmarks (run as scripts, `python benchmarks/<name>.py`)
import them too and tests/ is not importable from there; a subpackage of sim/ because they
build simulation episodes from sim's runners. Nothing outside tests/ and benchmarks/
imports this package.
"""
