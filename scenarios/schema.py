"""Scenario files: TOML loaded into the scene model (models/scene.py), every key validated.

A user's mistake must come back as one clear sentence naming the file, the key and
what is wrong (ScenarioError), never as a traceback deep inside the planner.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

from models.scene import (
    SUPPORT_TOLERANCE,
    Box,
    Goal,
    ObjectSpec,
    PlannerSettings,
    Scenario,
    Start,
    Workspace,
    support_of,
)
from sim.robot import robot_names

# the scene model lives in models/scene.py; these names are re-exported for readers
__all__ = ["MODES", "SCENARIO_DIR", "Box", "Goal", "ObjectSpec", "PlannerSettings",
           "Scenario", "ScenarioError", "Start", "Workspace", "load_scenario",
           "parse_scenario", "resolve_path"]

MODES = ("parallel", "sequential")
SCENARIO_DIR = Path(__file__).resolve().parent


class ScenarioError(ValueError):
    """Bad input in a scenario file: file, key and reason."""

    def __init__(self, file: str | Path, key: str, reason: str):
        self.file, self.key, self.reason = str(file), key, reason
        where = f"{self.file}: " + (f"key '{key}': " if key else "")
        super().__init__(where + reason)


_TOP_KEYS = {"name", "robot", "description", "workspace", "start", "goal", "object",
             "obstacles", "planner", "events"}
_TABLES = {
    "workspace": {"x", "y"},
    "start": {"x", "y", "theta", "v"},
    "goal": {"x", "y", "theta", "tau", "tolerance"},
    "object": {"position", "size", "mass"},
    "obstacles": {"min", "max", "height"},
    "planner": {"seed", "time_limit", "max_iterations", "mode"},
}
_REQUIRED = object()
# A scenario's name becomes part of file names in logs/ (recordings): a plain name only.
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}")
MAX_SEED = 2**63 - 1  # numpy's seed sequence takes any int >= 0; keep it to one word


def resolve_path(name_or_path: str) -> Path:
    """A path to a .toml file, or the name of a bundled scenario."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ScenarioError(path, "", "no such scenario file")
        return path
    bundled = SCENARIO_DIR / f"{name_or_path}.toml"
    if bundled.is_file():
        return bundled
    names = ", ".join(sorted(p.stem for p in SCENARIO_DIR.glob("*.toml") if p.stem != "regression"))
    raise ScenarioError(name_or_path, "", f"no such scenario file or bundled scenario ({names})")


def load_scenario(name_or_path: str | Path) -> Scenario:
    path = resolve_path(str(name_or_path))
    try:
        # utf-8-sig: a byte-order mark some editors put first is not a syntax error
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(path, "", f"not valid TOML: {err}") from None
    except RecursionError:
        raise ScenarioError(path, "", "not a scenario: arrays or tables nested too deeply "
                            "to read") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(path, "", f"cannot be read: {err}") from None
    return parse_scenario(data, path)


def parse_scenario(data: dict, file: str | Path = "<scenario>") -> Scenario:
    r = _Reader(file)
    r.no_unknown(data, _TOP_KEYS, "")
    name = r.string(data, "name")
    if not NAME_PATTERN.fullmatch(name):
        raise ScenarioError(file, "name", "must be a plain name of at most 100 letters, digits, "
                            f"'_', '-' or '.', not starting with '.' (it names files in logs/), "
                            f"got {_show(name)}")
    robot = r.string(data, "robot")
    robots = robot_names()
    if robot not in robots:
        raise ScenarioError(file, "robot",
                            f"must be one of {', '.join(robots)}, got {_show(robot)}")
    description = r.string(data, "description", required=False) or ""

    ws = r.table(data, "workspace")
    workspace = Workspace(x=r.interval(ws, "workspace.x"), y=r.interval(ws, "workspace.y"))

    st = r.table(data, "start")
    start = Start(x=r.number(st, "start.x"), y=r.number(st, "start.y"),
                  theta=r.number(st, "start.theta", default=0.0),
                  v=r.number(st, "start.v", default=0.0))
    if start.v < 0:
        raise ScenarioError(file, "start.v", "must be >= 0 (the robot drives forwards)")

    gl = r.table(data, "goal")
    goal = Goal(x=r.number(gl, "goal.x"), y=r.number(gl, "goal.y"),
                theta=r.number(gl, "goal.theta", default=None),
                tau=r.number(gl, "goal.tau", default=1.0),
                tolerance=r.number(gl, "goal.tolerance", default=0.10))
    if goal.tau not in (0.0, 1.0):
        raise ScenarioError(file, "goal.tau", "must be 0.0 (locomotion only) or 1.0 (task done)")
    if goal.tolerance <= 0:
        raise ScenarioError(file, "goal.tolerance", "must be > 0")

    obj = None
    if "object" in data:
        ob = r.table(data, "object")
        obj = ObjectSpec(position=r.vector(ob, "object.position", 3),
                         size=r.vector(ob, "object.size", 3),
                         mass=r.number(ob, "object.mass", default=0.05))
        if min(obj.size) <= 0:
            raise ScenarioError(file, "object.size", "every extent must be > 0")
        if obj.mass <= 0:
            raise ScenarioError(file, "object.mass", "must be > 0")

    obstacles = []
    raw_obstacles = data.get("obstacles", [])
    if not isinstance(raw_obstacles, list):
        raise ScenarioError(file, "obstacles", "must be an array of tables ([[obstacles]])")
    for i, ob in enumerate(raw_obstacles):
        key = f"obstacles[{i}]"
        if not isinstance(ob, dict):
            raise ScenarioError(file, key, "must be a table with min, max and height")
        r.no_unknown(ob, _TABLES["obstacles"], key)
        lo = r.vector(ob, f"{key}.min", 2, src_key="min")
        hi = r.vector(ob, f"{key}.max", 2, src_key="max")
        height = r.number(ob, f"{key}.height", src_key="height")
        if hi[0] <= lo[0] or hi[1] <= lo[1]:
            raise ScenarioError(file, key, "max must exceed min on both axes")
        if height <= 0:
            raise ScenarioError(file, f"{key}.height", "must be > 0")
        obstacles.append(Box(lo, hi, height))

    settings = PlannerSettings()
    if "planner" in data:
        pl = r.table(data, "planner")
        settings = PlannerSettings(
            seed=r.integer(pl, "planner.seed", default=0),
            time_limit=r.number(pl, "planner.time_limit", default=10.0),
            max_iterations=r.integer(pl, "planner.max_iterations", default=5000),
            mode=r.string(pl, "planner.mode", required=False, default="parallel"),
        )
        if settings.mode not in MODES:
            raise ScenarioError(file, "planner.mode", f"must be one of {', '.join(MODES)}, "
                                f"got {_show(settings.mode)}")
        if not 0 <= settings.seed <= MAX_SEED:
            raise ScenarioError(file, "planner.seed", f"must be an integer in 0..{MAX_SEED}, "
                                f"got {settings.seed}")
        if settings.time_limit <= 0:
            raise ScenarioError(file, "planner.time_limit", "must be > 0")
        if settings.max_iterations <= 0:
            raise ScenarioError(file, "planner.max_iterations", "must be > 0")

    events = _events(data, r, has_object=obj is not None)
    scenario = Scenario(name=name, robot=robot, description=description, workspace=workspace,
                        start=start, goal=goal, object=obj, obstacles=tuple(obstacles),
                        planner=settings, path=str(file), events=events)
    _check_geometry(scenario, file)
    return scenario


def _events(data: dict, r: _Reader, has_object: bool) -> tuple:
    """The optional `[[events]]` (scenarios/event_schema.py)."""
    if "events" not in data:
        return ()
    from scenarios.event_schema import parse_events

    return parse_events(data["events"], r, has_object)


def _check_geometry(s: Scenario, file: str | Path) -> None:
    for key, point in (("start", s.start), ("goal", s.goal)):
        if not (s.workspace.x[0] <= point.x <= s.workspace.x[1]
                and s.workspace.y[0] <= point.y <= s.workspace.y[1]):
            raise ScenarioError(file, key, f"({point.x}, {point.y}) lies outside the workspace")
    if s.goal.tau == 1.0 and s.object is None:
        raise ScenarioError(file, "goal.tau",
                            "is 1.0 (manipulate) but the scenario has no [object]")
    if s.object is not None:
        if s.object.size[2] / 2 > s.object.position[2] + SUPPORT_TOLERANCE:
            raise ScenarioError(file, "object.position", "the object sinks below the floor")
        if not _on_floor(s.object) and support_of(s.object, s.obstacles) is None:
            raise ScenarioError(
                file, "object.position",
                "an object above the floor must stand on an obstacle (a table): its bottom "
                f"z={s.object.position[2] - s.object.size[2] / 2:.3f} m matches no box top "
                "under its centre")
        for i, box in enumerate(s.obstacles):
            if _inside(s.object, box):
                raise ScenarioError(file, "object.position",
                                    f"the object is inside obstacles[{i}] (its box overlaps "
                                    "the obstacle below the obstacle's top)")


def _on_floor(obj: ObjectSpec) -> bool:
    return abs(obj.position[2] - obj.size[2] / 2) <= SUPPORT_TOLERANCE


def _inside(obj: ObjectSpec, box: Box) -> bool:
    """The object's box and the obstacle's share volume (touching on a face is fine)."""
    (x, y, z), (sx, sy, sz) = obj.position, obj.size
    tol = SUPPORT_TOLERANCE
    return (x + sx / 2 > box.min[0] + tol and x - sx / 2 < box.max[0] - tol
            and y + sy / 2 > box.min[1] + tol and y - sy / 2 < box.max[1] - tol
            and z - sz / 2 < box.height - tol)


def _show(value: object, limit: int = 60) -> str:
    """A value for an error message: short, and safe for values nested thousands deep."""
    try:
        text = repr(value)
    except RecursionError:
        text = f"<{type(value).__name__} nested too deeply>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


class _Reader:
    """Typed access to TOML values that turns every mistake into a ScenarioError."""

    def __init__(self, file: str | Path):
        self.file = file

    def fail(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(self.file, key, reason)

    def no_unknown(self, table: dict, allowed: set[str], prefix: str) -> None:
        for k in table:
            if k not in allowed:
                full = f"{prefix}.{k}" if prefix else k
                raise self.fail(full, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def table(self, data: dict, key: str) -> dict:
        if key not in data:
            raise self.fail(key, "missing required table")
        value = data[key]
        if not isinstance(value, dict):
            raise self.fail(key, "must be a table")
        self.no_unknown(value, _TABLES[key], key)
        return value

    def number(self, table: dict, key: str, default: object = _REQUIRED,
               src_key: str | None = None) -> float:
        leaf = src_key or key.rsplit(".", 1)[-1]
        if leaf not in table:
            if default is _REQUIRED:
                raise self.fail(key, "missing required key")
            return default  # type: ignore[return-value]
        value = table[leaf]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(key, f"must be a number, got {type(value).__name__} {_show(value)}")
        if not math.isfinite(value):
            raise self.fail(key, f"must be finite, got {value}")
        return float(value)

    def integer(self, table: dict, key: str, default: int) -> int:
        leaf = key.rsplit(".", 1)[-1]
        if leaf not in table:
            return default
        value = table[leaf]
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be an integer, got {_show(value)}")
        return int(value)

    def string(self, table: dict, key: str, required: bool = True,
               default: str | None = None) -> str | None:
        leaf = key.rsplit(".", 1)[-1]
        if leaf not in table:
            if required:
                raise self.fail(key, "missing required key")
            return default
        value = table[leaf]
        if not isinstance(value, str):
            raise self.fail(key, f"must be a string, got {_show(value)}")
        if key in ("name", "robot") and not value.strip():
            raise self.fail(key, "must not be empty")
        return value

    def vector(self, table: dict, key: str, n: int, src_key: str | None = None) -> tuple:
        leaf = src_key or key.rsplit(".", 1)[-1]
        if leaf not in table:
            raise self.fail(key, "missing required key")
        value = table[leaf]
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(key, f"must be an array of {n} numbers, got {_show(value)}")
        for v in value:
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise self.fail(key, f"must hold numbers only, got {_show(v)}")
            if not math.isfinite(v):
                raise self.fail(key, f"must be finite, got {v}")
        return tuple(float(v) for v in value)

    def interval(self, table: dict, key: str) -> tuple[float, float]:
        lo, hi = self.vector(table, key, 2)
        if hi <= lo:
            raise self.fail(key, f"must be [low, high] with high > low, got [{lo}, {hi}]")
        return lo, hi

