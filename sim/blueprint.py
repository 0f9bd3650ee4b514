"""The layout a recording opens with, built from what the run actually logged.

Why: one plot of every signal mixes radians, metres, integer phase codes and collision
counts on one axis and reads as noise. Signals are grouped by subsystem and unit, one plot
each, and a group that a robot does not log gets no empty plot. The grouping is by signal
name (the runners' `frame(scalars=...)` keys), so a new signal lands in "other signals"
until it is given a group here.
"""

from __future__ import annotations

from collections.abc import Sequence
from fnmatch import fnmatchcase

import numpy as np
import rerun.blueprint as rrb

# (plot title, signal-name patterns); a signal goes to the first group it matches.
SIGNAL_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base tracking errors (m, rad)", ("base/*_error",)),
    ("base speeds (m/s, rad/s)", ("base/v_*", "base/omega_*", "walk/plan_v")),
    ("wheel speeds (rad/s)", ("wheel/*",)),
    ("arm joints (rad)", ("arm/*_target", "arm/*_measured")),
    ("tau planned / achieved", ("tau/*",)),
    ("grasp (m)", ("arm/grip_error", "gripper/*", "arm/hand_error", "arm/hand_object_distance",
                   "grasp/stretch")),
    ("hand vs object speed (m/s)", ("arm/hand_object_speed", "arm/closing_speed")),
    ("G1 CoM / ZMP / DCM x (m)", ("walk/com_x", "walk/com_planned_x", "walk/zmp_planned_x",
                                  "walk/dcm_x")),
    ("G1 CoM / ZMP / DCM y (m)", ("walk/com_y", "walk/com_planned_y", "walk/zmp_planned_y",
                                  "walk/dcm_y")),
    ("G1 tracking errors (m)", ("walk/*_error", "walk/dcm_shift")),
    ("G1 base vs plan (m)", ("walk/plan_x", "walk/base_x", "walk/plan_y", "walk/base_y")),
    ("G1 heading, tilt (rad), pelvis (m)", ("walk/plan_theta", "walk/base_theta",
                                            "walk/trunk_tilt", "walk/pelvis_height")),
    ("phases (codes)", ("walk/support", "arm/phase", "grasp/welded")),
    ("collisions (count)", ("collisions",)),
    ("replanning (braking flag, replans)", ("replan/*",)),
)
OTHER = "other signals"
WORLD_EXCLUDES = ("- /image_space/**", "- /signals/**", "- /planner/**", "- /video/**",
                  "- /result_summary/**")


def signal_groups(signals: list[str]) -> list[tuple[str, list[str]]]:
    """The plots to show, each with its signal names, in `SIGNAL_GROUPS` order (then the
    ungrouped signals); groups with no signal are left out."""
    members: dict[str, list[str]] = {}
    for name in signals:
        title = next((t for t, patterns in SIGNAL_GROUPS
                      if any(fnmatchcase(name, p) for p in patterns)), OTHER)
        members.setdefault(title, []).append(name)
    order = [t for t, _ in SIGNAL_GROUPS] + [OTHER]
    return [(t, members[t]) for t in order if t in members]


def recording_blueprint(signals: list[str], *, video: bool = False,
                        track: str | None = None, start: Sequence[float] | None = None,
                        scene: tuple[Sequence[float], Sequence[float]] | None = None,
                        show_axes: bool = True) -> rrb.Blueprint:
    """World (3-D, with the robot) and the result on the left; the grouped signal plots in
    the middle; the planner's image space, its cost curve and the video on the right.

    `scene` (centre, full size of the floor) places the world view's eye over the whole
    scene; `track` (an entity, the robot's root body) adds a close-up that follows it from
    its `start` position; `show_axes=False` hides the body frames' axis triads (when the
    robot's own geometry is drawn they only clutter it).
    """
    excludes = [*WORLD_EXCLUDES, *([] if show_axes else ["- /robot/**"])]
    world = rrb.Spatial3DView(name="world", origin="/", contents=["+ /**", *excludes],
                              eye_controls=_overview_eye(scene))
    bottom = [rrb.TextDocumentView(name="result", origin="/result_summary")]
    if track is not None:
        p = np.zeros(3) if start is None else np.asarray(start, dtype=np.float64)
        close_up = rrb.Spatial3DView(
            name="robot (follows it)", origin="/", contents=["+ /**", *excludes],
            eye_controls=rrb.EyeControls3D(position=p + (-1.3, -1.3, 1.6),
                                           look_target=p + (0.0, 0.0, 0.3),
                                           eye_up=(0.0, 0.0, 1.0), tracking_entity=track))
        bottom.insert(0, close_up)
    plots = [rrb.TimeSeriesView(name=title, origin="/signals",
                                contents=[f"/signals/{n}" for n in names])
             for title, names in signal_groups(signals)]
    if not plots:
        plots = [rrb.TimeSeriesView(name="signals", origin="/signals")]
    right = [rrb.Spatial3DView(name="image space (x, y, tau)", origin="/image_space"),
             rrb.BarChartView(name="plan cost above the final (s) / planning s",
                              origin="/planner/cost_curve")]
    shares = [3, 2]
    if video:
        right.append(rrb.Spatial2DView(name="video (tracking camera)", origin="/video"))
        shares = [3, 2, 3]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(world, rrb.Horizontal(*bottom), row_shares=[3, 2]),
            rrb.Grid(*plots, grid_columns=2 if len(plots) > 4 else 1),
            rrb.Vertical(*right, row_shares=shares),
            column_shares=[5, 5, 3],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="sim_time"),
    )


def _overview_eye(scene: tuple[Sequence[float], Sequence[float]] | None
                  ) -> rrb.EyeControls3D | None:
    """An eye high above the scene's start side, looking down at its centre (steep enough to
    see over walls into corridors)."""
    if scene is None:
        return None
    centre, size = (np.asarray(v, dtype=np.float64) for v in scene)
    reach = float(max(size[0], size[1], 1.0))
    return rrb.EyeControls3D(position=centre + (-0.3 * reach, -0.6 * reach, 0.85 * reach),
                             look_target=centre, eye_up=(0.0, 0.0, 1.0))


__all__ = ["SIGNAL_GROUPS", "recording_blueprint", "signal_groups"]
