"""The one closed loop (sim/run_loop.py) on a one-joint world: ticks, events, held forces,
the controller's failure, limits and the completion time."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import pytest

from sim.metrics import RunMonitor
from sim.run_loop import LoopLimits, run_loop


def _slider() -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.002
    body = spec.worldbody.add_body(name="cart", pos=[0, 0, 0.5])
    body.add_joint(name="x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0], mass=1.0,
                  contype=0, conaffinity=0)
    return spec.compile()


@dataclass
class Script:
    """A controller that does nothing but count ticks and stop at `end`."""

    end: float = 1.0
    fail_at: float = math.inf
    control_dt: float = 0.01
    added_sim_time: float = 0.0
    ticks: list[float] = field(default_factory=list)
    data: mujoco.MjData | None = None

    def tick(self, t: float) -> None:
        self.ticks.append(t)

    def after_physics(self) -> None:
        pass

    def finished(self, t: float) -> bool:
        return t >= self.end - 1e-9

    def failure(self) -> str | None:
        return "fell" if self.data.time >= self.fail_at - 1e-9 else None

    def signals(self, t: float) -> dict[str, float]:
        return {"x": float(self.data.qpos[0])}


@dataclass
class Kick:
    at_time: float
    dv: float

    def apply(self, model, data) -> dict:
        data.qvel[0] += self.dv
        return {"kind": "kick", "dv": self.dv}


@dataclass(frozen=True)
class Shove:
    t: float
    duration: float
    force: tuple[float, float, float] = (2.0, 0.0, 0.0)
    body: str = "cart"

    def active(self, t: float) -> bool:
        return self.t <= t < self.t + self.duration


def _run(controller: Script, **kwargs):
    model = _slider()
    data = mujoco.MjData(model)
    controller.data = data
    return model, data, run_loop(model, data, controller, RunMonitor(model, root="cart"),
                                 **kwargs)


def test_ticks_at_the_control_rate_until_finished() -> None:
    c = Script(end=0.5)
    _, data, out = _run(c)
    assert len(c.ticks) == out.ticks == 50 and out.steps == 250
    assert c.ticks[:3] == pytest.approx([0.0, 0.01, 0.02])
    assert data.time == pytest.approx(0.5) and not out.timed_out and out.failure is None


def test_events_apply_once_in_time_order_at_the_first_tick_at_or_after_their_time() -> None:
    late, early = Kick(0.305, 0.5), Kick(0.1, 1.0)
    _, data, out = _run(Script(end=0.5), events=[late, early])
    assert [e["dv"] for e in out.events] == [1.0, 0.5]
    assert [e["time"] for e in out.events] == pytest.approx([0.1, 0.31])
    assert data.qvel[0] == pytest.approx(1.5)  # no force: the kicks add up, once each
    # x: 1 m/s from 0.1 s, 1.5 m/s from 0.31 s
    assert data.qpos[0] == pytest.approx(1.0 * 0.21 + 1.5 * 0.19, abs=1e-6)


def test_a_held_force_acts_on_every_physics_step_of_its_window_only() -> None:
    _, data, _ = _run(Script(end=0.5), forces=[Shove(0.1, 0.1)])
    assert data.qvel[0] == pytest.approx(2.0 * 0.1, rel=0.02)  # impulse F dt / m


def test_the_controllers_failure_and_the_limits_end_the_run() -> None:
    _, data, out = _run(Script(end=5.0, fail_at=0.3))
    assert out.failure == "fell" and data.time == pytest.approx(0.3)
    _, data, out = _run(Script(end=5.0), limits=LoopLimits(sim_time=0.2))
    assert out.timed_out and 0.2 < data.time < 0.21 + 1e-9  # the first tick past the limit
    _, _, out = _run(Script(end=5.0), limits=LoopLimits(wall_time=0.0))
    assert out.timed_out and out.ticks == 0
    # a controller that added sim time (a replanner's stops) moves the limit by as much
    _, data, out = _run(Script(end=5.0, added_sim_time=0.3), limits=LoopLimits(sim_time=0.2))
    assert out.timed_out and 0.5 < data.time < 0.51 + 1e-9


def test_completion_time_is_the_start_of_the_last_unbroken_run_of_holding_ticks() -> None:
    c = Script(end=1.0)
    holding = [(0.2, 0.4), (0.6, 2.0)]  # holds during these sim times (after each tick)

    def holds() -> bool:
        return any(a - 1e-9 <= c.data.time < b for a, b in holding)

    _, _, out = _run(c, holds=holds)
    assert out.completion_time_s == pytest.approx(0.6)
    holding[1] = (0.6, 0.9)  # broken before the end: never completed
    _, _, out = _run(Script(end=1.0), holds=holds)
    assert out.completion_time_s is None


def test_recorder_frames_at_the_record_rate_with_the_monitors_collisions() -> None:
    frames = []

    class Probe:
        def frame(self, t, poses, scalars):
            frames.append((t, scalars))

    _run(Script(end=1.0), recorder=Probe())
    assert len(frames) == 50  # 50 Hz of 100 Hz ticks
    assert frames[1][0] == pytest.approx(0.03) and set(frames[0][1]) == {"x", "collisions"}
