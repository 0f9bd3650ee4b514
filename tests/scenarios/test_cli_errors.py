"""User mistakes exit 2 naming the file or flag; bugs exit 3 saying so; Ctrl-C exits 130."""

import dataclasses
import json
import re
from pathlib import Path

import pytest

import scenarios.api
import scenarios.execute
import scenarios.problem
from scenarios.cli import main
from scenarios.execute import default_rrd_path
from scenarios.problem import build_problem
from scenarios.schema import SCENARIO_DIR, ScenarioError, load_scenario, parse_scenario

TABLE = (SCENARIO_DIR / "mm_table_grasp.toml").read_text()
WALK = (SCENARIO_DIR / "humanoid_walk.toml").read_text()


def scenario_file(folder: Path, text: str, name: str = "s.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def quick(text: str) -> str:
    return re.sub(r"max_iterations = \d+", "max_iterations = 200", text)


def exit_code(argv: list[str]) -> int:
    """main's return value, or argparse's exit status for a usage error."""
    try:
        return main(argv)
    except SystemExit as stop:
        return stop.code


def files_in(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


# --- seeds ---------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", ["-1", "x", str(2**64)])
def test_bad_seed_flag_exits_2_naming_it(seed, capsys):
    assert exit_code(["plan", "humanoid_walk", "--seed", seed]) == 2
    err = capsys.readouterr().err
    assert "--seed" in err and "Traceback" not in err


def test_negative_planner_seed_exits_2_naming_the_key(tmp_path, capsys):
    bad = scenario_file(tmp_path, WALK.replace("seed = 0", "seed = -1"))
    assert main(["plan", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "planner.seed" in err and "Traceback" not in err


# --- file decoding -------------------------------------------------------------------------

def test_deeply_nested_toml_exits_2(tmp_path, capsys):
    deep = scenario_file(tmp_path, "name = " + "[" * 5000 + "]" * 5000 + "\n")
    assert main(["plan", str(deep)]) == 2
    err = capsys.readouterr().err
    assert str(deep) in err and "nested too deeply" in err and "Traceback" not in err


def test_utf8_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + WALK.encode())
    bundled = load_scenario(SCENARIO_DIR / "humanoid_walk.toml")
    assert dataclasses.replace(load_scenario(path), path=bundled.path) == bundled


def test_empty_mode_is_refused(tmp_path, capsys):
    bad = scenario_file(tmp_path, WALK.replace('mode = "parallel"', 'mode = ""'))
    assert main(["plan", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "planner.mode" in err and "got ''" in err


def test_a_huge_value_is_shown_short(tmp_path, capsys):
    bad = scenario_file(tmp_path, WALK.replace("x = 2.2", f'x = "{"y" * 100_000}"', 1))
    assert main(["plan", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "goal.x" in err and len(err) < 400


# --- flags ---------------------------------------------------------------------------------

def test_rrd_with_no_rrd_is_refused(tmp_path, capsys):
    rrd = tmp_path / "x.rrd"
    assert exit_code(["run", "humanoid_walk", "--rrd", str(rrd), "--no-rrd"]) == 2
    err = capsys.readouterr().err
    assert "--no-rrd: not allowed with argument --rrd" in err
    assert not rrd.exists()


# --- names ---------------------------------------------------------------------------------

BAD_NAMES = ["../../../escaped", "/tmp/x/escaped", "a/b", "a\\b", ".hidden", "..", "",
             "two words", "tab\tname", "x" * 101, "naïve", "nul\0"]


@pytest.mark.parametrize("name", BAD_NAMES)
def test_bad_names_are_refused(name):
    data = {"name": name, "robot": "humanoid", "workspace": {"x": [-1, 3], "y": [-1, 1]},
            "start": {"x": 0, "y": 0}, "goal": {"x": 2, "y": 0, "tau": 0.0}}
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data, "n.toml")
    assert err.value.key == "name"


@pytest.mark.parametrize("name", ["mm_table_grasp", "a.b-c_1", "G1-walk.v2", "0"])
def test_plain_names_are_accepted_and_recorded_inside_logs(name):
    data = {"name": name, "robot": "humanoid", "workspace": {"x": [-1, 3], "y": [-1, 1]},
            "start": {"x": 0, "y": 0}, "goal": {"x": 2, "y": 0, "tau": 0.0}}
    assert parse_scenario(data, "n.toml").name == name
    path = default_rrd_path(name, 7)
    assert path.parent == Path("logs") and path.name == f"{name}-7.rrd"
    other = default_rrd_path(name, 7, "sequential")
    assert other.parent == Path("logs") and other.name == f"{name}-7-sequential.rrd"


@pytest.mark.parametrize(("flag", "recording"), [
    ([], "mm_table_grasp-0.rrd"), (["--mode", "parallel"], "mm_table_grasp-0.rrd"),
    (["--mode", "sequential"], "mm_table_grasp-0-sequential.rrd")])
def test_a_mode_not_the_scenarios_own_is_recorded_apart(flag, recording, monkeypatch,
                                                        tmp_path):
    """Running the other mode after the scenario's own keeps both recordings."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "logs").mkdir()
    asked = []

    def interrupted_run(scenario, *, rrd, **kwargs):
        asked.append(rrd.path)
        raise KeyboardInterrupt

    monkeypatch.setattr(scenarios.api, "run", interrupted_run)
    assert main(["run", "mm_table_grasp", "--seed", "0", *flag]) == 130
    assert asked == [Path("logs") / recording]


def test_a_name_climbing_out_of_logs_writes_nothing(tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    bad = scenario_file(tmp_path, WALK.replace('name = "humanoid_walk"',
                                               'name = "../../escaped"'))
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "key 'name'" in err and str(bad) in err
    assert files_in(tmp_path) == {"work", "s.toml"}


def test_default_rrd_path_refuses_what_would_leave_logs():
    for name in ("../x", "/abs", "a/b"):
        with pytest.raises(ValueError):
            default_rrd_path(name, 0)


# --- floor objects -------------------------------------------------------------------------

TABLE_TOP = "[[obstacles]]            # the table the object stands on\nmin = [1.5, 0.30]\n" \
    "max = [1.8, 0.60]\nheight = 0.30\n"
FLOOR = TABLE.replace('name = "mm_table_grasp"', 'name = "mm_floor_grasp"').replace(
    "position = [1.65, 0.33, 0.33]", "position = [1.65, 0.45, 0.03]").replace(TABLE_TOP, "")


def test_a_floor_object_loads_and_is_an_obstacle_for_the_base(tmp_path):
    scenario = load_scenario(scenario_file(tmp_path, FLOOR))
    assert scenario.support is None
    problem, _ = build_problem(scenario)
    boxes = scenarios.problem.obstacle_boxes(scenario)
    assert [1.63, 0.43, 1.67, 0.47] in [list(map(lambda v: round(v, 2), b)) for b in boxes]
    assert len(problem.primitives) == 2


def test_a_floor_object_is_refused_for_the_humanoid_saying_why(tmp_path, capsys):
    text = (SCENARIO_DIR / "humanoid_remove_object.toml").read_text().replace(
        "position = [1.7, 0.46, 0.74]", "position = [1.7, 0.2, 0.04]")
    bad = scenario_file(tmp_path, text)
    assert main(["plan", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "object.position" in err and "0.6-0.9 m" in err and "humanoid" in err


def test_an_object_under_a_table_is_refused(tmp_path):
    assert TABLE_TOP in TABLE and TABLE_TOP not in FLOOR
    under = FLOOR.replace("[planner]", TABLE_TOP + "\n[planner]")
    with pytest.raises(ScenarioError, match=r"inside obstacles\[1\]"):
        load_scenario(scenario_file(tmp_path, under))


def test_an_object_in_the_air_is_still_refused(tmp_path):
    with pytest.raises(ScenarioError, match="matches no box top"):
        load_scenario(scenario_file(tmp_path, FLOOR.replace("0.45, 0.03]", "0.45, 0.2]")))


@pytest.mark.slow
def test_the_mobile_manipulator_picks_an_object_from_the_floor(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = scenario_file(tmp_path, FLOOR)
    out = tmp_path / "result.json"
    assert main(["run", str(path), "--seed", "0", "--out", str(out)]) == 0
    ex = json.loads(out.read_text())["execution"]
    assert ex["success"] and ex["object_held"]
    assert ex["object_final"][2] > ex["object_initial"][2] + 0.2  # lifted off the floor


# --- bugs and interrupts -------------------------------------------------------------------

def test_an_unexpected_exception_exits_3_with_the_traceback(monkeypatch, capsys, tmp_path):
    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(scenarios.problem, "plan_scenario", broken)
    out = tmp_path / "plan.json"
    assert main(["plan", "humanoid_walk", "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert "locoman: internal error: RuntimeError: boom" in err
    assert "Traceback (most recent call last)" in err and "broken" in err
    assert not out.exists()


def test_interrupt_exits_130_with_a_closed_recording_and_no_result(tmp_path, monkeypatch,
                                                                   capsys):
    from sim.rrd_inspect import inspect_recording

    def interrupted(recorder, plan, search):
        raise KeyboardInterrupt

    monkeypatch.setattr(scenarios.execute, "_record_plan", interrupted)
    scenario = scenario_file(tmp_path, quick(WALK))
    rrd, out = tmp_path / "run.rrd", tmp_path / "result.json"
    assert main(["run", str(scenario), "--rrd", str(rrd), "--out", str(out)]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert not out.exists()
    info = inspect_recording(rrd, isolate=True, timeout=60)
    assert info["complete"] and "/result" in info["entities"]
    assert files_in(tmp_path) == {"s.toml", "run.rrd"}


def test_a_plan_refused_before_simulation_leaves_no_recording(tmp_path, monkeypatch, capsys):
    def refused(recorder, plan, search):  # the recording has started: the world is in it
        raise scenarios.execute.PlanRefused("the walker cannot follow this turn")

    monkeypatch.setattr(scenarios.execute, "_record_plan", refused)
    monkeypatch.chdir(tmp_path)
    scenario = scenario_file(tmp_path, quick(WALK))
    assert main(["run", str(scenario), "--out", "out/r.json"]) == 2
    assert "refused before simulation" in capsys.readouterr().err
    assert files_in(tmp_path) == {"s.toml"}  # no logs/, no recording, no result


# --- inspect -------------------------------------------------------------------------------

def test_inspect_reads_in_a_child_with_a_time_limit(tmp_path, monkeypatch, capsys):
    from sim import rrd_inspect
    from sim.recorder import RunRecorder

    rrd = tmp_path / "ok.rrd"
    with RunRecorder(rrd, "inspect-test") as rec:
        rec.world([("floor", (0, 0, 0), (1, 1, 0.01), (200, 200, 200))])
    calls = []
    real_child = rrd_inspect._inspect_in_child

    def spy(path, timeout=None):
        calls.append(timeout)
        return real_child(path, timeout)

    monkeypatch.setattr(rrd_inspect, "_inspect_in_child", spy)
    assert main(["inspect", str(rrd), "--json"]) == 0
    assert calls and calls[0] > 0
    assert json.loads(capsys.readouterr().out)["complete"]
    with pytest.raises(rrd_inspect.RecordingError, match="did not finish"):
        rrd_inspect.inspect_recording(rrd, isolate=True, timeout=0.01)


def test_inspect_of_a_damaged_file_names_it(tmp_path, capsys):
    from sim.recorder import RunRecorder

    rrd = tmp_path / "cut.rrd"
    with RunRecorder(rrd, "cut") as rec:
        rec.world([("floor", (0, 0, 0), (1, 1, 0.01), (200, 200, 200))])
    rrd.write_bytes(rrd.read_bytes()[: rrd.stat().st_size // 2])
    assert main(["inspect", str(rrd)]) == 2
    err = capsys.readouterr().err
    assert str(rrd) in err and "Traceback" not in err


def test_inspect_of_a_fifo_does_not_hang(tmp_path, capsys):
    import os

    fifo = tmp_path / "x.rrd"
    os.mkfifo(fifo)
    assert main(["inspect", str(fifo)]) == 2
    assert "not a regular file" in capsys.readouterr().err


# --- batch sizes ---------------------------------------------------------------------------

@pytest.mark.parametrize("flags,named", [(["--seeds", "0"], "--seeds"),
                                         (["--seeds", str(10**11)], "--seeds"),
                                         (["--seeds", "1", "--workers", "0"], "--workers"),
                                         (["--seeds", "1", "--workers", "100000"], "--workers")])
def test_batch_sizes_that_are_typos_exit_2_before_any_run(flags, named, tmp_path, capsys):
    out = tmp_path / "table.json"
    assert main(["batch", "humanoid_walk", *flags, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err and not out.exists()
