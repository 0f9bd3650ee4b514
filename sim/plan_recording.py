"""The plan's part of a run recording: the P-Search* tree and path in the image space
(x, y, tau), the planned and executed base paths on the floor, and the best-cost curve.

Entity paths are listed in sim/recorder.py; the recorder calls these on its stream.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from sim.recording_layout import (
    EXEC_Z,
    PLAN_Z,
    PLANNER_ITERATION,
    PLANNER_TIME,
    entity_name,
    primitive_color,
    primitive_name,
)


def _image_xyz(states: np.ndarray, tau_scale: float) -> np.ndarray:
    return np.column_stack([states[:, 0], states[:, 1], tau_scale * states[:, 4]])


def log_planner_tree(
    rec: rr.RecordingStream,
    tau_scale: float,
    states: np.ndarray,
    parents: np.ndarray,
    primitive: np.ndarray,
    primitive_names: list[str],
    path_states: np.ndarray,
    path_primitive: np.ndarray,
    path_times: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The search tree and the chosen path in the image space (x, y, tau), one colour per
    primitive as in the P-Search* figures, and the planned base path on the floor.

    `states` is (N, 5) with columns x y theta v tau; `parents[i]` is the parent node of
    node i (-1 for the root); `primitive[i]` the primitive that reached node i.
    `path_times` (seconds from the plan's start, one per path state) is returned with the
    path's primitives, for `log_exec_path` to colour the executed base path; None without.
    """
    states = np.asarray(states, dtype=np.float64).reshape(-1, 5)
    parents = np.asarray(parents, dtype=np.int64).reshape(-1)
    primitive = np.asarray(primitive, dtype=np.int64).reshape(-1)
    path_states = np.asarray(path_states, dtype=np.float64).reshape(-1, 5)
    path_primitive = np.asarray(path_primitive, dtype=np.int64).reshape(-1)
    n = len(states)
    if len(parents) != n or len(primitive) != n:
        raise ValueError(
            f"planner_tree: states has {n} rows but parents has {len(parents)} and "
            f"primitive has {len(primitive)}"
        )
    if len(path_primitive) != len(path_states):
        raise ValueError(
            f"planner_tree: path_states has {len(path_states)} rows but path_primitive "
            f"has {len(path_primitive)}"
        )
    if np.any((parents < -1) | (parents >= n)):
        raise ValueError("planner_tree: parents must be -1 or a node index")
    if path_times is not None:
        path_times = np.asarray(path_times, dtype=np.float64).reshape(-1)
        if len(path_times) != len(path_states):
            raise ValueError(
                f"planner_tree: path_states has {len(path_states)} rows but path_times "
                f"has {len(path_times)}"
            )

    xyt = _image_xyz(states, tau_scale)
    for p in np.unique(primitive):
        name = entity_name(primitive_name(primitive_names, p))
        nodes = primitive == p
        children = np.flatnonzero(nodes & (parents >= 0))
        color = primitive_color(p)
        entity = f"image_space/tree/{name}"
        if len(children):
            strips = np.stack([xyt[parents[children]], xyt[children]], axis=1)
            rec.log(
                entity,
                rr.LineStrips3D(strips, colors=[color], radii=[0.003]),
                static=True,
            )
        rec.log(
            entity, rr.Points3D(xyt[nodes], colors=[color], radii=[0.006]), static=True
        )

    if len(path_states):
        pxyt = _image_xyz(path_states, tau_scale)
        # One two-point strip per path segment, coloured by the segment's end primitive.
        if len(path_states) >= 2:
            strips = np.stack([pxyt[:-1], pxyt[1:]], axis=1)
            colors = np.array([primitive_color(p) for p in path_primitive[1:]])
            rec.log(
                "image_space/path",
                rr.LineStrips3D(strips, colors=colors, radii=[0.012]),
                static=True,
            )
        rec.log(
            "image_space/path",
            rr.Points3D(
                pxyt,
                colors=np.array([primitive_color(p) for p in path_primitive]),
                radii=[0.02],
            ),
            static=True,
        )
        floor = np.column_stack(
            [path_states[:, 0], path_states[:, 1], np.full(len(path_states), PLAN_Z)]
        )
        rec.log(
            "plan/base_path",
            rr.LineStrips3D([floor], colors=[[255, 200, 0]], radii=[0.01]),
            static=True,
        )
    if path_times is None:
        return None
    return path_times, path_primitive


def log_cost_history(rec: rr.RecordingStream, rows: list[tuple[float, int, float]]) -> None:
    """The planner's best cost over wall time and iterations (`planner/cost`), and how
    far above the final plan's cost it was over planning time (`planner/cost_curve`);
    rows with no solution yet (non-finite cost) are left out."""
    if not rows:
        return
    arr = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
    keep = np.isfinite(arr[:, 2])
    arr = arr[keep]
    if not len(arr):
        return
    rec.send_columns(
        "planner/cost",
        indexes=[
            rr.TimeColumn(PLANNER_TIME, duration=arr[:, 0]),
            rr.TimeColumn(PLANNER_ITERATION, sequence=arr[:, 1].astype(np.int64)),
        ],
        columns=rr.Scalars.columns(scalars=arr[:, 2]),
    )
    # The best cost is a step function of time: bars between consecutive improvements,
    # as the excess over the final plan's cost (a bar chart's axis starts at 0, and bars
    # of 12.4 s and 12.3 s look the same: the improvement is what a user looks for).
    widths = np.diff(np.append(arr[:, 0], arr[-1, 0] * 1.05 + 1e-3))
    rec.log(
        "planner/cost_curve",
        rr.BarChart(arr[:, 2] - arr[-1, 2], abscissa=arr[:, 0], widths=widths,
                    color=[31, 119, 180]),
        static=True,
    )


def log_exec_path(
    rec: rr.RecordingStream,
    base_path: list[np.ndarray],
    base_times: list[np.ndarray],
    plan: tuple[np.ndarray, np.ndarray] | None,
) -> None:
    """`exec/base_path`: the executed (x, y) blocks `base_path` (at `base_times`), one strip
    per stretch of time the plan `(path_times, path_primitive)` spends in one primitive, in
    that primitive's colour; one cyan strip without a plan."""
    plan_times, plan_primitive = (None, None) if plan is None else plan
    if not base_path:
        return
    xy = np.concatenate(base_path)
    if len(xy) < 2:
        return
    path = np.column_stack([xy[:, 0], xy[:, 1], np.full(len(xy), EXEC_Z)])
    if plan_times is None or len(plan_times) < 2:
        strips, colors = [path], [[0, 220, 255]]
    else:
        t = np.concatenate(base_times)
        # the segment that ends at waypoint k carries waypoint k's primitive (the
        # image-space path is coloured the same way)
        k = np.clip(np.searchsorted(plan_times, t, side="left"), 1,
                    len(plan_times) - 1)
        prim = plan_primitive[k]
        cuts = np.flatnonzero(np.diff(prim)) + 1
        starts = np.concatenate([[0], cuts])
        ends = np.concatenate([cuts, [len(path)]])
        # each stretch repeats the previous one's last point so the line has no gaps
        strips = [path[max(a - 1, 0):b] for a, b in zip(starts, ends, strict=True)]
        colors = [primitive_color(prim[a]) for a in starts]
    rec.log(
        "exec/base_path",
        rr.LineStrips3D(strips, colors=colors, radii=[0.008]),
        static=True,
    )
