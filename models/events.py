"""Disturbances a scenario declares (`[[events]]`): what changes in the world, and when.

Each event fires once, either at a simulated time (`at_time`) or when the robot's centre
first comes within `near_object` metres of the object (exactly one of the two is set).
The robot is never told: it learns of an event only by measuring the world. The MuJoCo
side (sim/disturbances.py) applies them; this module is data only.
"""

from __future__ import annotations

from dataclasses import dataclass

KINDS = ("move_object", "push", "add_obstacle", "object_slip")


@dataclass(frozen=True)
class Trigger:
    """When an event fires: at a sim time (s), or on coming near the object (m)."""

    at_time: float | None = None
    near_object: float | None = None

    def __post_init__(self) -> None:
        if (self.at_time is None) == (self.near_object is None):
            raise ValueError("a trigger needs exactly one of at_time and near_object")

    def describe(self) -> dict:
        return ({"at_time": self.at_time} if self.at_time is not None
                else {"near_object": self.near_object})


@dataclass(frozen=True)
class MoveObject:
    """The object is displaced in the world frame (the perception it was planned on was
    stale): by (dx, dy) metres and turned by dyaw radians about the vertical."""

    trigger: Trigger
    dx: float
    dy: float
    dyaw: float = 0.0
    kind: str = "move_object"


@dataclass(frozen=True)
class Push:
    """An impulse (N s, world frame) on the robot's root body, through its centre of mass."""

    trigger: Trigger
    impulse: tuple[float, float, float]
    kind: str = "push"


@dataclass(frozen=True)
class AddObstacle:
    """A box standing on the floor appears (min, max: its planar corners; height, m)."""

    trigger: Trigger
    min: tuple[float, float]
    max: tuple[float, float]
    height: float
    kind: str = "add_obstacle"


@dataclass(frozen=True)
class ObjectSlip:
    """The held object is displaced by (dx, dy, dz) metres in the frame of the hand
    nearest to it."""

    trigger: Trigger
    dx: float
    dy: float
    dz: float
    kind: str = "object_slip"


ScenarioEvent = MoveObject | Push | AddObstacle | ObjectSlip
