"""A real run's recording, read back with Rerun's reader, holds what the simulation did."""

import numpy as np
from test_recorder import read_entity

from scenarios.execute import run_scenario
from scenarios.schema import load_scenario
from sim.rrd_inspect import inspect_recording


def test_a_real_run_records_what_the_simulation_did(tmp_path):
    rrd = tmp_path / "run.rrd"
    result = run_scenario(load_scenario("mm_table_grasp"), seed=0, rrd=rrd)
    ex = result["execution"]
    assert ex["success"] and result["rrd"] == str(rrd)

    entities = inspect_recording(rrd)["entities"]
    for path in ("/world/floor", "/world/table_1", "/world/obstacle_0", "/object",
                 "/robot/base", "/robot/hand", "/plan/base_path", "/exec/base_path",
                 "/image_space/tree/locomotion", "/image_space/tree/manipulation",
                 "/image_space/path", "/signals/tau/achieved", "/signals/base/cross_error",
                 "/planner/cost", "/result"):
        assert path in entities, path

    times, base = read_entity(rrd, "robot/base")["Transform3D:translation"]
    assert len(base) > 50 * ex["sim_time_s"] * 0.9  # logged at ~50 Hz all along
    assert abs(times[-1] - ex["sim_time_s"]) < 0.05
    assert np.allclose(np.ravel(base[-1])[:2], ex["final_base"][:2], atol=2e-3)
    _, obj = read_entity(rrd, "object")["Transform3D:translation"]
    assert np.allclose(np.ravel(obj[0]), ex["object_initial"], atol=2e-3)
    assert np.allclose(np.ravel(obj[-1]), ex["object_final"], atol=2e-3)
    _, tau = read_entity(rrd, "signals/tau/achieved")["Scalars:scalars"]
    assert float(np.ravel(tau[0])[0]) == 0.0 and float(np.ravel(tau[-1])[0]) == 1.0
    # the hand's speed relative to the object, and its value when the fingers closed:
    # unknown before, then held, under the controller's gate (ArmIKSettings.close_speed_gate)
    _, rel = read_entity(rrd, "signals/arm/hand_object_speed")["Scalars:scalars"]
    assert len(rel) == len(tau)
    _, closing = read_entity(rrd, "signals/arm/closing_speed")["Scalars:scalars"]
    closing = np.array([float(np.ravel(c)[0]) for c in closing])
    assert np.isnan(closing[0]) and np.isfinite(closing[-1])
    assert 0.0 <= closing[-1] < 0.03 and np.all(closing[np.isfinite(closing)] == closing[-1])
    _, text = read_entity(rrd, "result")["TextLog:text"]
    assert str(np.ravel(text[-1])[0]).startswith("OK")

    # the robot itself: its bodies' poses are the recorded key frames', its geoms are there
    _, drawn = read_entity(rrd, "model/base")["Transform3D:translation"]
    np.testing.assert_allclose(np.reshape(drawn, (-1, 3)), np.reshape(base, (-1, 3)), atol=1e-5)
    for geom in ("/model/base/base_shell", "/model/hand/hand_palm", "/model/forearm/forearm_link"):
        assert inspect_recording(rrd)["entities"][geom]["static"], geom
    # a parallel plan drives, then grasps while driving: the executed path changes colour
    strips = read_entity(rrd, "exec/base_path")["LineStrips3D:strips"][1][0]
    assert len(strips) >= 2
