"""Robots as plug-ins: what the stack needs from a robot, and the registry of robots by name.

A robot is its parameters and MuJoCo model (models/), its controllers (controllers/) and
one `Robot` registration that wires them to the stack: the planner's view of the robot
(footprint, base limits, how it manipulates), the world builder, the controller the run
loop ticks, the judge and the root body. Nothing outside this module and the
registrations branches on a robot's name.

The built-in robots register lazily (their modules import placo, URDFs...), so naming
them is cheap; another robot registers with `register(Robot(...))`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    import mujoco
    import numpy as np

    from models.scene import Scenario
    from planner.plan import Plan
    from planner.primitives.unicycle import UnicycleLimits
    from sim.metrics import RunMonitor
    from sim.result import ExecutionResult
    from sim.run_loop import Controller, LoopOutcome

#: the built-in robots: name -> the module whose ROBOT is its registration
BUILT_IN = {
    "mobile_manipulator": "sim.robots.mobile_manipulator",
    "humanoid": "sim.robots.humanoid",
}


class PlanRefused(ValueError):
    """The robot's controller cannot follow the plan (checked before simulating)."""


@dataclass(frozen=True)
class Locomotion:
    """The planner's view of a robot's base: footprint and unicycle limits."""

    name: str                       # the locomotion primitive's name in plans
    footprint_radius: float         # m
    limits: UnicycleLimits
    turn_in_place: bool = False


@dataclass(frozen=True)
class ManipulationRecipe:
    """How a robot grasps the scene's object, for the planner's manipulation primitive.

    `timing` carries duration, max_base_speed, engage_tau, reach_margin and
    min_turn_radius (the robot's manipulation parameters). `min_reach`: an object whose
    trigger distance is not beyond it is out of reach (the base itself is in the way).
    """

    arm: Any                        # an ArmModel-like: mount_xy, horizontal_reach(z)
    timing: Any
    balance: Callable[[np.ndarray, float], bool] | None = None
    min_reach: float = 0.0
    sampling_share: float = 0.3     # of the planner's rounds spent on manipulation
    entry_stop_share: float = 0.2   # of its entry samples standing still
    object_bias: float = 0.15       # of locomotion samples drawn where it may start


class Judge(Protocol):
    """Success judged from the physics: conditions per tick, the verdict at the end."""

    def holds(self) -> bool:
        """Every success condition that can be read now holds (goal reached, object
        taken); failures that end or spoil a run (collision, fall) are the verdict's."""

    def verdict(self, monitor: RunMonitor, outcome: LoopOutcome) -> ExecutionResult:
        """The result block from the final state (the caller adds the completion time
        and the applied events from `outcome`)."""


@dataclass(frozen=True)
class Robot:
    """One robot's registration. Every callable takes the scene it works in.

    - `locomotion()`: the planner's view of the base.
    - `manipulation(scenario)`: how it takes the object; raises
      models.scene.UnsupportedScene for an object it cannot take.
    - `build_world(scenario)`: the MuJoCo world, robot included, as an MjSpec.
    - `controller(model, data, scenario, plan, **options)`: sets the initial state in
      `data` and returns the run loop's controller.
    - `judge(scenario, model, data, controller)`: reads the outcome from the physics.
    - `check_plan(plan)`: raises PlanRefused for a plan the controller cannot follow.
    - `recorded_bodies(model)`: (entity, "body" or "site", id) shown in recordings;
      by default every body below the root body, and the object.
    - `hands`: the bodies that hold the object (an `object_slip` event is expressed in
      the frame of the one nearest to it).
    - `replanner(model, data, scenario, plan, controller, **options)`: an online
      replanner wrapping the controller (sim/replanning.py), or None if the robot has none.
    """

    name: str
    root_body: str
    locomotion: Callable[[], Locomotion]
    build_world: Callable[[Scenario], mujoco.MjSpec]
    controller: Callable[..., Controller]
    judge: Callable[[Scenario, mujoco.MjModel, mujoco.MjData, Controller], Judge]
    manipulation: Callable[[Scenario], ManipulationRecipe] | None = None
    check_plan: Callable[[Plan], None] = field(default=lambda plan: None)
    recorded_bodies: Callable[[mujoco.MjModel], list[tuple[str, str, int]]] | None = None
    #: (recorder, controller) -> an overlay drawn into a RunRecorder, with frame(data) per
    #: recorded frame and finish() after the run (the G1's footsteps, CoM, ZMP...)
    recording_overlay: Callable[[Any, Controller], Any] | None = None
    wall_timeout: float = 300.0     # s of wall clock before a run is a "timeout"
    sim_margin: float = float("inf")  # s of sim time beyond the plan before "timeout"
    hands: tuple[str, ...] = ()
    replanner: Callable[..., Controller] | None = None


_REGISTRY: dict[str, Robot] = {}


def register(robot: Robot) -> Robot:
    """Make `robot` available by its name (replacing one of the same name)."""
    _REGISTRY[robot.name] = robot
    return robot


def unregister(name: str) -> None:
    _REGISTRY.pop(name, None)


def robot_names() -> tuple[str, ...]:
    """Every robot a scenario may name: the built-in ones, then the registered."""
    return tuple(dict.fromkeys([*BUILT_IN, *_REGISTRY]))


def get_robot(name: str) -> Robot:
    """The registration of robot `name` (KeyError naming the known ones if none)."""
    if name not in _REGISTRY and name in BUILT_IN:
        register(importlib.import_module(BUILT_IN[name]).ROBOT)
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"no robot named {name!r} (known: {', '.join(robot_names())})") from None
