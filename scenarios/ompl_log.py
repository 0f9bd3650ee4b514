"""OMPL's benchmark log format, so OMPL's own tools read our runs next to OMPL's.

The grammar is the one `ompl::tools::Benchmark::saveResultsToFile` writes and the
`ompl_benchmark_statistics` script parses into SQLite (which Planner Arena reads):

    <library> version <version>
    Experiment <name>
    <n> experiment properties          # "<name> <TYPE> = <value>" lines
    Running on <host>
    Starting at <date>
    <<<|  problem setup  |>>>
    <<<|  cpu info  |>>>
    <seed> is the random seed
    <t> seconds per run
    <m> MB per run
    <n> runs per planner
    <t> seconds spent to collect the data
    <n> enum types                     # "<name>|<value 0>|<value 1>..." lines
    <n> planners
    then per planner: its name; "<n> common properties" and "<key> = <value>" lines;
    "<n> properties for each run" and "<name> <TYPE>" lines; "<n> runs" and one line per
    run of "<value>; " fields; optionally "<n> progress properties for each run", their
    "<name> <TYPE>" lines, "<n> runs" and per run one line of "<v>,<v>,;" samples; ".".

Run properties are given as mappings from OMPL property names ("time", "solved",
"best cost", "iterations", ...) to values; the SQL type of each is taken from its values
(bool BOOLEAN, int INTEGER, float REAL, str VARCHAR or ENUM). None, NaN and infinities
are written as empty fields, which the parser stores as NULL.
"""

from __future__ import annotations

import math
import numbers
import platform
import socket
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

Value = bool | int | float | str | None

# OMPL's own status enum, so Planner Arena's status charts read our runs.
STATUS = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type",
          "Timeout", "Approximate solution", "Exact solution", "Crash", "Abort",
          "Infeasible")


@dataclass
class Experiment:
    """The preamble: what was run, where, under which limits."""

    name: str
    setup: str
    time_limit_s: float
    seed: int
    total_time_s: float
    memory_limit_mb: float = 0.0
    library: str = "locoman"
    version: str = "0.1.0"
    properties: Mapping[str, Value] = field(default_factory=dict)
    date: str = field(default_factory=lambda: time.strftime("%Y-%b-%d %H:%M:%S"))
    host: str = field(default_factory=socket.gethostname)


@dataclass
class PlannerRuns:
    """One planner configuration and its runs; each run's "progress" (optional) is a
    list of mappings over `progress_properties`, in time order."""

    name: str
    runs: Sequence[Mapping[str, Value | list]]
    settings: Mapping[str, Value] = field(default_factory=dict)


def write_benchmark_log(path: str | Path, experiment: Experiment,
                        planners: Sequence[PlannerRuns],
                        enums: Mapping[str, Sequence[str]] | None = None) -> None:
    """Write the log; properties named in `enums` are ENUM columns of those values."""
    Path(path).write_text(format_benchmark_log(experiment, planners, enums))


def format_benchmark_log(experiment: Experiment, planners: Sequence[PlannerRuns],
                         enums: Mapping[str, Sequence[str]] | None = None) -> str:
    enums = dict(enums or {})
    out = [f"{_token(experiment.library)} version {_token(experiment.version)}",
           f"Experiment {_token(experiment.name)}",
           f"{len(experiment.properties)} experiment properties"]
    for name, value in experiment.properties.items():
        out.append(f"{_token(name)} {_sql_type([value], None)} = {_field(value, None)}")
    out += [f"Running on {_token(experiment.host)}",
            f"Starting at {experiment.date}",
            *_multiline(experiment.setup),
            *_multiline(_cpu_info()),
            f"{int(experiment.seed)} is the random seed",
            f"{experiment.time_limit_s:g} seconds per run",
            f"{experiment.memory_limit_mb:g} MB per run",
            f"{max((len(p.runs) for p in planners), default=0)} runs per planner",
            f"{experiment.total_time_s:g} seconds spent to collect the data",
            f"{len(enums)} enum types"]
    out += ["|".join([_token(name), *(_clean(v) for v in values)])
            for name, values in enums.items()]
    out.append(f"{len(planners)} planners")
    for planner in planners:
        out += _planner(planner, enums)
    return "\n".join(out) + "\n"


def _planner(planner: PlannerRuns, enums: Mapping[str, Sequence[str]]) -> list[str]:
    out = [_clean(planner.name), f"{len(planner.settings)} common properties"]
    out += [f"{_clean(k)} = {_clean(str(v))}" for k, v in planner.settings.items()]
    names = _names([{k: v for k, v in r.items() if k != "progress"} for r in planner.runs])
    out.append(f"{len(names)} properties for each run")
    out += [f"{_clean(n)} {_sql_type([r.get(n) for r in planner.runs], enums.get(n))}"
            for n in names]
    out.append(f"{len(planner.runs)} runs")
    out += ["".join(f"{_field(r.get(n), enums.get(n))}; " for n in names)
            for r in planner.runs]
    progress = [list(r.get("progress") or []) for r in planner.runs]
    samples = [s for run in progress for s in run]
    if samples:
        pnames = _names(samples)
        if pnames[0] != "time":
            raise ValueError("progress samples need a 'time' property")
        out.append(f"{len(pnames)} progress properties for each run")
        out += [f"{_clean(n)} {_sql_type([s.get(n) for s in samples], None)}" for n in pnames]
        out.append(f"{len(progress)} runs")
        out += ["".join(",".join(_field(s.get(n), None).replace(",", " ") for n in pnames) + ",;"
                        for s in _distinct_times(run)) for run in progress]
    out.append(".")
    return out


def _names(rows: Sequence[Mapping[str, object]]) -> list[str]:
    """Every property name in first-seen order ("time" first, as OMPL writes it)."""
    names: dict[str, None] = {}
    for row in rows:
        names.update(dict.fromkeys(row))
    ordered = list(names)
    if "time" in names:
        ordered.remove("time")
        ordered.insert(0, "time")
    return ordered


def _distinct_times(run: list[Mapping[str, Value]]) -> list[Mapping[str, Value]]:
    # (run, time) is the progress table's primary key: keep the last sample of a time.
    by_time: dict[float, Mapping[str, Value]] = {}
    for sample in run:
        by_time[float(sample["time"])] = sample
    return list(by_time.values())


def _sql_type(values: Sequence[object], enum: Sequence[str] | None) -> str:
    if enum is not None:
        return "ENUM"
    known = [v for v in values if v is not None]
    if known and all(isinstance(v, bool) for v in known):
        return "BOOLEAN"
    if known and all(isinstance(v, numbers.Integral) and not isinstance(v, bool)
                     for v in known):
        return "INTEGER"
    if all(isinstance(v, numbers.Real) for v in known):
        return "REAL"
    return "VARCHAR(512)"


def _field(value: object, enum: Sequence[str] | None) -> str:
    if value is None:
        return ""
    if enum is not None:
        if value not in enum:
            raise ValueError(f"{value!r} is not one of the enum's values {list(enum)}")
        return str(list(enum).index(value))
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        v = float(value)
        return repr(v) if math.isfinite(v) else ""
    return _clean(str(value))


def _clean(text: str) -> str:
    """One line, without the field separators of the grammar."""
    return " ".join(str(text).replace(";", ",").replace("|", "/").split())


def _token(text: str) -> str:
    """A single word: the parser takes the last word of a line for names."""
    return "_".join(str(text).split()) or "unnamed"


def _multiline(text: str) -> list[str]:
    lines = [line for line in text.splitlines() if not line.startswith(("<<<|", "|>>>"))]
    return ["<<<|", *lines, "|>>>"]


def _cpu_info() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()
