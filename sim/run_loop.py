"""The closed loop every robot runs in MuJoCo: control ticks over fixed physics steps.

One tick: the timed events that fall due are applied, the controller reads the measured
state and sets its controls, the physics advances `substeps` steps (each watched by the
run monitor, with the held forces applied), the controller sees the new state, the
divergence check runs, a recording frame is written at the record rate, and the judge's
success conditions are read. The loop ends when the controller says it is finished, when
it reports a failure (a fall), on divergence, or on a simulated or wall-clock limit
("timeout").

Disturbances plug in here and nowhere else: `events` are applied once, at the first tick
whose simulated time has reached theirs, or (an event with a `due(model, data)` method
and an infinite `at_time`) at the first tick `due` holds; the robot learns of them only
by measuring. Each applied event's record goes to `on_event`. `forces` are held on a
body over an interval, checked on every physics step.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import mujoco
import numpy as np

from sim.metrics import RunMonitor

RECORD_RATE = 50.0  # Hz of recording frames

Poses = dict[str, tuple[np.ndarray, np.ndarray]]


class Recorder(Protocol):
    """What the loop asks of a recording (sim/recorder.RunRecorder is one)."""

    def frame(self, t: float, poses: Poses, scalars: dict[str, float]) -> None: ...


class Controller(Protocol):
    """A robot's controllers as the loop sees them; they read only measured state."""

    control_dt: float  # s between ticks
    #: s the run's simulated-time limit moves by (a replanner's stops and new plans; 0
    #: for a controller that runs its plan as made); read every tick
    added_sim_time: float

    def tick(self, t: float) -> None:
        """Read the state at sim time `t` and set the controls for the next tick."""

    def after_physics(self) -> None:
        """See the state the physics steps of this tick left (grasp switches, watches)."""

    def finished(self, t: float) -> bool:
        """The run is over at sim time `t` (the plan and its settle time are done)."""

    def failure(self) -> str | None:
        """A failure seen by the controller that ends the run now ("fell"), or None."""

    def signals(self, t: float) -> dict[str, float]:
        """Named scalars for the recording at sim time `t`."""


class Event(Protocol):
    """A disturbance applied once at a simulated time."""

    at_time: float

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        """Change the simulation; returns what was applied, for the result file."""


class HeldForce(Protocol):
    """A disturbance held over an interval: a wrench on one body while it is active."""

    body: str
    force: tuple[float, float, float]

    def active(self, t: float) -> bool: ...


@dataclass
class LoopOutcome:
    """What the loop saw, besides the final state in `data`."""

    timed_out: bool = False
    failure: str | None = None          # the controller's own (e.g. "fell")
    wall_time_s: float = 0.0
    ticks: int = 0
    steps: int = 0
    completion_time_s: float | None = None  # start of the final run of ticks that held
    events: list[dict] = field(default_factory=list)


@dataclass(frozen=True)
class LoopLimits:
    sim_time: float = math.inf     # s of simulated time before "timeout"
    wall_time: float = 300.0       # s of wall clock before "timeout"


def run_loop(model: mujoco.MjModel, data: mujoco.MjData, controller: Controller,
             monitor: RunMonitor, *, holds: Callable[[], bool] | None = None,
             limits: LoopLimits = LoopLimits(), recorder: Recorder | None = None,
             poses: Callable[[], Poses] | None = None, events: Sequence[Event] = (),
             forces: Sequence[HeldForce] = (),
             on_control: Callable[[mujoco.MjData], None] | None = None,
             on_event: Callable[[dict], None] | None = None,
             after_frame: Callable[[], None] | None = None) -> LoopOutcome:
    """Run `controller` on `data` until it finishes or fails; see the module docstring.

    `holds()` reads the judge's success conditions on the current state (goal reached,
    object taken); the outcome's completion time is the sim time of the first tick of
    the last unbroken run of ticks for which it held. The controller's `added_sim_time`
    moves the simulated-time limit. `on_control(data)` is called once the controls of a
    tick are set (the speed benchmark logs them there); `after_frame()` after each
    recording frame (the recorder's bodies and a robot's overlays).
    """
    dt = model.opt.timestep
    substeps = max(1, round(controller.control_dt / dt))
    record_every = max(1, round(1.0 / (RECORD_RATE * substeps * dt)))
    pending = sorted((e for e in events if math.isfinite(e.at_time)), key=lambda e: e.at_time)
    watched = [e for e in events if not math.isfinite(e.at_time) and hasattr(e, "due")]
    force_bodies = [model.body(f.body).id for f in forces]
    outcome = LoopOutcome()
    held_since: float | None = None
    step, after_step = mujoco.mj_step, monitor.after_step
    start = time.perf_counter()
    tick = 0
    while True:
        t = float(data.time)
        if controller.finished(t):
            break
        if (t > limits.sim_time + controller.added_sim_time
                or time.perf_counter() - start > limits.wall_time):
            outcome.timed_out = True
            break
        due = []
        while pending and pending[0].at_time <= t + 1e-9:
            due.append(pending.pop(0))
        if watched:
            due += [e for e in watched if e.due(model, data)]
            watched = [e for e in watched if e not in due]
        for event in due:
            outcome.events.append({"time": t, **event.apply(model, data)})
            if on_event is not None:
                on_event(outcome.events[-1])
        controller.tick(t)
        if on_control is not None:
            on_control(data)
        for _ in range(substeps):
            if forces:
                _apply_forces(data, forces, force_bodies)
            step(model, data)
            after_step(data)
        controller.after_physics()
        if monitor.check_divergence(data):
            break
        if recorder is not None and tick % record_every == 0:
            scalars = controller.signals(float(data.time))
            scalars.setdefault("collisions", float(monitor.collisions))
            recorder.frame(float(data.time), poses() if poses is not None else {}, scalars)
            if after_frame is not None:
                after_frame()
        tick += 1
        if holds is not None:
            if holds():
                if held_since is None:
                    held_since = float(data.time)
            else:
                held_since = None
        outcome.failure = controller.failure()
        if outcome.failure is not None:
            break
    outcome.wall_time_s = time.perf_counter() - start
    outcome.ticks, outcome.steps = tick, tick * substeps
    outcome.completion_time_s = held_since
    return outcome


def _apply_forces(data: mujoco.MjData, forces: Sequence[HeldForce], bodies: list[int]) -> None:
    data.xfrc_applied[:] = 0.0
    for force, body in zip(forces, bodies, strict=True):
        if force.active(data.time):
            data.xfrc_applied[body, :3] += force.force
