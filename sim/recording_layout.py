"""The layout of a run recording: its entity paths and timelines, and the names, heights
and colours that every part of the recorder shares.

One place so that the recorder (sim/recorder.py), the plan's drawing (sim/plan_recording.py)
and the robot's drawing (sim/body_recording.py) colour a primitive and name an entity alike.

Entity paths (relative to the recording root; timelines in brackets):

- ``world/<name>``: Boxes3D, static. Floor, obstacles, table, the object's initial pose.
- ``robot/<body>``: Transform3D [sim_time] plus a static TransformAxes3D. World pose of a
  body; any key of ``frame(poses=...)`` becomes an entity of that name.
- ``object``: Transform3D [sim_time]; the manipulated object's world pose (``attach_box``
  adds a static Boxes3D that moves with it).
- ``plan/base_path``: LineStrips3D, static. Planned (x, y) at height ``PLAN_Z``.
- ``exec/base_path``: LineStrips3D, static, logged at close. Executed (x, y) of
  ``base_entity`` at height ``EXEC_Z``, one strip per stretch of time the plan spends in one
  primitive, in that primitive's colour (given ``planner_tree(path_times=...)``).
- ``image_space/tree/<primitive>``: LineStrips3D (edges parent -> child in (x, y, tau),
  grouped and coloured by the child's primitive) plus Points3D (the nodes), static.
- ``image_space/path``: LineStrips3D (one segment per waypoint pair, coloured by the
  segment's primitive) plus Points3D (the waypoints), static.
- ``model/<body>``: Transform3D [sim_time] (``bodies(data)``), the world pose of a body of the
  compiled MuJoCo model; ``model/<body>/<geom>``: its geoms, static, in the body frame (Mesh3D,
  Boxes3D, Ellipsoids3D, Capsules3D, Cylinders3D with MuJoCo's colours), from ``model()``.
- ``markers/<name>``: Transform3D [sim_time] plus a static Points3D (``markers()``): moving
  points such as the G1's CoM, ZMP and DCM. ``outlines/<name>``: LineStrips3D [sim_time]
  (``outline()``), a polygon that changes over time (the support polygon), logged when it
  moves. ``footsteps/<kind>``: static LineStrips3D (``static_strips()``).
- ``video``: AssetVideo, static, and VideoFrameReference [sim_time], when the recorder was
  given a video path: the MuJoCo offscreen render of the run, the same frames as the .mp4.
- ``signals/<name>``: Scalars [sim_time]; one per key of ``frame(scalars=...)``.
- ``planner/cost``: Scalars [planner_time (wall seconds), planner_iteration]; best cost.
  ``planner/cost_curve``: a static BarChart over planner time of the best cost less the
  final plan's (what the anytime search still gained after each time), so it is shown
  whatever timeline the viewer has selected (a view cannot pick its own timeline in 0.41).
- ``events``, ``replans``, ``world/event_box_<i>``, ``replan/<k>/...``: logged once each
  with `log_at` by sim/event_recording.py (what happened, at its sim time).
- ``result``: TextLog [sim_time = last frame time]; level INFO on success, ERROR on
  failure; first line ``OK`` or ``FAILED: <reason>``, then the result dict as JSON.
  ``result_summary``: the same as a static markdown TextDocument, one line per key.
"""

from __future__ import annotations

from typing import Any

import numpy as np

APPLICATION_ID = "locoman"
SIM_TIME = "sim_time"
PLANNER_TIME = "planner_time"
PLANNER_ITERATION = "planner_iteration"
PLAN_Z = 0.01  # planned base path is drawn just above the floor so it is not z-fighting it
EXEC_Z = 0.02  # executed base path just above the planned one, so both stay visible

# One colour per primitive index (cycled), distinct on dark and light backgrounds.
PALETTE = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ],
    dtype=np.uint8,
)


def primitive_color(index: int) -> np.ndarray:
    """The RGB colour used for primitive `index` everywhere in a recording."""
    return PALETTE[int(index) % len(PALETTE)]


def entity_name(name: str) -> str:
    """A primitive or box name as one entity-path part (no '/', no spaces)."""
    cleaned = "".join(c if c.isalnum() or c in "_-." else "_" for c in str(name))
    return cleaned or "_"


def rgb_u8(rgb: Any) -> np.ndarray:
    """Colours as given: 0-255 integers, or floats in [0, 1]."""
    arr = np.asarray(rgb)
    if np.issubdtype(arr.dtype, np.floating) and arr.size and float(arr.max()) <= 1.0:
        arr = np.round(arr * 255.0)
    return np.clip(arr, 0, 255).astype(np.uint8)


def primitive_name(names: list[str], index: int) -> str:
    """The name of primitive `index`, or `primitive_<index>` when `names` has none for it."""
    if 0 <= index < len(names):
        return names[index]
    return f"primitive_{index}"
