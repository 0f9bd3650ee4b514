"""The scene a run happens in: workspace, start, goal, object and boxes, as frozen data.

Every layer reads this one model: the planner's problem builder, the MuJoCo world
builders in models/, the run loop and judges in sim/. It knows no file format;
scenarios/schema.py reads and validates TOML into it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from models.events import ScenarioEvent

SUPPORT_TOLERANCE = 0.01  # metres between an object's bottom and its table's top


class UnsupportedScene(ValueError):
    """A scene the chosen robot cannot do (too heavy an object, out of reach...).

    `key` names the scene part at fault in the scenario file's terms (`object.mass`), so
    the layer that read the file can say which file and key.
    """

    def __init__(self, key: str, reason: str):
        self.key, self.reason = key, reason
        super().__init__(f"{key}: {reason}")


@dataclass(frozen=True)
class Box:
    """An axis-aligned box standing on the floor (a table is one too)."""

    min: tuple[float, float]
    max: tuple[float, float]
    height: float


@dataclass(frozen=True)
class Workspace:
    x: tuple[float, float]
    y: tuple[float, float]


@dataclass(frozen=True)
class Start:
    x: float
    y: float
    theta: float = 0.0
    v: float = 0.0


@dataclass(frozen=True)
class Goal:
    x: float
    y: float
    theta: float | None = None
    tau: float = 1.0
    tolerance: float = 0.10


@dataclass(frozen=True)
class ObjectSpec:
    position: tuple[float, float, float]
    size: tuple[float, float, float]
    mass: float = 0.05


@dataclass(frozen=True)
class PlannerSettings:
    seed: int = 0
    time_limit: float = 10.0
    max_iterations: int = 5000
    mode: str = "parallel"


@dataclass(frozen=True)
class Scenario:
    """A whole scenario: the scene, the robot's name and the planner's settings.

    `description` and `path` describe where it came from; nothing below scenarios/
    reads them.
    """

    name: str
    robot: str
    workspace: Workspace
    start: Start
    goal: Goal
    description: str = ""
    object: ObjectSpec | None = None
    obstacles: tuple[Box, ...] = ()
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    path: str = ""
    events: tuple[ScenarioEvent, ...] = ()  # disturbances (models/events.py)

    @property
    def support(self) -> Box | None:
        """The obstacle the object stands on (None for an object on the floor)."""
        if self.object is None:
            return None
        return support_of(self.object, self.obstacles)

    @property
    def manipulates(self) -> bool:
        """The goal asks for the object to be taken (and there is one)."""
        return self.goal.tau > 0.0 and self.object is not None


def support_of(obj: ObjectSpec, obstacles: tuple[Box, ...]) -> Box | None:
    """The box whose top the object's bottom rests on; None on the floor or unsupported."""
    bottom = obj.position[2] - obj.size[2] / 2
    if abs(bottom) <= SUPPORT_TOLERANCE:
        return None  # on the floor: supported, no table
    for box in obstacles:
        inside = (box.min[0] <= obj.position[0] <= box.max[0]
                  and box.min[1] <= obj.position[1] <= box.max[1])
        if inside and abs(box.height - bottom) <= SUPPORT_TOLERANCE:
            return box
    return None
