"""The `execution` block of the result file, computed from the simulation."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

FAILURES = ("no_plan", "fell", "collision", "object_dropped", "goal_missed", "diverged",
            "timeout", "replan_failed")


@dataclass
class ExecutionResult:
    success: bool
    failure: str | None
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    #: the first sim time from which every success condition held to the end (None on
    #: failure); sim_time_s adds the settle time after it
    completion_time_s: float | None = None
    final_base: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    goal_error_m: float = float("nan")
    object_initial: list[float] | None = None
    object_final: list[float] | None = None
    object_held: bool = False
    fell: bool = False
    collisions: int = 0
    #: each disturbance as applied (kind, time, values), each replan (time, reason,
    #: planning wall time, found, new cost)
    events: list[dict] = field(default_factory=list)
    replans: list[dict] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.failure is not None and self.failure not in FAILURES:
            raise ValueError(f"unknown failure reason {self.failure!r}")
        if self.success != (self.failure is None):
            raise ValueError("success must be exactly 'no failure'")

    def to_dict(self) -> dict:
        d = asdict(self)
        if d["goal_error_m"] != d["goal_error_m"]:  # NaN is not JSON
            d["goal_error_m"] = None
        return d
