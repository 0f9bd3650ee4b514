"""Closed-loop execution of a Plan on the mobile manipulator: the run loop (sim/run_loop.py)
with its controller (controllers/mobile_manipulator.py), judged by sim/metrics.py.

The run lasts the plan plus a settle time; a wall-clock timeout guards against a run
that stalls.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco

from controllers.mobile_manipulator import CONTROL_RATE, SETTLE_TIME
from models.mobile_manipulator_params import MOBILE_MANIPULATOR, MobileManipulatorParams
from models.scene import Scenario
from planner.plan import Plan
from sim.execution import simulate
from sim.result import ExecutionResult
from sim.robots.mobile_manipulator import ROBOT
from sim.run_loop import Recorder

__all__ = ["CONTROL_RATE", "SETTLE_TIME", "execute", "run_mobile_manipulator"]

WALL_TIMEOUT = 300.0   # s of wall clock before the run is abandoned as "timeout"


def run_mobile_manipulator(scenario: Scenario, plan: Plan, recorder: Recorder | None = None,
                           params: MobileManipulatorParams = MOBILE_MANIPULATOR, *,
                           control_rate: float = CONTROL_RATE, settle_time: float = SETTLE_TIME,
                           wall_timeout: float = WALL_TIMEOUT) -> ExecutionResult:
    """Execute `plan` in `scenario`'s world and judge the outcome from the physics."""
    model = ROBOT.build_world(scenario).compile()
    return execute(model, scenario, plan, recorder, params, control_rate=control_rate,
                   settle_time=settle_time, wall_timeout=wall_timeout)


def execute(model: mujoco.MjModel, scenario: Scenario, plan: Plan,
            recorder: Recorder | None = None,
            params: MobileManipulatorParams = MOBILE_MANIPULATOR, *,
            control_rate: float = CONTROL_RATE, settle_time: float = SETTLE_TIME,
            wall_timeout: float = WALL_TIMEOUT,
            on_control: Callable[[mujoco.MjData], None] | None = None) -> ExecutionResult:
    """The run on a compiled world model; `on_control` sees data once the controls of a tick
    are set (the speed benchmark logs them to replay the physics alone)."""
    return simulate(ROBOT, scenario, plan, recorder, model=model,
                    on_control=on_control, wall_timeout=wall_timeout, params=params,
                    control_rate=control_rate, settle_time=settle_time).result
