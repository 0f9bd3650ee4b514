"""`[[events]]` in scenario files: every kind parses into the scene model, every mistake
is refused naming the file and the event's key."""

from pathlib import Path

import pytest

from models.events import AddObstacle, MoveObject, ObjectSlip, Push, Trigger
from scenarios.schema import SCENARIO_DIR, ScenarioError, load_scenario

GOOD = (SCENARIO_DIR / "mm_table_grasp.toml").read_text()

EVENTS = """
[[events]]
kind = "move_object"
at_time = 1.0
dx = 0.08
dy = -0.06

[[events]]
kind = "push"
near_object = 0.5
impulse = [0.0, 10.0, 0.0]

[[events]]
kind = "add_obstacle"
at_time = 3.0
min = [2.2, -0.25]
max = [2.5, 0.2]
height = 0.5

[[events]]
kind = "object_slip"
at_time = 9.0
dx = 0.0
dy = 0.0
dz = -0.01
"""


def load(tmp_path: Path, events: str, base: str = GOOD):
    path = tmp_path / "events.toml"
    path.write_text(base + events)
    return load_scenario(path), path


def test_every_kind_parses_into_the_scene_model(tmp_path: Path) -> None:
    scenario, _ = load(tmp_path, EVENTS)
    move, push, box, slip = scenario.events
    assert move == MoveObject(Trigger(at_time=1.0), dx=0.08, dy=-0.06, dyaw=0.0)
    assert push == Push(Trigger(near_object=0.5), impulse=(0.0, 10.0, 0.0))
    assert box == AddObstacle(Trigger(at_time=3.0), (2.2, -0.25), (2.5, 0.2), 0.5)
    assert slip == ObjectSlip(Trigger(at_time=9.0), 0.0, 0.0, -0.01)
    assert load_scenario(SCENARIO_DIR / "mm_table_grasp.toml").events == ()


BAD = {
    "unknown kind": ('kind = "earthquake"\nat_time = 1.0\n', "events[0].kind", "one of"),
    "no trigger": ('kind = "move_object"\ndx = 0.1\ndy = 0.0\n', "events[0]", "exactly one"),
    "two triggers": ('kind = "move_object"\nat_time = 1.0\nnear_object = 0.3\ndx = 0.1\n'
                     'dy = 0.0\n', "events[0]", "exactly one"),
    "missing value": ('kind = "move_object"\nat_time = 1.0\ndx = 0.1\n', "events[0].dy",
                      "missing"),
    "key of another kind": ('kind = "push"\nat_time = 1.0\nimpulse = [0, 1, 0]\ndx = 0.1\n',
                            "events[0].dx", "unknown key"),
    "negative time": ('kind = "push"\nat_time = -1.0\nimpulse = [0, 1, 0]\n',
                      "events[0].at_time", ">= 0"),
    "zero distance": ('kind = "push"\nnear_object = 0.0\nimpulse = [0, 1, 0]\n',
                      "events[0].near_object", "> 0"),
    "short impulse": ('kind = "push"\nat_time = 1.0\nimpulse = [0, 1]\n',
                      "events[0].impulse", "array of 3"),
    "NaN": ('kind = "object_slip"\nat_time = 1.0\ndx = nan\ndy = 0.0\ndz = 0.0\n',
            "events[0].dx", "finite"),
    "flat box": ('kind = "add_obstacle"\nat_time = 1.0\nmin = [1, 1]\nmax = [1, 2]\n'
                 'height = 0.3\n', "events[0]", "exceed"),
    "no kind": ("at_time = 1.0\n", "events[0].kind", "missing"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_event_names_file_key_and_reason(tmp_path: Path, case: str) -> None:
    body, key, reason = BAD[case]
    with pytest.raises(ScenarioError) as err:
        load(tmp_path, "\n[[events]]\n" + body)
    assert err.value.key == key and reason in err.value.reason, str(err.value)
    assert "events.toml" in str(err.value)


def test_events_must_be_an_array_of_tables(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="array of tables"):
        load(tmp_path, "", base='events = 3\n' + GOOD)


def test_moving_an_object_needs_one(tmp_path: Path) -> None:
    walk = (SCENARIO_DIR / "humanoid_walk.toml").read_text()
    assert "[object]" not in walk
    with pytest.raises(ScenarioError) as err:
        load(tmp_path, '\n[[events]]\nkind = "move_object"\nat_time = 1.0\ndx = 0.1\n'
             'dy = 0.0\n', base=walk)
    assert err.value.key == "events[0].kind" and "[object]" in err.value.reason


def test_the_cli_exits_2_on_a_bad_event(tmp_path: Path, capsys) -> None:
    from scenarios.cli import main

    _, path = load(tmp_path, "")
    path.write_text(GOOD + '\n[[events]]\nkind = "push"\nat_time = 1.0\n')
    assert main(["run", str(path), "--no-rrd"]) == 2
    assert "events[0].impulse" in capsys.readouterr().err


def test_replanning_is_on_by_default_and_can_be_switched_off() -> None:
    from scenarios.cli import _parser

    assert _parser().parse_args(["run", "mm_table_grasp"]).replan is True
    assert _parser().parse_args(["run", "mm_table_grasp", "--no-replan"]).replan is False


def test_the_humanoid_world_parks_an_event_box_too(tmp_path: Path) -> None:
    import dataclasses

    from models.g1_world import build_humanoid_world
    from models.world import EVENT_BOX_PREFIX, PARKED_Z

    scenario = load_scenario(SCENARIO_DIR / "humanoid_remove_object.toml")
    box = AddObstacle(Trigger(at_time=1.0), (1.0, -0.2), (1.2, 0.2), 0.5)
    model = build_humanoid_world(dataclasses.replace(scenario, events=(box,))).compile()
    geom = model.geom(f"{EVENT_BOX_PREFIX}0")
    assert model.geom_contype[geom.id] == 0 and model.geom_conaffinity[geom.id] == 0
    assert model.body_pos[geom.bodyid[0]][2] == PARKED_Z
