"""Validation of a scenario file's `[[events]]` into models/events.py's dataclasses.

Called by scenarios/schema.py's parser with its reader, so a bad event fails the same way
as any other key: one ScenarioError naming the file, `events[i].key` and what is wrong.
"""

from __future__ import annotations

from typing import Any

from models.events import KINDS, AddObstacle, MoveObject, ObjectSlip, Push, ScenarioEvent, Trigger

_TRIGGER_KEYS = {"kind", "at_time", "near_object"}
_KEYS = {
    "move_object": _TRIGGER_KEYS | {"dx", "dy", "dyaw"},
    "push": _TRIGGER_KEYS | {"impulse"},
    "add_obstacle": _TRIGGER_KEYS | {"min", "max", "height"},
    "object_slip": _TRIGGER_KEYS | {"dx", "dy", "dz"},
}
_NEEDS_OBJECT = ("move_object", "object_slip")


def parse_events(raw: Any, r: Any, has_object: bool) -> tuple[ScenarioEvent, ...]:
    """`raw` is the file's `events` value; `r` the schema's reader (fail, no_unknown,
    number, vector, string)."""
    if not isinstance(raw, list):
        raise r.fail("events", "must be an array of tables ([[events]])")
    return tuple(_event(e, f"events[{i}]", r, has_object) for i, e in enumerate(raw))


def _event(e: Any, key: str, r: Any, has_object: bool) -> ScenarioEvent:
    if not isinstance(e, dict):
        raise r.fail(key, "must be a table with a kind and at_time or near_object")
    kind = r.string(e, f"{key}.kind")
    if kind not in KINDS:
        raise r.fail(f"{key}.kind", f"must be one of {', '.join(KINDS)}, got '{kind}'")
    r.no_unknown(e, _KEYS[kind], key)
    if kind in _NEEDS_OBJECT and not has_object:
        raise r.fail(f"{key}.kind", f"{kind} needs an [object] in the scenario")
    trigger = _trigger(e, key, r)
    if kind == "move_object":
        return MoveObject(trigger, dx=r.number(e, f"{key}.dx"), dy=r.number(e, f"{key}.dy"),
                          dyaw=r.number(e, f"{key}.dyaw", default=0.0))
    if kind == "push":
        return Push(trigger, impulse=r.vector(e, f"{key}.impulse", 3))
    if kind == "object_slip":
        return ObjectSlip(trigger, dx=r.number(e, f"{key}.dx"), dy=r.number(e, f"{key}.dy"),
                          dz=r.number(e, f"{key}.dz"))
    lo, hi = r.vector(e, f"{key}.min", 2), r.vector(e, f"{key}.max", 2)
    height = r.number(e, f"{key}.height")
    if hi[0] <= lo[0] or hi[1] <= lo[1]:
        raise r.fail(key, "max must exceed min on both axes")
    if height <= 0:
        raise r.fail(f"{key}.height", "must be > 0")
    return AddObstacle(trigger, min=lo, max=hi, height=height)


def _trigger(e: dict, key: str, r: Any) -> Trigger:
    at = r.number(e, f"{key}.at_time", default=None)
    near = r.number(e, f"{key}.near_object", default=None)
    if (at is None) == (near is None):
        raise r.fail(key, "needs exactly one of at_time (s) and near_object (m)")
    if at is not None and at < 0:
        raise r.fail(f"{key}.at_time", "must be >= 0")
    if near is not None and near <= 0:
        raise r.fail(f"{key}.near_object", "must be > 0")
    return Trigger(at_time=at, near_object=near)
