"""One Rerun `.rrd` file per run, written headless, cheap enough to call at 50 Hz.

Why this shape: one Rerun logging call costs about 100 us, more than a MuJoCo step, so
`frame()` only copies numbers into preallocated numpy blocks and the blocks go out as
columns (`rr.send_columns`) every `flush_every` frames and at `close()`. The file is written
in place (no temporary file): Rerun's file sink appends complete messages, so a run killed
between flushes still leaves a file that `RrdReader` reads up to the last flush (without the
footer that `close()` adds). `close()` is idempotent and never raises, so the runner can call
it in a `finally`.

Known limit (rerun-sdk 0.41, upstream issue rerun-io/rerun#2116): Python recording streams
are never dropped, only disconnected, so each recorder leaves 4 sleeping threads (2 for the
data stream, 2 for the blueprint's) and about 1 MB behind until the process exits. Many runs
in one process (a batch) should recycle their worker processes.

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
  ``planner/cost_curve``: the same as a static BarChart over planner time, so it is shown
  whatever timeline the viewer has selected (a view cannot pick its own timeline in 0.41).
- ``events``, ``replans``, ``world/event_box_<i>``, ``replan/<k>/...``: logged once each
  with `log_at` by sim/event_recording.py (what happened, at its sim time).
- ``result``: TextLog [sim_time = last frame time]; level INFO on success, ERROR on
  failure; first line ``OK`` or ``FAILED: <reason>``, then the result dict as JSON.
  ``result_summary``: the same as a static markdown TextDocument, one line per key.

The blueprint (sim/blueprint.py) is sent at close, when the signals are known; a run killed
before close leaves a file that the viewer lays out by its own heuristics.

Poses are given as MuJoCo gives them, in the world frame: position (3,) and quaternion
**wxyz** (4,); they are stored as Rerun wants them (xyzw). Because Rerun composes transforms
down the entity tree, posed entities must be siblings (``robot/base``, ``robot/hand``), never
nested (``robot/base/hand``); `frame()` refuses nested names. The root carries
``ViewCoordinates.RIGHT_HAND_Z_UP`` (static) like MuJoCo.
"""

from __future__ import annotations

import json
import uuid
import warnings
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from sim.blueprint import recording_blueprint

if TYPE_CHECKING:
    from sim.model_geometry import ModelGeometry

APPLICATION_ID = "locoman"
SIM_TIME = "sim_time"
PLANNER_TIME = "planner_time"
PLANNER_ITERATION = "planner_iteration"
PLAN_Z = 0.01  # planned base path is drawn just above the floor so it is not z-fighting it
EXEC_Z = 0.02  # executed base path just above the planned one, so both stay visible
OUTLINE_POINTS = 16  # outline() polygons are padded to this many points (a closed 15-gon)
OUTLINE_TOLERANCE = 1e-3  # m; an outline that moved less is not logged again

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


def _entity_name(name: str) -> str:
    """A primitive or box name as one entity-path part (no '/', no spaces)."""
    cleaned = "".join(c if c.isalnum() or c in "_-." else "_" for c in str(name))
    return cleaned or "_"


def default_blueprint() -> rrb.Blueprint:
    """The layout of a recording that logged no signal (see sim/blueprint.py)."""
    return recording_blueprint([])


class RunRecorder:
    """Writes one run (world, plan, executed poses and signals, result) to one `.rrd` file.

    `flush_every` frames are buffered before they are sent as columns; `base_entity` names
    the pose whose (x, y) becomes `exec/base_path` at close. A `blueprint` given here is
    sent at once and replaces the one built at close. With `video` (an .mp4 path), `model()`
    opens a MuJoCo offscreen renderer (sim/video.py), `bodies()` feeds it, and `close()`
    finishes the file and logs it as the `video` entity.
    """

    def __init__(
        self,
        path: str | Path,
        run_name: str,
        *,
        base_entity: str = "robot/base",
        flush_every: int = 1000,
        axis_length: float = 0.1,
        tau_scale: float = 1.0,
        blueprint: rrb.Blueprint | None = None,
        video: str | Path | None = None,
    ) -> None:
        if flush_every < 1:
            raise ValueError(f"flush_every must be >= 1, got {flush_every}")
        self.path = Path(path)
        self.run_name = run_name
        self.base_entity = base_entity.strip("/")
        self.flush_every = int(flush_every)
        self.axis_length = float(axis_length)
        self.tau_scale = float(tau_scale)
        self.closed = False
        self.frames = 0  # frames received, flushed or not
        self.last_time = 0.0

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._rec = rr.RecordingStream(
            APPLICATION_ID,
            recording_id=f"{run_name}-{uuid.uuid4().hex[:8]}",
            make_default=False,
            make_thread_default=False,
        )
        self._rec.set_sinks(rr.FileSink(str(self.path)))
        self._rec.send_recording_name(run_name)
        # MuJoCo is z-up; so is the image space view (tau drawn upwards).
        self._rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._blueprint_sent = blueprint is not None
        if blueprint is not None:
            self._rec.send_blueprint(blueprint)
        self.video_path = None if video is None else Path(video)
        self._video = None  # a sim.video.VideoWriter once model() has run
        self._video_logged = False

        cap = self.flush_every
        self._t = np.empty(cap, dtype=np.float64)
        self._n = 0  # frames in the current block
        self._pose_slot: dict[str, int] = {}
        self._pose_order: tuple[str, ...] = ()  # slot names in slot order, for the fast path
        self._pos = np.zeros((cap, 0, 3), dtype=np.float64)
        self._quat_wxyz = np.zeros((cap, 0, 4), dtype=np.float64)
        self._pose_seen = np.zeros((cap, 0), dtype=bool)
        self._scalar_slot: dict[str, int] = {}
        self._scalar_order: tuple[str, ...] = ()
        self._scalars = np.zeros((cap, 0), dtype=np.float64)
        self._scalar_seen = np.zeros((cap, 0), dtype=bool)
        self._axes_logged: set[str] = set()
        self._base_path: list[np.ndarray] = []  # (k, 2) blocks of flushed base positions
        self._base_times: list[np.ndarray] = []
        self._plan_times: np.ndarray | None = None  # plan waypoint times from the start, s
        self._plan_primitive: np.ndarray | None = None
        # bodies(): world poses of the model's bodies, in blocks like frame()'s
        self._body_names: tuple[str, ...] = ()
        self._body_rows: slice | np.ndarray = slice(0, 0)
        self._body_t = np.empty(cap, dtype=np.float64)
        self._body_pos = np.zeros((cap, 0, 3), dtype=np.float64)
        self._body_quat = np.zeros((cap, 0, 4), dtype=np.float64)
        self._body_n = 0
        self._track_entity: str | None = None  # model/<root body>, followed by a close-up
        self._track_start: np.ndarray | None = None
        self._track_index = 0
        self._scene: tuple[np.ndarray, np.ndarray] | None = None  # floor centre and size
        # markers(): one block for all marker names; outline(): a block per polygon entity
        self._marker_names: tuple[str, ...] = ()
        self._marker_t = np.empty(cap, dtype=np.float64)
        self._marker_xyz = np.zeros((cap, 0, 3), dtype=np.float32)
        self._marker_n = 0
        self._outlines: dict[str, list] = {}  # entity -> [name, times, strips, count, last]

    # --- context manager -------------------------------------------------------------

    def __enter__(self) -> RunRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close; an exception escaping the block is recorded as the failure."""
        if not self.closed:
            failure = None if exc is None else f"exception: {exc_type.__name__}: {exc}"
            self.close(failure=failure)

    # --- static content --------------------------------------------------------------

    def world(
        self,
        boxes: list[tuple[str, Any, Any, Any]],
    ) -> None:
        """Static boxes `(name, center_xyz, full_size_xyz, rgb)` under `world/<name>`."""
        self._check_open()
        for name, center, size, rgb in boxes:
            if name == "floor" or self._scene is None:
                self._scene = (np.asarray(center, dtype=np.float64),
                               np.asarray(size, dtype=np.float64))
            self._rec.log(
                f"world/{_entity_name(name)}",
                rr.Boxes3D(
                    centers=[np.asarray(center, dtype=np.float64)],
                    sizes=[np.asarray(size, dtype=np.float64)],
                    colors=[_rgb(rgb)],
                    fill_mode="solid",
                ),
                static=True,
            )

    def attach_box(self, entity: str, full_size: Any, rgb: Any) -> None:
        """A static box drawn in the local frame of a posed entity (e.g. `object`), so it moves
        with that entity's `frame()` poses."""
        self._check_open()
        self._rec.log(
            entity.strip("/"),
            rr.Boxes3D(
                half_sizes=[0.5 * np.asarray(full_size, dtype=np.float64)],
                colors=[_rgb(rgb)],
                fill_mode="solid",
            ),
            static=True,
        )

    def planner_tree(
        self,
        states: np.ndarray,
        parents: np.ndarray,
        primitive: np.ndarray,
        primitive_names: list[str],
        path_states: np.ndarray,
        path_primitive: np.ndarray,
        path_times: np.ndarray | None = None,
    ) -> None:
        """The search tree and the chosen path in the image space (x, y, tau), one colour per
        primitive as in the P-Search* figures, and the planned base path on the floor.

        `states` is (N, 5) with columns x y theta v tau; `parents[i]` is the parent node of
        node i (-1 for the root); `primitive[i]` the primitive that reached node i.
        `path_times` (seconds from the plan's start, one per path state) colours the
        executed base path by the primitive the plan runs at each moment.
        """
        self._check_open()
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
            self._plan_times, self._plan_primitive = path_times, path_primitive

        xyt = self._image_xyz(states)
        for p in np.unique(primitive):
            name = _entity_name(_primitive_name(primitive_names, p))
            nodes = primitive == p
            children = np.flatnonzero(nodes & (parents >= 0))
            color = primitive_color(p)
            entity = f"image_space/tree/{name}"
            if len(children):
                strips = np.stack([xyt[parents[children]], xyt[children]], axis=1)
                self._rec.log(
                    entity,
                    rr.LineStrips3D(strips, colors=[color], radii=[0.003]),
                    static=True,
                )
            self._rec.log(
                entity, rr.Points3D(xyt[nodes], colors=[color], radii=[0.006]), static=True
            )

        if len(path_states):
            pxyt = self._image_xyz(path_states)
            # One two-point strip per path segment, coloured by the segment's end primitive.
            if len(path_states) >= 2:
                strips = np.stack([pxyt[:-1], pxyt[1:]], axis=1)
                colors = np.array([primitive_color(p) for p in path_primitive[1:]])
                self._rec.log(
                    "image_space/path",
                    rr.LineStrips3D(strips, colors=colors, radii=[0.012]),
                    static=True,
                )
            self._rec.log(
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
            self._rec.log(
                "plan/base_path",
                rr.LineStrips3D([floor], colors=[[255, 200, 0]], radii=[0.01]),
                static=True,
            )

    def cost_history(self, rows: list[tuple[float, int, float]]) -> None:
        """The planner's best cost over wall time and iterations (`planner/cost`); rows with
        no solution yet (non-finite cost) are left out."""
        self._check_open()
        if not rows:
            return
        arr = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
        keep = np.isfinite(arr[:, 2])
        arr = arr[keep]
        if not len(arr):
            return
        self._rec.send_columns(
            "planner/cost",
            indexes=[
                rr.TimeColumn(PLANNER_TIME, duration=arr[:, 0]),
                rr.TimeColumn(PLANNER_ITERATION, sequence=arr[:, 1].astype(np.int64)),
            ],
            columns=rr.Scalars.columns(scalars=arr[:, 2]),
        )
        # The best cost is a step function of time: bars between consecutive improvements.
        widths = np.diff(np.append(arr[:, 0], arr[-1, 0] * 1.05 + 1e-3))
        self._rec.log(
            "planner/cost_curve",
            rr.BarChart(arr[:, 2], abscissa=arr[:, 0], widths=widths, color=[31, 119, 180]),
            static=True,
        )

    # --- the robot's geometry ----------------------------------------------------------

    def model(self, model: Any, root: str | None = None) -> None:
        """Log the geometry of the compiled MuJoCo `model` once (the kinematic tree holding
        body `root`, or every body), so that `bodies(data)` moves the real robot; open the
        video renderer when the recorder was given a video path."""
        from sim.model_geometry import model_geometry  # mujoco stays out of this module

        geometry = model_geometry(model, root)
        self.log_geometry(geometry)
        if root is not None:
            named = [b.name for b in geometry.bodies]
            if root in named:
                self._track_entity = f"model/{_entity_name(root)}"
                self._track_index = named.index(root)
        if self.video_path is not None and self._video is None:
            from sim.video import VideoWriter

            self._video = VideoWriter(model, self.video_path, track_body=root)

    def log_geometry(self, geometry: ModelGeometry) -> None:
        """Static shapes under `model/<body>/<geom>` (body frame, MuJoCo's colours) and the
        buffers for the bodies' poses; may be called once."""
        self._check_open()
        if self._body_names:
            raise RuntimeError(f"RunRecorder({self.path}): the model geometry is logged once")
        names = []
        for body in geometry.bodies:
            entity = f"model/{_entity_name(body.name)}"
            names.append(entity)
            used: set[str] = set()
            for geom in body.geoms:
                part = _entity_name(geom.name)
                while part in used:
                    part += "_"
                used.add(part)
                self._rec.log(f"{entity}/{part}", _shape(geom), static=True)
        cap = self.flush_every
        self._body_names = tuple(names)
        ids = geometry.body_ids
        # a run of consecutive body ids (a robot's tree usually is one) is read as a slice
        contiguous = len(ids) > 0 and np.array_equal(ids, np.arange(ids[0], ids[0] + len(ids)))
        self._body_rows = slice(int(ids[0]), int(ids[0]) + len(ids)) if contiguous else ids
        # float32 is what Rerun stores; converting once per block is what makes it cheap
        self._body_pos = np.zeros((cap, len(names), 3), dtype=np.float32)
        self._body_quat = np.zeros((cap, len(names), 4), dtype=np.float32)

    def bodies(self, data: Any) -> None:
        """Buffer the world pose of every body logged by `model()` at `data.time` (any
        object with `time`, `xpos` and `xquat` like mujoco.MjData), and render a video
        frame when one is due."""
        if self.closed:
            raise RuntimeError(f"RunRecorder({self.path}): bodies() after close()")
        i = self._body_n
        rows = self._body_rows
        self._body_t[i] = data.time
        self._body_pos[i] = data.xpos[rows]
        self._body_quat[i] = data.xquat[rows]
        self._body_n = i + 1
        if self._track_start is None and self._track_entity is not None:
            self._track_start = self._body_pos[i, self._track_index].astype(np.float64)
        if self._video is not None:
            self._video.capture(data)
        if self._body_n == self.flush_every:
            self._send_bodies()

    # --- moving markers and outlines -----------------------------------------------------

    def attach_point(self, entity: str, rgb: Any, radius: float, label: str | None = None
                     ) -> None:
        """A static point drawn at the origin of marker `entity` (see `markers()`)."""
        self._check_open()
        self._rec.log(
            f"markers/{entity.strip('/')}",
            rr.Points3D([[0.0, 0.0, 0.0]], colors=[_rgb(rgb)], radii=[radius],
                        labels=None if label is None else [label], show_labels=False),
            static=True,
        )

    def markers(self, t: float, points: dict[str, Any]) -> None:
        """Buffer moving points: `points[entity] = xyz` becomes the translation of
        `markers/<entity>` at time t. Give the same names in the same order every frame
        (the buffer is laid out for them at the first call)."""
        if self.closed:
            raise RuntimeError(f"RunRecorder({self.path}): markers() after close()")
        if tuple(points) != self._marker_names:
            if self._marker_n:
                self._send_markers()
            self._marker_names = tuple(points)
            self._marker_xyz = np.zeros((self.flush_every, len(points), 3), dtype=np.float32)
        i = self._marker_n
        self._marker_t[i] = t
        self._marker_xyz[i] = list(points.values())
        self._marker_n = i + 1
        if self._marker_n == self.flush_every:
            self._send_markers()

    def outline(self, t: float, entity: str, points: Any, rgb: Any = (255, 255, 255)) -> None:
        """Buffer a closed polygon of at most `OUTLINE_POINTS - 1` corners, (k, 3), drawn at
        `outlines/<entity>` from time t on. A polygon within `OUTLINE_TOLERANCE` of the last
        one logged is not logged again (the viewer shows the latest one at any time): a
        support polygon changes only when a foot lands or lifts."""
        if self.closed:
            raise RuntimeError(f"RunRecorder({self.path}): outline() after close()")
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
        k = len(pts)
        if not 0 < k < OUTLINE_POINTS:
            raise ValueError(f"outline: {k} corners; 1 to {OUTLINE_POINTS - 1} are drawn")
        buf = self._outlines.get(entity)
        if buf is None:
            name = entity.strip("/")
            self._rec.log(f"outlines/{name}",
                          rr.LineStrips3D.from_fields(colors=[_rgb(rgb)], radii=[0.004]),
                          static=True)
            buf = self._outlines[entity] = [name, np.empty(self.flush_every),
                                            np.zeros((self.flush_every, OUTLINE_POINTS, 3),
                                                     dtype=np.float32), 0, None]
        last = buf[4]
        if last is not None and len(last) == k and np.abs(last - pts).max() < OUTLINE_TOLERANCE:
            return
        i = buf[3]
        buf[1][i] = t
        strips = buf[2]
        strips[i, :k] = pts
        strips[i, k:] = pts[0]  # closed, padded with the first corner (not drawn)
        buf[3], buf[4] = i + 1, pts
        if buf[3] == self.flush_every:
            self._send_outline(buf)

    def static_strips(self, entity: str, strips: list[Any], rgb: Any, radius: float = 0.004
                      ) -> None:
        """Static line strips (footprints, outlines) at `entity`."""
        self._check_open()
        self._rec.log(entity.strip("/"),
                      rr.LineStrips3D([np.asarray(s, dtype=np.float64) for s in strips],
                                      colors=[_rgb(rgb)], radii=[radius]),
                      static=True)

    # --- per tick --------------------------------------------------------------------

    def frame(
        self,
        t: float,
        poses: dict[str, tuple[np.ndarray, np.ndarray]],
        scalars: dict[str, float],
    ) -> None:
        """Buffer one simulation frame: `poses[entity] = (pos(3), quat_wxyz(4))`, `scalars`.

        Values are copied, so MuJoCo's views (`data.xpos[i]`) may be passed directly.
        """
        if self.closed:
            raise RuntimeError(f"RunRecorder({self.path}): frame() after close()")
        i = self._n
        self._t[i] = t
        if tuple(poses) == self._pose_order:  # the usual case: same keys as the slots
            if poses:
                values = list(poses.values())
                self._pos[i] = [v[0] for v in values]
                self._quat_wxyz[i] = [v[1] for v in values]
                self._pose_seen[i] = True
        else:
            slots = self._pose_slot
            for name, (p, q) in poses.items():
                j = slots.get(name)
                if j is None:
                    j = self._new_pose_slot(name)
                self._pos[i, j] = p
                self._quat_wxyz[i, j] = q
                self._pose_seen[i, j] = True
        if tuple(scalars) == self._scalar_order:
            if scalars:
                self._scalars[i] = list(scalars.values())
                self._scalar_seen[i] = True
        else:
            sslots = self._scalar_slot
            for name, v in scalars.items():
                j = sslots.get(name)
                if j is None:
                    j = self._new_scalar_slot(name)
                self._scalars[i, j] = v
                self._scalar_seen[i, j] = True
        self._n = i + 1
        self.frames += 1
        self.last_time = t
        if self._n == self.flush_every:
            self.flush()

    def flush(self) -> None:
        """Send the buffered frames as columns and push them to the file."""
        self._send_block()
        self._send_bodies()
        self._send_markers()
        self._rec.flush()

    def log_at(self, t: float, entity: str, archetype: Any) -> None:
        """One Rerun archetype at sim time `t`: for what happens once (a disturbance, a
        replan), which the per-frame columns do not carry."""
        self._check_open()
        self._rec.set_time(SIM_TIME, duration=float(t))
        self._rec.log(entity.strip("/"), archetype)

    # --- end ---------------------------------------------------------------------------

    def close(self, result: dict | None = None, failure: str | None = None) -> None:
        """Flush, log the executed base path and the result, and finish the file.

        Never raises (it runs in the runner's `finally`); calling it twice does nothing.
        """
        if self.closed:
            return
        self.closed = True
        problems: list[str] = []
        try:
            self._send_block()
            self._send_bodies()
            self._send_markers()
            self._log_exec_path()
        except Exception as exc:  # noqa: BLE001 - the result entry must still be written
            problems.append(f"recorder error while flushing: {type(exc).__name__}: {exc}")
        try:
            self._finish_video()
        except Exception as exc:  # noqa: BLE001
            problems.append(f"recorder error while writing the video: {type(exc).__name__}: "
                            f"{exc}")
        try:
            if not self._blueprint_sent:
                self._rec.send_blueprint(recording_blueprint(
                    list(self._scalar_slot), video=self._video_logged, scene=self._scene,
                    track=self._track_entity, start=self._track_start,
                    show_axes=not self._body_names))
        except Exception as exc:  # noqa: BLE001
            problems.append(f"recorder error while sending the blueprint: {exc}")
        try:
            text, failed = result_text(result, failure)
            if problems:
                text = "\n".join([text, *problems])
            self._rec.set_time(SIM_TIME, duration=self.last_time)
            level = rr.TextLogLevel.ERROR if failed else rr.TextLogLevel.INFO
            self._rec.log("result", rr.TextLog(text, level=level))
            self._rec.log("result_summary",
                          rr.TextDocument(result_markdown(result, failure, problems),
                                          media_type=rr.MediaType.MARKDOWN),
                          static=True)
        except Exception as exc:  # noqa: BLE001
            problems.append(f"recorder error while logging the result: {exc}")
        finally:
            try:
                self._rec.flush()
            except Exception as exc:  # noqa: BLE001
                problems.append(f"recorder error while flushing the file: {exc}")
            self._rec.disconnect()
        for problem in problems:
            warnings.warn(f"RunRecorder({self.path}): {problem}", RuntimeWarning, stacklevel=2)

    def _log_exec_path(self) -> None:
        if not self._base_path:
            return
        xy = np.concatenate(self._base_path)
        if len(xy) < 2:
            return
        path = np.column_stack([xy[:, 0], xy[:, 1], np.full(len(xy), EXEC_Z)])
        if self._plan_times is None or len(self._plan_times) < 2:
            strips, colors = [path], [[0, 220, 255]]
        else:
            t = np.concatenate(self._base_times)
            # the segment that ends at waypoint k carries waypoint k's primitive (the
            # image-space path is coloured the same way)
            k = np.clip(np.searchsorted(self._plan_times, t, side="left"), 1,
                        len(self._plan_times) - 1)
            prim = self._plan_primitive[k]
            cuts = np.flatnonzero(np.diff(prim)) + 1
            starts = np.concatenate([[0], cuts])
            ends = np.concatenate([cuts, [len(path)]])
            # each stretch repeats the previous one's last point so the line has no gaps
            strips = [path[max(a - 1, 0):b] for a, b in zip(starts, ends, strict=True)]
            colors = [primitive_color(prim[a]) for a in starts]
        self._rec.log(
            "exec/base_path",
            rr.LineStrips3D(strips, colors=colors, radii=[0.008]),
            static=True,
        )

    def _finish_video(self) -> None:
        if self._video is None:
            return
        video, self._video = self._video, None
        times = video.close()
        if not len(times):
            return
        asset = rr.AssetVideo(path=video.path)
        self._rec.log("video", asset, static=True)
        asset_ts = asset.read_frame_timestamps_nanos()
        n = min(len(asset_ts), len(times))
        self._rec.send_columns(
            "video",
            indexes=[rr.TimeColumn(SIM_TIME, duration=np.asarray(times[:n]))],
            columns=rr.VideoFrameReference.columns_nanos(asset_ts[:n]),
        )
        self._video_logged = True

    # --- internals ---------------------------------------------------------------------

    def _check_open(self) -> None:
        if self.closed:
            raise RuntimeError(f"RunRecorder({self.path}) is closed")

    def _image_xyz(self, states: np.ndarray) -> np.ndarray:
        return np.column_stack([states[:, 0], states[:, 1], self.tau_scale * states[:, 4]])

    def _new_pose_slot(self, name: str) -> int:
        # Poses are world poses; Rerun composes transforms down the entity tree, so one
        # posed entity inside another would be placed twice.
        entity = name.strip("/")
        for other in self._pose_slot:
            o = other.strip("/")
            if entity.startswith(o + "/") or o.startswith(entity + "/"):
                raise ValueError(
                    f"pose entities {other!r} and {name!r} are nested; poses are world poses, "
                    "so give bodies sibling paths (robot/<body>)"
                )
        j = len(self._pose_slot)
        self._pose_slot[name] = j
        self._pose_order = tuple(self._pose_slot)
        cap = self.flush_every
        self._pos = np.concatenate([self._pos, np.zeros((cap, 1, 3))], axis=1)
        self._quat_wxyz = np.concatenate([self._quat_wxyz, np.zeros((cap, 1, 4))], axis=1)
        self._pose_seen = np.concatenate([self._pose_seen, np.zeros((cap, 1), bool)], axis=1)
        return j

    def _new_scalar_slot(self, name: str) -> int:
        j = len(self._scalar_slot)
        self._scalar_slot[name] = j
        self._scalar_order = tuple(self._scalar_slot)
        cap = self.flush_every
        self._scalars = np.concatenate([self._scalars, np.zeros((cap, 1))], axis=1)
        self._scalar_seen = np.concatenate([self._scalar_seen, np.zeros((cap, 1), bool)], axis=1)
        return j

    def _send_block(self) -> None:
        """Send frames [0, n) of the current block, one `send_columns` per entity."""
        n = self._n
        if n == 0:
            return
        t = self._t[:n]
        for name, j in self._pose_slot.items():
            seen = self._pose_seen[:n, j]
            if not seen.any():
                continue
            pos = self._pos[:n, j][seen]
            q = self._quat_wxyz[:n, j][seen]
            entity = name.strip("/")
            if entity not in self._axes_logged:
                self._rec.log(entity, rr.TransformAxes3D(self.axis_length), static=True)
                self._axes_logged.add(entity)
            self._rec.send_columns(
                entity,
                indexes=[rr.TimeColumn(SIM_TIME, duration=t[seen])],
                columns=rr.Transform3D.columns(
                    translation=pos,
                    quaternion=q[:, [1, 2, 3, 0]],  # wxyz -> xyzw
                ),
            )
            if entity == self.base_entity:
                self._base_path.append(pos[:, :2].copy())
                self._base_times.append(t[seen].copy())
        for name, j in self._scalar_slot.items():
            seen = self._scalar_seen[:n, j]
            if not seen.any():
                continue
            self._rec.send_columns(
                f"signals/{name.strip('/')}",
                indexes=[rr.TimeColumn(SIM_TIME, duration=t[seen])],
                columns=rr.Scalars.columns(scalars=self._scalars[:n, j][seen]),
            )
        self._pose_seen[:n] = False
        self._scalar_seen[:n] = False
        self._n = 0

    def _send_bodies(self) -> None:
        n = self._body_n
        if n == 0:
            return
        index = [rr.TimeColumn(SIM_TIME, duration=self._body_t[:n].copy())]
        # one contiguous (frames, 3) block per body, quaternions as Rerun wants them (xyzw)
        pos = np.ascontiguousarray(self._body_pos[:n].transpose(1, 0, 2))
        quat = np.ascontiguousarray(self._body_quat[:n][:, :, [1, 2, 3, 0]].transpose(1, 0, 2))
        for j, entity in enumerate(self._body_names):
            self._rec.send_columns(
                entity,
                indexes=index,
                columns=rr.Transform3D.columns(translation=pos[j], quaternion=quat[j]),
            )
        self._body_n = 0

    def _send_markers(self) -> None:
        n = self._marker_n
        if n:
            index = [rr.TimeColumn(SIM_TIME, duration=self._marker_t[:n].copy())]
            xyz = np.ascontiguousarray(self._marker_xyz[:n].transpose(1, 0, 2))
            for j, name in enumerate(self._marker_names):
                self._rec.send_columns(f"markers/{name.strip('/')}", indexes=index,
                                       columns=rr.Transform3D.columns(translation=xyz[j]))
            self._marker_n = 0
        for buf in self._outlines.values():
            self._send_outline(buf)

    def _send_outline(self, buf: list) -> None:
        name, times, strips, n, _ = buf
        if not n:
            return
        self._rec.send_columns(
            f"outlines/{name}",
            indexes=[rr.TimeColumn(SIM_TIME, duration=times[:n].copy())],
            columns=rr.LineStrips3D.columns(strips=strips[:n].copy()).partition(np.ones(n, int)),
        )
        buf[3] = 0


def result_text(result: dict | None, failure: str | None) -> tuple[str, bool]:
    """The `result` log line and whether it reports a failure.

    A run failed when `failure` is given or the result says so (`success: false` at the top
    level or in `execution`, or a non-null `execution.failure`).
    """
    if failure is None and isinstance(result, dict):
        execution = result.get("execution") if isinstance(result.get("execution"), dict) else {}
        failure = execution.get("failure") or result.get("failure")
        said_no = result.get("success") is False or execution.get("success") is False
        if failure is None and said_no:
            failure = "unsuccessful"
    failed = failure is not None
    head = f"FAILED: {failure}" if failed else "OK"
    if result is None:
        return head, failed
    return f"{head}\n{json.dumps(result, default=_json_default, sort_keys=True)}", failed


def result_markdown(result: dict | None, failure: str | None, problems: list[str] = ()) -> str:
    """The result as short markdown lines a person reads at a glance (the verdict first,
    then one line per key, nested dicts flattened as `a.b`)."""
    head, _ = result_text(result, failure)
    lines = [f"## {head.splitlines()[0]}"]
    lines += [f"- recorder: {p}" for p in problems]
    if isinstance(result, dict):
        first = {k: result[k] for k in ("execution",) if k in result}
        for key, value in _flatten({**first, **result}):
            text = json.dumps(_rounded(value), default=_json_default)
            if len(text) > 90:
                text = text[:87] + "..."
            lines.append(f"- **{key}**: {text}")
    return "\n".join(lines)


def _rounded(value: Any) -> Any:
    """Floats to 4 significant digits (lists too), for reading, not for parsing back."""
    if isinstance(value, float | np.floating):
        return float(f"{float(value):.4g}")
    if isinstance(value, list | tuple | np.ndarray):
        return [_rounded(v) for v in value]
    return value


def _flatten(d: dict, prefix: str = "") -> list[tuple[str, Any]]:
    out = []
    for key in d:
        value = d[key]
        if isinstance(value, dict):
            out += _flatten(value, f"{prefix}{key}.")
        else:
            out.append((f"{prefix}{key}", value))
    return out


def _shape(geom: Any) -> Any:
    """The Rerun archetype of one `sim.model_geometry.GeomShape`, in its body's frame."""
    color = [geom.rgba]
    xyzw = np.asarray(geom.quat_wxyz, dtype=np.float64)[[1, 2, 3, 0]]
    size = np.asarray(geom.size, dtype=np.float64)
    if geom.kind == "mesh":
        return rr.Mesh3D(vertex_positions=geom.vertices, triangle_indices=geom.faces,
                         vertex_normals=geom.normals, albedo_factor=geom.rgba)
    if geom.kind == "box":
        return rr.Boxes3D(half_sizes=[size], centers=[geom.pos], quaternions=[xyzw],
                          colors=color, fill_mode="solid")
    if geom.kind in ("sphere", "ellipsoid"):
        half = np.full(3, size[0]) if geom.kind == "sphere" else size
        return rr.Ellipsoids3D(half_sizes=[half], centers=[geom.pos], quaternions=[xyzw],
                               colors=color, fill_mode="solid")
    if geom.kind == "capsule":
        # Rerun's capsule runs from its origin along +z; MuJoCo's is centred on the geom.
        axis = _quat_rotate(geom.quat_wxyz, np.array([0.0, 0.0, 1.0]))
        start = np.asarray(geom.pos, dtype=np.float64) - size[1] * axis
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[start],
                             quaternions=[xyzw], colors=color, fill_mode="solid")
    if geom.kind == "cylinder":
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[geom.pos],
                              quaternions=[xyzw], colors=color, fill_mode="solid")
    raise ValueError(f"no Rerun shape for geom kind {geom.kind!r}")


def _quat_rotate(quat_wxyz: Any, v: np.ndarray) -> np.ndarray:
    w, x, y, z = (float(c) for c in quat_wxyz)
    u = np.array([x, y, z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    return repr(value)


def _rgb(rgb: Any) -> np.ndarray:
    """Colours as given: 0-255 integers, or floats in [0, 1]."""
    arr = np.asarray(rgb)
    if np.issubdtype(arr.dtype, np.floating) and arr.size and float(arr.max()) <= 1.0:
        arr = np.round(arr * 255.0)
    return np.clip(arr, 0, 255).astype(np.uint8)


def _primitive_name(names: list[str], index: int) -> str:
    if 0 <= index < len(names):
        return names[index]
    return f"primitive_{index}"


__all__ = [
    "APPLICATION_ID",
    "EXEC_Z",
    "PLAN_Z",
    "RunRecorder",
    "default_blueprint",
    "primitive_color",
    "result_markdown",
    "result_text",
]
