"""A plan: timed waypoints (t, x, y, theta, v, tau, primitive) that controllers track.

The plan is the only thing the closed loop sees of the planner, so it carries the
dense, kinematically consistent reference (every edge is sampled from its integrated
steering) plus the search statistics that go into the result file.
"""

from __future__ import annotations

import bisect
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from planner.planar import wrap_angle
from planner.state import TAU, THETA, V, X, Y

if TYPE_CHECKING:
    from planner.primitive import Edge

WAYPOINT_FIELDS = ("t", "x", "y", "theta", "v", "tau")
#: an edge that lasts no longer than this (seconds) adds no waypoint
MIN_DURATION = 1e-9


class Reference(NamedTuple):
    """The plan's reference at one instant (omega is the heading rate); a named tuple
    because controllers ask for one every tick."""

    t: float
    x: float
    y: float
    theta: float
    v: float
    omega: float
    tau: float
    primitive: str


@dataclass
class Plan:
    """Timed waypoints and search statistics; `found` is False when no solution exists.

    Treat the waypoint arrays as read-only: `at` caches them as lists, and replacing an
    array drops that cache (an array edited in place would not).
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    primitive: list[str]
    found: bool = True
    cost: float = float("nan")
    iterations: int = 0
    nodes: int = 0
    planning_time_s: float = 0.0
    first_solution_time_s: float = float("nan")
    mode: str = "parallel"
    cost_history: list[tuple[float, int, float]] = field(default_factory=list)
    #: what ended the search: "iterations" (reproducible on any machine) or
    #: "time_limit" (the plan then depends on the machine's speed and load)
    stopped_by: str = "iterations"

    @classmethod
    def not_found(cls, **stats: object) -> Plan:
        empty = np.zeros(0)
        return cls(empty, empty, empty, empty, empty, empty, [], found=False, **stats)

    @classmethod
    def from_edges(cls, start: np.ndarray, edges: Sequence[Edge], dt: float, cost: float,
                   **stats: object) -> Plan:
        """The plan that runs `edges` one after the other from the full state `start`,
        each sampled from its own steering every `dt` seconds or less (at least once,
        at its end); edges of no duration add nothing."""
        rows, times, prims, t0 = [start[None, :]], [np.zeros(1)], ["start"], 0.0
        for edge in edges:
            if edge.duration <= MIN_DURATION:
                continue
            n = max(1, int(math.ceil(edge.duration / dt - 1e-9)))
            local = np.linspace(0.0, edge.duration, n + 1)[1:]
            rows.append(edge.sample(local))
            times.append(t0 + local)
            prims.extend([edge.primitive] * n)
            t0 += edge.duration
        z = np.concatenate(rows)
        return cls(t=np.concatenate(times), x=z[:, X], y=z[:, Y], theta=z[:, THETA], v=z[:, V],
                   tau=z[:, TAU], primitive=prims, found=True, cost=cost, **stats)

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    def at(self, time: float) -> Reference:
        """Interpolated reference; before the start or after the end the plan holds still.
        Called every control tick, so it works on cached Python lists, not numpy."""
        if not len(self):
            raise ValueError("an empty plan has no reference")
        t_, x_, y_, th_, v_, tau_ = self._columns()
        t = min(max(float(time), t_[0]), t_[-1])
        if len(t_) == 1:
            return Reference(t, x_[0], y_[0], th_[0], 0.0, 0.0, tau_[0], self.primitive[0])
        i = min(max(bisect.bisect_right(t_, t) - 1, 0), len(t_) - 2)
        dt = t_[i + 1] - t_[i]
        s = 0.0 if dt <= 0 else (t - t_[i]) / dt
        dtheta = wrap_angle(th_[i + 1] - th_[i])
        ended = time >= t_[-1]
        return Reference(
            t=t,
            x=x_[i] + s * (x_[i + 1] - x_[i]),
            y=y_[i] + s * (y_[i + 1] - y_[i]),
            theta=wrap_angle(th_[i] + s * dtheta),
            v=0.0 if ended else v_[i] + s * (v_[i + 1] - v_[i]),
            omega=0.0 if ended or dt <= 0 else dtheta / dt,
            tau=tau_[i] + s * (tau_[i + 1] - tau_[i]),
            primitive=self.primitive[i + 1] if s > 0 else self.primitive[i],
        )

    def __setattr__(self, name: str, value: object) -> None:
        if name in WAYPOINT_FIELDS:
            self.__dict__.pop("_cache", None)
        object.__setattr__(self, name, value)

    def _columns(self) -> tuple[list[float], ...]:
        """The waypoint columns as lists, rebuilt after a column is replaced."""
        cache = self.__dict__.get("_cache")
        if cache is None:
            cache = tuple(np.asarray(getattr(self, k), dtype=float).tolist()
                          for k in WAYPOINT_FIELDS)
            self.__dict__["_cache"] = cache
        return cache

    def summary(self) -> dict:
        """The `plan` block of the result file."""
        return {
            "found": self.found,
            "cost": _finite_or_none(self.cost),
            "iterations": self.iterations,
            "nodes": self.nodes,
            "planning_time_s": self.planning_time_s,
            "first_solution_time_s": _finite_or_none(self.first_solution_time_s),
            "waypoints": len(self),
            "stopped_by": self.stopped_by,
        }

    def to_dict(self) -> dict:
        waypoints = [
            {**{k: float(getattr(self, k)[i]) for k in WAYPOINT_FIELDS},
             "primitive": self.primitive[i]}
            for i in range(len(self))
        ]
        return {**self.summary(), "mode": self.mode,
                "cost_history": [list(row) for row in self.cost_history],
                "waypoints": waypoints}

    @classmethod
    def from_dict(cls, data: dict) -> Plan:
        rows = data["waypoints"]
        cols = {k: np.array([float(r[k]) for r in rows]) for k in WAYPOINT_FIELDS}
        return cls(
            **cols,
            primitive=[str(r["primitive"]) for r in rows],
            found=bool(data["found"]),
            cost=_none_to_nan(data.get("cost")),
            iterations=int(data.get("iterations", 0)),
            nodes=int(data.get("nodes", 0)),
            planning_time_s=float(data.get("planning_time_s", 0.0)),
            first_solution_time_s=_none_to_nan(data.get("first_solution_time_s")),
            mode=str(data.get("mode", "parallel")),
            cost_history=[tuple(r) for r in data.get("cost_history", [])],
            stopped_by=str(data.get("stopped_by", "iterations")),
        )

    def to_json(self) -> str:
        """The plan file's text. Writing it is the caller's (the CLI's outputs decide how a
        path is written: in place for a device, atomically for a file)."""
        return json.dumps(self.to_dict(), indent=1)

    @classmethod
    def load(cls, path: Path) -> Plan:
        return cls.from_dict(json.loads(Path(path).read_text()))


def _finite_or_none(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _none_to_nan(value: float | None) -> float:
    return float("nan") if value is None else float(value)
