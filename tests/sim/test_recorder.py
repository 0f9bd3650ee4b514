"""RunRecorder: what is logged is what Rerun's own reader gives back."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from sim.blueprint import signal_groups
from sim.model_geometry import BodyGeometry, GeomShape, ModelGeometry
from sim.recorder import (
    EXEC_Z,
    PLAN_Z,
    RunRecorder,
    primitive_color,
    result_markdown,
    result_text,
)
from sim.rrd_inspect import inspect_recording

REPO = Path(__file__).resolve().parents[2]
DT = 0.02


def read_entity(path: Path, entity: str) -> dict[str, tuple[np.ndarray | None, list]]:
    """{component: (sim_time seconds or None for static rows, [row value, ...])}, rows in
    time order, read with Rerun's own reader."""
    store = RrdReader(path).stream().collect()
    out: dict[str, tuple[list, list]] = {}
    for chunk in store.stream():
        if chunk.entity_path != "/" + entity:
            continue
        rb = chunk.to_record_batch()
        names = rb.schema.names
        times = rb.column("sim_time").cast("int64").to_pylist() if "sim_time" in names else None
        for field, column in zip(rb.schema, rb.columns, strict=True):
            meta = {k.decode(): v.decode() for k, v in (field.metadata or {}).items()}
            if meta.get("rerun:kind") != "data":
                continue
            ts, vals = out.setdefault(meta["rerun:component"], ([], []))
            for k, value in enumerate(column.to_pylist()):
                if value is None:
                    continue
                ts.append(None if times is None else times[k] * 1e-9)
                vals.append(value)
    result = {}
    for comp, (ts, vals) in out.items():
        if ts and ts[0] is not None:
            order = np.argsort(ts, kind="stable")
            result[comp] = (np.asarray(ts)[order], [vals[i] for i in order])
        else:
            result[comp] = (None, vals)
    return result


def random_unit_quats(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)


def test_poses_and_scalars_round_trip(tmp_path: Path, rng: np.random.Generator) -> None:
    n = 1234  # not a multiple of flush_every: the last, partial block must arrive too
    bodies = ["robot/base", "robot/arm_link", "object"]
    pos = {b: rng.uniform(-2.0, 2.0, size=(n, 3)) for b in bodies}
    quat = {b: random_unit_quats(rng, n) for b in bodies}
    sig = {s: rng.normal(size=n) for s in ["v", "yaw_error", "zmp_x", "grip"]}
    path = tmp_path / "run.rrd"
    rec = RunRecorder(path, "roundtrip", flush_every=100)
    for i in range(n):
        rec.frame(
            i * DT,
            {b: (pos[b][i], quat[b][i]) for b in bodies},
            {s: float(sig[s][i]) for s in sig},
        )
    rec.close({"success": True})

    times = np.arange(n) * DT
    for b in bodies:
        data = read_entity(path, b)
        t, tr = data["Transform3D:translation"]
        _, qs = data["Transform3D:quaternion"]
        assert len(tr) == n and len(qs) == n
        np.testing.assert_allclose(t, times, atol=1e-9)
        np.testing.assert_allclose(np.array([row[0] for row in tr]), pos[b], atol=1e-6)
        xyzw = np.array([row[0] for row in qs])
        np.testing.assert_allclose(xyzw, quat[b][:, [1, 2, 3, 0]], atol=1e-6)
    for s, values in sig.items():
        t, vals = read_entity(path, f"signals/{s}")["Scalars:scalars"]
        np.testing.assert_allclose(t, times, atol=1e-9)
        np.testing.assert_allclose(np.array([row[0] for row in vals]), values, atol=1e-12)


def test_mujoco_wxyz_becomes_rerun_xyzw(tmp_path: Path) -> None:
    half = np.pi / 4  # 90 degrees about z
    path = tmp_path / "q.rrd"
    with RunRecorder(path, "q") as rec:
        wxyz = np.array([np.cos(half), 0.0, 0.0, np.sin(half)])
        rec.frame(0.0, {"robot/base": (np.zeros(3), wxyz)}, {})
    _, qs = read_entity(path, "robot/base")["Transform3D:quaternion"]
    np.testing.assert_allclose(qs[0][0], [0.0, 0.0, np.sin(half), np.cos(half)], atol=1e-7)


def test_frame_copies_views_it_is_given(tmp_path: Path) -> None:
    """MuJoCo hands out views (data.xpos[i]) that change in place after every step."""
    buf = np.zeros(3)
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    path = tmp_path / "views.rrd"
    with RunRecorder(path, "views", flush_every=7) as rec:
        for i in range(20):
            buf[:] = [i, 2 * i, 3 * i]
            rec.frame(i * DT, {"robot/base": (buf, quat)}, {})
    _, tr = read_entity(path, "robot/base")["Transform3D:translation"]
    np.testing.assert_allclose([row[0] for row in tr], [[i, 2 * i, 3 * i] for i in range(20)])


def test_keys_may_come_and_go_between_frames(tmp_path: Path) -> None:
    path = tmp_path / "sparse.rrd"
    q = np.array([1.0, 0, 0, 0])
    with RunRecorder(path, "sparse", flush_every=8) as rec:
        for i in range(30):
            poses = {"robot/base": (np.array([i, 0.0, 0.0]), q)}
            scalars = {"always": float(i)}
            if i % 3 == 0:
                scalars["every_third"] = float(-i)
            if i >= 20:
                poses["object"] = (np.array([0.0, i, 0.0]), q)
            rec.frame(i * DT, poses, scalars)
    t, vals = read_entity(path, "signals/every_third")["Scalars:scalars"]
    np.testing.assert_allclose(t, np.arange(0, 30, 3) * DT, atol=1e-9)
    np.testing.assert_allclose([v[0] for v in vals], -np.arange(0, 30, 3))
    t, tr = read_entity(path, "object")["Transform3D:translation"]
    np.testing.assert_allclose(t, np.arange(20, 30) * DT, atol=1e-9)
    assert [row[0][1] for row in tr] == list(range(20, 30))
    assert len(read_entity(path, "signals/always")["Scalars:scalars"][1]) == 30


def test_world_boxes_are_static_with_half_sizes(tmp_path: Path) -> None:
    path = tmp_path / "world.rrd"
    with RunRecorder(path, "world") as rec:
        rec.world(
            [
                ("floor", (0.0, 0.0, -0.01), (6.0, 4.0, 0.02), (0.5, 0.5, 0.5)),
                ("table", (1.2, 0.45, 0.15), (0.2, 0.2, 0.3), (139, 69, 19)),
            ]
        )
    table = read_entity(path, "world/table")
    times, centers = table["Boxes3D:centers"]
    assert times is None  # static
    np.testing.assert_allclose(centers[0][0], [1.2, 0.45, 0.15], atol=1e-6)
    np.testing.assert_allclose(table["Boxes3D:half_sizes"][1][0][0], [0.1, 0.1, 0.15], atol=1e-6)
    floor = read_entity(path, "world/floor")
    # Float colours in [0, 1] are scaled to 0-255; Rerun packs RGBA into one uint32.
    assert floor["Boxes3D:colors"][1][0][0] == (128 << 24) | (128 << 16) | (128 << 8) | 255


def make_tree(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    states = np.column_stack(
        [
            rng.uniform(0, 3, n),
            rng.uniform(-1, 1, n),
            rng.uniform(-3, 3, n),
            rng.uniform(0, 0.5, n),
            rng.uniform(0, 1, n),
        ]
    )
    parents = np.array([-1] + [int(rng.integers(0, i)) for i in range(1, n)])
    primitive = rng.integers(0, 3, n)
    return states, parents, primitive


def test_planner_tree_edges_go_from_parent_to_child(tmp_path: Path, rng: np.random.Generator):
    states, parents, primitive = make_tree(rng, 200)
    names = ["locomotion", "manipulation", "loco/manip"]
    path_idx = np.array([0, 5, 17, 42])
    path = tmp_path / "tree.rrd"
    with RunRecorder(path, "tree") as rec:
        rec.planner_tree(states, parents, primitive, names, states[path_idx], primitive[path_idx])

    xyt = states[:, [0, 1, 4]]
    for p, name in enumerate(["locomotion", "manipulation", "loco_manip"]):
        data = read_entity(path, f"image_space/tree/{name}")
        strips = data["LineStrips3D:strips"][1][0]
        children = np.flatnonzero((primitive == p) & (parents >= 0))
        assert len(strips) == len(children)
        got = np.array(strips)
        np.testing.assert_allclose(got[:, 0], xyt[parents[children]], atol=1e-6)
        np.testing.assert_allclose(got[:, 1], xyt[children], atol=1e-6)
        nodes = data["Points3D:positions"][1][0]
        assert len(nodes) == int(np.sum(primitive == p))
        r, g, b = (int(c) for c in primitive_color(p))
        assert data["LineStrips3D:colors"][1][0][0] == (r << 24) | (g << 16) | (b << 8) | 255

    img = read_entity(path, "image_space/path")
    segments = np.array(img["LineStrips3D:strips"][1][0])
    assert segments.shape == (len(path_idx) - 1, 2, 3)
    np.testing.assert_allclose(segments[:, 0], xyt[path_idx[:-1]], atol=1e-6)
    np.testing.assert_allclose(segments[:, 1], xyt[path_idx[1:]], atol=1e-6)
    base = np.array(read_entity(path, "plan/base_path")["LineStrips3D:strips"][1][0][0])
    np.testing.assert_allclose(base[:, :2], states[path_idx, :2], atol=1e-6)
    np.testing.assert_allclose(base[:, 2], PLAN_Z, atol=1e-7)


def test_planner_tree_rejects_mismatched_arrays(tmp_path: Path, rng: np.random.Generator):
    states, parents, primitive = make_tree(rng, 10)
    with RunRecorder(tmp_path / "bad.rrd", "bad") as rec:
        with pytest.raises(ValueError, match="parents has 9"):
            rec.planner_tree(states, parents[:-1], primitive, ["a"], states[:2], primitive[:2])
        with pytest.raises(ValueError, match="parents must be -1 or a node index"):
            bad = parents.copy()
            bad[3] = 10
            rec.planner_tree(states, bad, primitive, ["a"], states[:2], primitive[:2])


def test_cost_history_drops_rows_without_a_solution(tmp_path: Path) -> None:
    path = tmp_path / "cost.rrd"
    rows = [(0.01, 5, float("inf")), (0.05, 40, 12.5), (0.3, 200, 11.9), (1.0, 900, 11.2)]
    with RunRecorder(path, "cost") as rec:
        rec.cost_history(rows)
    store = RrdReader(path).stream().collect()
    [chunk] = [c for c in store.stream() if c.entity_path == "/planner/cost"]
    rb = chunk.to_record_batch()
    assert rb.column("planner_iteration").to_pylist() == [40, 200, 900]
    secs = np.array(rb.column("planner_time").cast("int64").to_pylist()) * 1e-9
    np.testing.assert_allclose(secs, [0.05, 0.3, 1.0], atol=1e-9)
    assert [v[0] for v in rb.column("Scalars:scalars").to_pylist()] == [12.5, 11.9, 11.2]
    [curve] = [c for c in store.stream() if c.entity_path == "/planner/cost_curve"]
    bars = curve.to_record_batch()
    # the bars are the excess over the final cost, so a small improvement stays visible
    [[values]] = bars.column("BarChart:values").to_pylist()
    [[abscissa]] = bars.column("BarChart:abscissa").to_pylist()
    np.testing.assert_allclose(values["buffer"], [1.3, 0.7, 0.0], atol=1e-12)
    np.testing.assert_allclose(abscissa["buffer"], [0.05, 0.3, 1.0])


def test_executed_base_path_is_logged_at_close(tmp_path: Path) -> None:
    path = tmp_path / "exec.rrd"
    q = np.array([1.0, 0, 0, 0])
    xs = np.linspace(0, 2, 57)
    with RunRecorder(path, "exec", base_entity="robot/pelvis", flush_every=10) as rec:
        for i, x in enumerate(xs):
            rec.frame(
                i * DT,
                {"robot/pelvis": (np.array([x, x**2, 0.7]), q), "robot/hand": (np.ones(3), q)},
                {},
            )
    line = np.array(read_entity(path, "exec/base_path")["LineStrips3D:strips"][1][0][0])
    np.testing.assert_allclose(line[:, 0], xs, atol=1e-6)
    np.testing.assert_allclose(line[:, 1], xs**2, atol=1e-5)
    np.testing.assert_allclose(line[:, 2], EXEC_Z, atol=1e-7)


def read_result(path: Path) -> tuple[float, str, str]:
    data = read_entity(path, "result")
    times, texts = data["TextLog:text"]
    _, levels = data["TextLog:level"]
    return float(times[-1]), texts[-1][0], levels[-1][0]


def test_failed_run_is_readable_and_ends_with_the_failure(tmp_path: Path) -> None:
    path = tmp_path / "fail.rrd"
    rec = RunRecorder(path, "fail", flush_every=50)
    for i in range(120):
        rec.frame(
            i * DT,
            {"robot/base": (np.array([i * 0.01, 0, 0]), np.array([1.0, 0, 0, 0]))},
            {"v": 0.5},
        )
    result = {"scenario": "mm_table_grasp", "execution": {"success": False, "failure": "fell"}}
    rec.close(result, failure="fell")
    t, text, level = read_result(path)
    assert t == pytest.approx(119 * DT)
    assert level == "ERROR"
    first, rest = text.split("\n", 1)
    assert first == "FAILED: fell"
    assert json.loads(rest) == result
    # The result is the last thing on the sim_time timeline.
    times, _ = read_entity(path, "robot/base")["Transform3D:translation"]
    assert times.max() <= t


def test_success_is_info_and_failure_read_from_the_result(tmp_path: Path) -> None:
    ok_path, bad_path = tmp_path / "ok.rrd", tmp_path / "bad.rrd"
    with RunRecorder(ok_path, "ok") as rec:
        rec.frame(1.5, {}, {"v": 1.0})
        rec.close({"execution": {"success": True, "failure": None}})
    assert read_result(ok_path)[1:] == (
        'OK\n{"execution": {"failure": null, "success": true}}',
        "INFO",
    )
    with RunRecorder(bad_path, "bad") as rec:
        rec.close({"execution": {"success": False, "failure": "goal_missed"}})
    t, text, level = read_result(bad_path)
    assert (t, text.splitlines()[0], level) == (0.0, "FAILED: goal_missed", "ERROR")


def test_exception_in_with_block_is_recorded(tmp_path: Path) -> None:
    path = tmp_path / "crash.rrd"
    with pytest.raises(ZeroDivisionError):
        with RunRecorder(path, "crash") as rec:
            rec.frame(0.3, {"robot/base": (np.zeros(3), np.array([1.0, 0, 0, 0]))}, {})
            _ = 1 / 0
    t, text, level = read_result(path)
    assert (t, level) == (pytest.approx(0.3), "ERROR")
    assert text == "FAILED: exception: ZeroDivisionError: division by zero"


def test_close_twice_is_harmless_and_frame_after_close_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "twice.rrd"
    rec = RunRecorder(path, "twice")
    rec.close(failure="timeout")
    rec.close({"success": True})  # ignored: the first close wins
    assert read_result(path)[1] == "FAILED: timeout"
    with pytest.raises(RuntimeError, match="after close"):
        rec.frame(0.0, {}, {})
    with pytest.raises(RuntimeError, match="closed"):
        rec.world([])


def blueprint_views(path: Path) -> dict[str, str]:
    """{view name: view class} of the recording's (only) blueprint."""
    reader = RrdReader(path)
    assert len(reader.blueprints()) == 1
    views = {}
    for chunk in reader.stream(store=reader.blueprints()[0]).collect().stream():
        rb = chunk.to_record_batch()
        if "ViewBlueprint:display_name" in rb.schema.names:
            name = rb.column("ViewBlueprint:display_name").to_pylist()[0][0]
            views[name] = rb.column("ViewBlueprint:class_identifier").to_pylist()[0][0]
    return views


def test_blueprint_and_recording_name_are_in_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bp.rrd"
    with RunRecorder(path, "named_run"):
        pass
    assert blueprint_views(path) == {
        "world": "3D",
        "result": "TextDocument",
        "image space (x, y, tau)": "3D",
        "signals": "TimeSeries",
        "plan cost above the final (s) / planning s": "BarChart",
    }
    reader = RrdReader(path)
    assert [r.application_id for r in reader.recordings()] == ["locoman"]
    props = read_entity(path, "__properties")
    assert props["RecordingInfo:name"][1][0] == ["named_run"]


def test_signals_get_one_plot_per_subsystem_and_unit(tmp_path: Path) -> None:
    path = tmp_path / "groups.rrd"
    names = ["base/along_error", "base/heading_error", "base/v_cmd", "tau/planned",
             "tau/achieved", "arm/yaw_target", "arm/yaw_measured", "arm/grip_error",
             "arm/hand_object_speed", "walk/com_x", "walk/zmp_planned_x", "walk/dcm_y",
             "arm/phase", "collisions", "replan/count", "mystery"]
    with RunRecorder(path, "groups") as rec:
        rec.frame(0.0, {}, {n: 0.0 for n in names})
    assert dict(signal_groups(names)) == {
        "base tracking errors (m, rad)": ["base/along_error", "base/heading_error"],
        "base speeds (m/s, rad/s)": ["base/v_cmd"],
        "arm joints (rad)": ["arm/yaw_target", "arm/yaw_measured"],
        "tau planned / achieved": ["tau/planned", "tau/achieved"],
        "grasp (m)": ["arm/grip_error"],
        "hand vs object speed (m/s)": ["arm/hand_object_speed"],
        "G1 CoM / ZMP / DCM x (m)": ["walk/com_x", "walk/zmp_planned_x"],
        "G1 CoM / ZMP / DCM y (m)": ["walk/dcm_y"],
        "phases (codes)": ["arm/phase"],
        "collisions (count)": ["collisions"],
        "replanning (braking flag, replans)": ["replan/count"],
        "other signals": ["mystery"],
    }
    views = blueprint_views(path)
    plots = {name for name, kind in views.items() if kind == "TimeSeries"}
    assert plots == set(dict(signal_groups(names)))


def test_result_summary_is_one_readable_line_per_key(tmp_path: Path) -> None:
    path = tmp_path / "summary.rrd"
    result = {"scenario": "s", "execution": {"success": False, "failure": "fell",
                                             "goal_error_m": 0.25}}
    with RunRecorder(path, "summary") as rec:
        rec.close(result)
    times, docs = read_entity(path, "result_summary")["TextDocument:text"]
    assert times is None  # static: shown whatever the time cursor
    lines = docs[0][0].splitlines()
    assert lines[0] == "## FAILED: fell"
    assert lines[1:] == ['- **execution.success**: false', '- **execution.failure**: "fell"',
                         '- **execution.goal_error_m**: 0.25', '- **scenario**: "s"']
    assert result_markdown(None, None) == "## OK"


def test_result_text_without_result() -> None:
    assert result_text(None, None) == ("OK", False)
    assert result_text(None, "no_plan") == ("FAILED: no_plan", True)
    assert result_text({"success": False}, None)[0].startswith("FAILED: unsuccessful\n")


def test_a_killed_run_leaves_every_flushed_frame(tmp_path: Path) -> None:
    """No close(), no atexit: the process dies by SIGKILL after 2.5 flush blocks."""
    path = tmp_path / "killed.rrd"
    script = textwrap.dedent(
        f"""
        import os, signal
        import numpy as np
        from sim.recorder import RunRecorder
        rec = RunRecorder({str(path)!r}, "killed", flush_every=100)
        for i in range(250):
            rec.frame(i * 0.02, {{"robot/base": (np.array([i, 0.0, 0.0]),
                                                np.array([1.0, 0, 0, 0]))}}, {{"v": float(i)}})
        os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, check=False)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()
    with pytest.warns(Warning, match="no footer"):  # close() never ran
        _, tr = read_entity(path, "robot/base")["Transform3D:translation"]
    assert 200 <= len(tr) <= 250
    assert [row[0][0] for row in tr] == list(range(len(tr)))


def test_recorder_does_not_import_mujoco() -> None:
    code = "import sys, sim.recorder; print('mujoco' in sys.modules)"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "False"


def test_nested_pose_entities_are_refused(tmp_path: Path) -> None:
    """World poses on nested entities would be composed by Rerun, placing the child twice."""
    q = np.array([1.0, 0, 0, 0])
    with RunRecorder(tmp_path / "nested.rrd", "nested") as rec:
        rec.frame(0.0, {"robot/base": (np.zeros(3), q)}, {})
        with pytest.raises(ValueError, match="nested"):
            rec.frame(0.02, {"robot/base": (np.zeros(3), q), "robot/base/arm": (np.ones(3), q)}, {})
        rec.frame(0.04, {"robot/base": (np.zeros(3), q), "robot/base_arm": (np.ones(3), q)}, {})


def test_executed_path_is_coloured_by_the_primitive_the_plan_runs(tmp_path: Path) -> None:
    """Plan: locomotion for 0-1 s, manipulation 1-2 s, locomotion 2-3 s; the executed base
    path becomes three strips in those colours that join without a gap."""
    path = tmp_path / "colours.rrd"
    states = np.zeros((4, 5))
    states[:, 0] = [0.0, 1.0, 2.0, 3.0]
    prim = np.array([0, 0, 1, 0])
    q = np.array([1.0, 0, 0, 0])
    with RunRecorder(path, "colours", flush_every=7) as rec:
        rec.planner_tree(states, np.array([-1, 0, 1, 2]), prim, ["loco", "manip"], states,
                         prim, path_times=np.array([0.0, 1.0, 2.0, 3.0]))
        for i in range(31):
            rec.frame(i * 0.1, {"robot/base": (np.array([i * 0.1, 0.0, 0.0]), q)}, {})
        with pytest.raises(ValueError, match="path_times has 2"):
            rec.planner_tree(states, np.array([-1, 0, 1, 2]), prim, ["a"], states, prim,
                             path_times=np.zeros(2))
    data = read_entity(path, "exec/base_path")
    strips = [np.array(s) for s in data["LineStrips3D:strips"][1][0]]
    colours = [c for c in data["LineStrips3D:colors"][1][0]]
    assert len(strips) == 3
    assert [round(s[-1, 0], 6) for s in strips] == [1.0, 2.0, 3.0]
    assert [round(s[0, 0], 6) for s in strips] == [0.0, 1.0, 2.0]  # joined, no gap
    packed = [int.from_bytes(bytes([*primitive_color(p), 255]), "big") for p in (0, 1, 0)]
    assert colours == packed


def test_model_geometry_is_static_and_bodies_move_it(tmp_path: Path,
                                                     rng: np.random.Generator) -> None:
    """log_geometry() + bodies(): the shapes once, in the body frame; every body's pose per
    frame, read back as given (float32)."""
    geometry = ModelGeometry((
        BodyGeometry("base", 1, (GeomShape("shell", "cylinder", np.zeros(3),
                                           np.array([1.0, 0, 0, 0]), np.array([0.17, 0.04, 0]),
                                           np.array([70, 70, 90, 255], np.uint8)),)),
        BodyGeometry("link", 3, (GeomShape("box", "box", np.array([0.1, 0, 0]),
                                           np.array([1.0, 0, 0, 0]), np.array([0.1, 0.02, 0.02]),
                                           np.array([230, 150, 25, 255], np.uint8)),
                                 GeomShape("box", "capsule", np.zeros(3),
                                           np.array([1.0, 0, 0, 0]), np.array([0.02, 0.1, 0]),
                                           np.array([1, 2, 3, 255], np.uint8)))),
    ))

    class Data:
        time = 0.0
        xpos = np.zeros((4, 3))
        xquat = np.tile([1.0, 0, 0, 0], (4, 1))

    n = 45
    pos = rng.uniform(-1, 1, size=(n, 4, 3))
    quat = random_unit_quats(rng, n * 4).reshape(n, 4, 4)
    path = tmp_path / "bodies.rrd"
    with RunRecorder(path, "bodies", flush_every=20) as rec:
        rec.log_geometry(geometry)
        with pytest.raises(RuntimeError, match="logged once"):
            rec.log_geometry(geometry)
        for i in range(n):
            Data.time, Data.xpos, Data.xquat = i * DT, pos[i], quat[i]
            rec.bodies(Data)
    for entity, row in (("model/base", 1), ("model/link", 3)):
        data = read_entity(path, entity)
        times, tr = data["Transform3D:translation"]
        np.testing.assert_allclose(times, np.arange(n) * DT, atol=1e-9)
        np.testing.assert_allclose(np.array(tr).reshape(n, 3), pos[:, row], atol=1e-6)
        _, q = data["Transform3D:quaternion"]
        np.testing.assert_allclose(np.array(q).reshape(n, 4), quat[:, row][:, [1, 2, 3, 0]],
                                   atol=1e-6)
    cyl = read_entity(path, "model/base/shell")
    assert cyl["Cylinders3D:lengths"][0] is None  # static
    assert cyl["Cylinders3D:lengths"][1][0] == [pytest.approx(0.08)]
    box = read_entity(path, "model/link/box")
    np.testing.assert_allclose(box["Boxes3D:half_sizes"][1][0][0], [0.1, 0.02, 0.02], atol=1e-7)
    np.testing.assert_allclose(box["Boxes3D:centers"][1][0][0], [0.1, 0, 0], atol=1e-7)
    # two geoms with one name get two entities; a capsule starts half its length below
    capsule = read_entity(path, "model/link/box_")
    np.testing.assert_allclose(capsule["Capsules3D:translations"][1][0][0], [0, 0, -0.1],
                               atol=1e-7)
    assert "/model/link/box_" in inspect_recording(path)["entities"]


def test_markers_and_outlines_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "markers.rrd"
    n = 33
    with RunRecorder(path, "markers", flush_every=10) as rec:
        rec.attach_point("com", (255, 0, 0), 0.03, "CoM")
        for i in range(n):
            rec.markers(i * DT, {"com": (i, 0.5, 0.7), "zmp": (i, -0.5, 0.0)})
            k = 3 + i % 5  # the polygon's corner count changes from frame to frame
            corners = np.column_stack([np.cos(np.arange(k)), np.sin(np.arange(k)), np.full(k, i)])
            rec.outline(i * DT, "support", corners)
            rec.outline(i * DT + 0.001, "support", corners + 0.0004)  # the same, within 1 mm
        with pytest.raises(ValueError, match="corners"):
            rec.outline(1.0, "support", np.zeros((16, 3)))
    times, tr = read_entity(path, "markers/com")["Transform3D:translation"]
    np.testing.assert_allclose(times, np.arange(n) * DT, atol=1e-9)
    np.testing.assert_allclose(np.array(tr).reshape(n, 3)[:, 0], np.arange(n), atol=1e-6)
    _, zmp = read_entity(path, "markers/zmp")["Transform3D:translation"]
    np.testing.assert_allclose(np.array(zmp).reshape(n, 3)[:, 1], -0.5, atol=1e-6)
    assert read_entity(path, "markers/com")["Points3D:positions"][0] is None  # static point
    times, strips = read_entity(path, "outlines/support")["LineStrips3D:strips"]
    assert len(strips) == n
    for i, row in enumerate(strips):
        pts = np.array(row[0])
        k = 3 + i % 5
        np.testing.assert_allclose(pts[:k, 0], np.cos(np.arange(k)), atol=1e-6)
        np.testing.assert_allclose(pts[k:], np.tile(pts[0], (len(pts) - k, 1)), atol=1e-7)
        assert pts[0, 2] == i
