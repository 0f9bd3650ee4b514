"""What happens once in a run, drawn in its recording: disturbances and replans.

The per-frame columns carry poses and signals; an event or a replan is logged at its sim
time through the recorder's `log_at` (sim/recorder.py): a TextLog under `events` or
`replans`, the box an `add_obstacle` event put into the world, a replan's new base path.
A recorder without `log_at` (a test probe) is skipped.
"""

from __future__ import annotations

import json

import numpy as np
import rerun as rr

from planner.plan import Plan

EVENT_BOX_RGB = (200, 60, 60)
REPLAN_PATH_Z = 0.015  # between the planned (0.01) and the executed (0.02) base paths
REPLAN_RGB = (0, 200, 255)
TREE_RGB = (120, 160, 200)


def record_event(recorder: object, record: dict) -> None:
    """A disturbance as applied: a warning line, and the box an add_obstacle put up."""
    log = getattr(recorder, "log_at", None)
    if log is None:
        return
    t = float(record["time"])
    log(t, "events", rr.TextLog(f"{record['kind']} at {t:.2f} s: {json.dumps(record)}",
                                level=rr.TextLogLevel.WARN))
    if record["kind"] == "add_obstacle":
        lo, hi, h = record["min"], record["max"], record["height"]
        log(t, f"world/{record['geom']}", rr.Boxes3D(
            centers=[[(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, h / 2]],
            sizes=[[hi[0] - lo[0], hi[1] - lo[1], h]], colors=[EVENT_BOX_RGB],
            fill_mode="solid"))


def record_replan(recorder: object, index: int, record: dict, plan: Plan | None,
                  tree_states: np.ndarray | None = None,
                  tree_parents: np.ndarray | None = None) -> None:
    """A replan: its reason, latency and outcome as a line, the new plan's base path, and
    the new search tree's edges on the floor."""
    log = getattr(recorder, "log_at", None)
    if log is None:
        return
    t = float(record["time"])
    found = record["found"]
    text = (f"replan {index} at {t:.2f} s ({record['reason']}): "
            + (f"new plan, cost {record['cost']:.2f} s" if found else "no plan found")
            + f", planning {record['planning_time_s']:.3f} s")
    log(t, "replans", rr.TextLog(text, level=rr.TextLogLevel.INFO if found
                                 else rr.TextLogLevel.ERROR))
    if plan is not None and plan.found and len(plan) >= 2:
        floor = np.column_stack([plan.x, plan.y, np.full(len(plan), REPLAN_PATH_Z)])
        log(t, f"replan/{index}/base_path",
            rr.LineStrips3D([floor], colors=[REPLAN_RGB], radii=[0.008]))
    if tree_states is not None and tree_parents is not None and len(tree_states) > 1:
        child = np.flatnonzero(tree_parents >= 0)
        xyz = np.column_stack([tree_states[:, 0], tree_states[:, 1],
                               np.full(len(tree_states), REPLAN_PATH_Z)])
        log(t, f"replan/{index}/tree", rr.LineStrips3D(
            np.stack([xyz[tree_parents[child]], xyz[child]], axis=1),
            colors=[TREE_RGB], radii=[0.002]))
