"""The batch plot draws what the table says: one bar per (scenario, mode) at its success
rate with the Wilson interval as error bar, and a dot per successful run's time."""

from matplotlib.collections import LineCollection, PathCollection
from matplotlib.patches import Rectangle

from scenarios.batch import _summarise
from scenarios.batch_plot import batch_figure, write_batch_plot


def fake_run(scenario, mode, seed, success, sim_time):
    return {"scenario": scenario, "mode": mode, "seed": seed,
            "plan": {"found": True, "cost": 5.0, "planning_time_s": 0.1},
            "execution": {"success": success, "failure": None if success else "goal_missed",
                          "sim_time_s": sim_time}}


def table():
    runs = [fake_run("room", "parallel", s, s < 3, 10.0 + s) for s in range(4)]
    runs += [fake_run("room", "sequential", s, True, 14.0 + s) for s in range(4)]
    return {"rows": _summarise(runs), "runs": runs}


def test_bars_error_bars_and_dots_follow_the_table():
    t = table()
    rate_ax, time_ax = batch_figure(t).axes
    bars = [p for p in rate_ax.patches if isinstance(p, Rectangle)]
    assert [b.get_height() for b in bars] == [0.75, 1.0]
    (caps,) = [c for c in rate_ax.collections if isinstance(c, LineCollection)]
    spans = sorted(tuple(seg[:, 1]) for seg in caps.get_segments())
    expected = sorted(tuple(row["success_ci"]) for row in t["rows"])
    assert [tuple(round(v, 9) for v in s) for s in spans] == [
        tuple(round(v, 9) for v in e) for e in expected]
    dots = [c for c in time_ax.collections if isinstance(c, PathCollection)]
    assert [sorted(d.get_offsets()[:, 1]) for d in dots] == [[10.0, 11.0, 12.0],
                                                            [14.0, 15.0, 16.0, 17.0]]
    assert "execution time" in time_ax.get_ylabel()


def test_completion_times_are_plotted_when_runs_report_them(tmp_path):
    t = table()
    for r in t["runs"]:
        r["execution"]["completion_time_s"] = r["execution"]["sim_time_s"] - 1.0
    _, time_ax = batch_figure(t).axes
    assert "completion time" in time_ax.get_ylabel()
    dots = [c for c in time_ax.collections if isinstance(c, PathCollection)]
    assert sorted(dots[0].get_offsets()[:, 1]) == [9.0, 10.0, 11.0]
    write_batch_plot(tmp_path / "p.png", t)
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
