"""Closed-loop execution of a Plan on the G1 humanoid: the run loop (sim/run_loop.py)
with its controller (controllers/humanoid.py), judged by sim/humanoid_metrics.py.

Success is judged from the physics alone: the object held off its table, the pelvis
within the goal tolerance of (goal.x, goal.y), never fallen (pelvis height, trunk tilt),
no robot-obstacle contact on any physics step, no divergence.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.humanoid import SETTLE_TIME, HumanoidController
from controllers.humanoid_arm import ARM_SETTINGS, HumanoidArm, HumanoidArmSettings
from controllers.humanoid_grasp import WeldGrasp
from controllers.zmp_walker import ZmpWalker, check_walkable
from models.g1 import PELVIS
from models.g1_params import G1_WALK, G1WalkParams
from models.scene import Scenario
from planner.plan import Plan
from sim.execution import simulate
from sim.metrics import RunMonitor
from sim.result import ExecutionResult
from sim.robots.humanoid import ROBOT
from sim.run_loop import Recorder

WALL_TIMEOUT = 600.0   # s of wall clock before the run is abandoned as "timeout"


@dataclass(frozen=True)
class Push:
    """An external force on a body during [t, t + duration): a disturbance for tests."""

    t: float
    force: tuple[float, float, float]
    duration: float = 0.1
    body: str = PELVIS

    @property
    def impulse(self) -> float:
        return float(np.linalg.norm(self.force)) * self.duration

    def active(self, t: float) -> bool:
        return self.t <= t < self.t + self.duration


@dataclass
class HumanoidRun:
    """What a run leaves besides the result: for tests and benchmarks."""

    result: ExecutionResult
    walker: ZmpWalker
    max_tilt: float
    min_pelvis_height: float
    steps: int
    model: mujoco.MjModel
    initial_qpos: np.ndarray
    arm: HumanoidArm | None = None
    grasp: WeldGrasp | None = None
    max_hand_error: float = 0.0      # m, while descending onto the object
    monitor: RunMonitor | None = None


def run_humanoid(scenario: Scenario, plan: Plan, recorder: Recorder | None = None,
                 params: G1WalkParams = G1_WALK, *, closed_loop: bool = True,
                 pushes: tuple[Push, ...] = ()) -> ExecutionResult:
    """Walk `plan` in `scenario`'s world and judge the outcome from the physics."""
    return simulate_humanoid(scenario, plan, recorder, params, closed_loop=closed_loop,
                             pushes=pushes).result


def simulate_humanoid(scenario: Scenario, plan: Plan, recorder: Recorder | None = None,
                      params: G1WalkParams = G1_WALK, *, closed_loop: bool = True,
                      feedback: tuple[str, ...] | None = None,
                      pushes: tuple[Push, ...] = (), settle_time: float = SETTLE_TIME,
                      wall_timeout: float = WALL_TIMEOUT,
                      on_control: Callable[[mujoco.MjData], None] | None = None,
                      arm_settings: HumanoidArmSettings = ARM_SETTINGS,
                      object_shift: tuple[float, float, float] = (0.0, 0.0, 0.0)
                      ) -> HumanoidRun:
    """One run; raises PlanNotWalkable before simulating a plan it cannot follow.

    `on_control(data)` is called after every control tick, before the physics steps (the
    speed benchmark logs ctrl and qfrc_applied there to replay them on bare physics).
    `object_shift` moves the object after planning (a disturbance for tests: the plan
    was made for the scenario's position, the physics has it elsewhere).
    """
    check_walkable(plan, params)
    sim = simulate(ROBOT, scenario, plan, recorder, forces=pushes,
                   on_control=on_control, wall_timeout=wall_timeout, params=params,
                   closed_loop=closed_loop, feedback=feedback, settle_time=settle_time,
                   arm_settings=arm_settings, object_shift=object_shift)
    c: HumanoidController = sim.controller
    return HumanoidRun(result=sim.result, walker=c.walker, max_tilt=c.max_tilt,
                       min_pelvis_height=c.min_pelvis_height, steps=sim.outcome.steps,
                       model=sim.model, initial_qpos=sim.initial_qpos, arm=c.arm,
                       grasp=c.grasp, max_hand_error=c.max_hand_error, monitor=sim.monitor)
