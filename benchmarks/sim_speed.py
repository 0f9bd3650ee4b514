"""Real-time factor of the closed loop against MuJoCo physics alone, on the same model.

Per case, one run of the full closed loop (controllers, IK, contact monitor, no recorder)
logs the controls of every tick; the physics-alone run then replays exactly those controls
with bare mj_step on a fresh copy of the same model for the same simulated time. Both
wall times are measured in this one process, so their ratio is the controllers' overhead
(the loop's own wall time: building the controllers before it is not counted). Target:
loop/physics <= TARGET, i.e. controllers and monitoring cost no more than the physics.

Each robot contributes a function returning SpeedRows; BENCHMARKS lists them, so a humanoid
section is one more function appended there.

    .venv/bin/python benchmarks/sim_speed.py [--repeat N]   (default: best of 3)
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import mujoco
import numpy as np

from models.mobile_manipulator import stow_qpos
from models.world import build_world
from sim.episodes.mm_hand_cases import straight_grasp_plan, table_scenario
from sim.mobile_manipulator_runner import CONTROL_RATE, execute

TARGET = 2.0  # loop/physics


@dataclass(frozen=True)
class SpeedRow:
    robot: str
    case: str
    sim_time_s: float
    physics_wall_s: float
    loop_wall_s: float
    success: bool

    @property
    def physics_rtf(self) -> float:
        return self.sim_time_s / self.physics_wall_s

    @property
    def loop_rtf(self) -> float:
        return self.sim_time_s / self.loop_wall_s

    @property
    def overhead(self) -> float:
        """How many times slower the closed loop is than the physics it drives."""
        return self.loop_wall_s / self.physics_wall_s


def _log_controls(out: list[np.ndarray], data: mujoco.MjData) -> None:
    out.append(data.ctrl.copy())


def _replay(model: mujoco.MjModel, controls: list[np.ndarray], substeps: int) -> float:
    """Wall seconds of bare physics under the logged controls."""
    data = mujoco.MjData(model)
    stow_qpos(model, data)  # the loop's initial state
    mujoco.mj_forward(model, data)
    start = time.perf_counter()
    for ctrl in controls:
        data.ctrl[:] = ctrl
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    return time.perf_counter() - start


def _mm_case(case: str, scenario, plan, repeat: int) -> SpeedRow:
    model = build_world(scenario).compile()
    best_loop, best_phys, result, sim_time = np.inf, np.inf, None, 0.0
    for _ in range(repeat):
        controls: list[np.ndarray] = []
        result = execute(model, scenario, plan, on_control=partial(_log_controls, controls))
        best_loop = min(best_loop, result.wall_time_s)  # the loop, not building controllers
        substeps = round(1.0 / (CONTROL_RATE * model.opt.timestep))
        sim_time = len(controls) * substeps * model.opt.timestep
        best_phys = min(best_phys, _replay(model, controls, substeps))
    return SpeedRow("mobile_manipulator", case, sim_time, best_phys, best_loop,
                    bool(result.success))


def mobile_manipulator_benchmark(repeat: int = 1) -> list[SpeedRow]:
    """Grasp while driving at 0.08 m/s (hand-built plan), and a drive without the arm."""
    rows = [_mm_case("grasp_while_driving", table_scenario(), straight_grasp_plan(), repeat),
            _mm_case("drive_only", table_scenario(manipulate=False),
                     straight_grasp_plan(manipulate=False), repeat)]
    try:
        from scenarios.problem import plan_scenario  # written by the scenario layer
        from scenarios.schema import load_scenario
    except ImportError:
        return rows
    scenario = load_scenario("mm_table_grasp")
    plan, _ = plan_scenario(scenario, seed=0, mode="parallel")
    if plan.found:
        rows.append(_mm_case("mm_table_grasp (planned)", scenario, plan, repeat))
    return rows


def _humanoid_case(case: str, scenario, plan, repeat: int) -> SpeedRow:
    """The G1 closed loop (placo walker at 100 Hz) vs bare physics under its commands.

    The walker acts through ctrl (joint targets) and qfrc_applied (feed-forward torques),
    so both are logged and replayed; the loop's wall time excludes compiling the model.
    """
    from sim.humanoid_runner import simulate_humanoid

    best_loop, best_phys, success, sim_time = np.inf, np.inf, False, 0.0
    for _ in range(repeat):
        log: list[tuple[np.ndarray, np.ndarray]] = []
        run = simulate_humanoid(scenario, plan, on_control=lambda d, log=log: log.append(
            (d.ctrl.copy(), d.qfrc_applied.copy())))
        model = run.model
        substeps = run.steps // max(1, len(log))
        sim_time = run.steps * model.opt.timestep
        best_loop = min(best_loop, run.result.wall_time_s)
        data = mujoco.MjData(model)
        data.qpos[:] = run.initial_qpos
        mujoco.mj_forward(model, data)
        start = time.perf_counter()
        for ctrl, qfrc in log:
            data.ctrl[:] = ctrl
            data.qfrc_applied[:] = qfrc
            for _ in range(substeps):
                mujoco.mj_step(model, data)
        best_phys = min(best_phys, time.perf_counter() - start)
        success = bool(run.result.success)
    return SpeedRow("humanoid", case, sim_time, best_phys, best_loop, success)


def humanoid_benchmark(repeat: int = 1) -> list[SpeedRow]:
    """The G1 walking 2 m straight, and around the box of scenarios/humanoid_walk.toml."""
    from scenarios.schema import Goal, Scenario, Start, Workspace, load_scenario
    from sim.episodes.hand_plans import humanoid_walk_plan, unicycle_plan

    line = unicycle_plan([("line", 2.0)], 0.15, 0.3, 0.4)
    open_floor = Scenario(name="g1_straight", robot="humanoid",
                          workspace=Workspace((-1.0, 3.0), (-1.0, 1.0)), start=Start(0.0, 0.0),
                          goal=Goal(2.0, 0.0, tau=0.0, tolerance=0.15))
    return [_humanoid_case("walk_2m", open_floor, line, repeat),
            _humanoid_case("humanoid_walk (hand plan)", load_scenario("humanoid_walk"),
                           humanoid_walk_plan(), repeat)]


BENCHMARKS: list[Callable[[int], list[SpeedRow]]] = [mobile_manipulator_benchmark,
                                                       humanoid_benchmark]


def format_table(rows: list[SpeedRow]) -> str:
    head = (f"{'robot':<20} {'case':<26} {'sim s':>7} {'physics RTF':>12} {'loop RTF':>9} "
            f"{'loop/physics':>13} {'target':>7} {'success':>8}")
    lines = [head, "-" * len(head)]
    for r in rows:
        met = "met" if r.overhead <= TARGET else "missed"
        lines.append(f"{r.robot:<20} {r.case:<26} {r.sim_time_s:7.1f} {r.physics_rtf:11.1f}x "
                     f"{r.loop_rtf:8.1f}x {r.overhead:12.2f}x {met:>7} {str(r.success):>8}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3,
                        help="best of N runs per case (this machine is noisy)")
    args = parser.parse_args(argv)
    rows = [row for bench in BENCHMARKS for row in bench(args.repeat)]
    print(format_table(rows))
    loop = sum(r.loop_wall_s for r in rows)
    phys = sum(r.physics_wall_s for r in rows)
    print(f"\nclosed loop / physics alone, all cases: {loop / phys:.2f}x "
          f"({sum(r.sim_time_s for r in rows):.1f} s simulated)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
