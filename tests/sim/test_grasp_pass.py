"""The speed the planner may grasp at (ManipulationParams.max_base_speed) is re-measured:
passes of benchmarks/grasp_speed_sweep.py at that speed must hold the object, so the limit
cannot rot when the controller, the gripper or the physics change."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from models.mobile_manipulator_params import MOBILE_MANIPULATOR as P
from sim.episodes.grasp_pass import JITTER, WIDTH_RANGE, PassCase, pass_episode, run_pass

LIMIT = P.manipulation.max_base_speed
SWEEP = Path(__file__).resolve().parents[2] / "benchmarks" / "grasp_speed_sweep.py"


@pytest.fixture(scope="module")
def at_limit():
    return [run_pass(PassCase.draw(LIMIT, seed)) for seed in range(5)]


def test_every_pass_at_the_planner_limit_holds_the_object(at_limit) -> None:
    for outcome in at_limit:
        assert outcome.success, outcome
        # closing starts 2.4 s into the reach (close_tau of a 3 s tau ramp); held soon after
        assert outcome.grasp_time_s is not None and 2.4 < outcome.grasp_time_s < 4.0, outcome


def test_the_hand_is_at_rest_on_the_object_when_the_fingers_close(at_limit) -> None:
    for outcome in at_limit:
        assert outcome.grasp_rel_speed is not None and outcome.grasp_rel_speed < 0.02, outcome


def test_the_passes_are_at_speed_with_the_object_off_the_plan() -> None:
    cases = [PassCase.draw(LIMIT, seed) for seed in range(5)]
    for case in cases:
        _, plan = pass_episode(case)
        manipulating = (plan.tau > 0.0) & (plan.tau < 1.0)
        np.testing.assert_allclose(plan.v[manipulating], LIMIT, rtol=1e-6)
        assert max(abs(d) for d in case.offset) <= JITTER
        assert WIDTH_RANGE[0] <= case.width <= WIDTH_RANGE[1]
    assert max(max(abs(d) for d in c.offset) for c in cases) > JITTER / 2
    # the same seed gives the same geometry at any speed (the table compares like with like)
    assert PassCase.draw(0.05, 3).offset == PassCase.draw(0.30, 3).offset


def test_an_object_out_of_reach_is_measured_as_a_failure() -> None:
    outcome = run_pass(PassCase(LIMIT, lateral=0.30, offset=(0.0, 0.10)))
    assert not outcome.success
    assert outcome.failure == "object_dropped"
    assert outcome.grasp_time_s is None


def _sweep_module():
    spec = importlib.util.spec_from_file_location("grasp_speed_sweep", SWEEP)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_chosen_speed_is_the_highest_with_every_slower_one_at_95_percent() -> None:
    chosen = _sweep_module().chosen_speed
    rows = [{"speed": s, "success_rate": r}
            for s, r in ((0.1, 1.0), (0.2, 0.95), (0.25, 0.9), (0.3, 1.0))]
    assert chosen(rows) == 0.2
    assert chosen([{"speed": 0.1, "success_rate": 0.5}]) is None


def test_the_sweep_rejects_bad_flags_with_exit_2(tmp_path: Path) -> None:
    main = _sweep_module().main
    for argv in (["--runs", "0"], ["--speeds", "0.1,fast"], ["--speeds", "0.9"],
                 ["--jitter", "0.5"], ["--mass", "0"]):
        with pytest.raises(SystemExit) as exc:
            main([*argv, "--out", str(tmp_path / "t")])
        assert exc.value.code == 2, argv
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_twenty_passes_at_the_planner_limit_succeed_at_95_percent() -> None:
    """The table's own point at the chosen speed, all 20 runs."""
    outcomes = [run_pass(PassCase.draw(LIMIT, seed)) for seed in range(20)]
    failed = [(i, o.failure) for i, o in enumerate(outcomes) if not o.success]
    assert len(failed) <= 1, failed
