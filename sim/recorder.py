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

The entity paths a recording holds, and their timelines, are listed in sim/recording_layout.py;
the scene's, the plan's, the robot's and the markers' entries are written by
sim/world_recording.py, sim/plan_recording.py, sim/body_recording.py and
sim/marker_recording.py, the buffered frames by sim/frame_columns.py, the result by
sim/result_log.py.

The blueprint (sim/blueprint.py) is sent at close, when the signals are known; a run killed
before close leaves a file that the viewer lays out by its own heuristics.

Poses are given as MuJoCo gives them, in the world frame: position (3,) and quaternion
**wxyz** (4,); they are stored as Rerun wants them (xyzw). Because Rerun composes transforms
down the entity tree, posed entities must be siblings (``robot/base``, ``robot/hand``), never
nested (``robot/base/hand``); `frame()` refuses nested names. The root carries
``ViewCoordinates.RIGHT_HAND_Z_UP`` (static) like MuJoCo.
"""

from __future__ import annotations

import uuid
import warnings
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from sim.blueprint import recording_blueprint
from sim.body_recording import BodyPoses
from sim.frame_columns import FrameColumns
from sim.marker_recording import OUTLINE_POINTS, OUTLINE_TOLERANCE, MarkerTracks
from sim.plan_recording import log_cost_history, log_exec_path, log_planner_tree
from sim.recording_layout import (
    APPLICATION_ID,
    EXEC_Z,
    PLAN_Z,
    PLANNER_ITERATION,
    PLANNER_TIME,
    SIM_TIME,
    entity_name,
    primitive_color,
)
from sim.result_log import log_result, result_markdown, result_text
from sim.world_recording import Scene, log_attached_box, log_world

if TYPE_CHECKING:
    from sim.model_geometry import ModelGeometry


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

        self._columns = FrameColumns(self._rec, self.flush_every, self.base_entity,
                                     self.axis_length)
        self._plan: tuple[np.ndarray, np.ndarray] | None = None  # path times, primitives
        self._bodies = BodyPoses(self._rec, self.flush_every)
        self._track_entity: str | None = None  # model/<root body>, followed by a close-up
        self._track_start: np.ndarray | None = None
        self._track_index = 0
        self._scene: Scene | None = None  # floor centre and size, for the blueprint
        self._markers = MarkerTracks(self._rec, self.flush_every)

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

    def world(self, boxes: list[tuple[str, Any, Any, Any]]) -> None:
        """Static boxes `(name, center_xyz, full_size_xyz, rgb)` under `world/<name>`."""
        self._check_open()
        self._scene = log_world(self._rec, boxes, self._scene)

    def attach_box(self, entity: str, full_size: Any, rgb: Any) -> None:
        """A static box drawn in the local frame of a posed entity (e.g. `object`), so it moves
        with that entity's `frame()` poses."""
        self._check_open()
        log_attached_box(self._rec, entity, full_size, rgb)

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
        """The search tree and the chosen path in the image space (x, y, tau) and the
        planned base path on the floor (sim/plan_recording.py says how); `path_times`
        (seconds from the plan's start, one per path state) colours the executed base path
        by the primitive the plan runs at each moment."""
        self._check_open()
        plan = log_planner_tree(self._rec, self.tau_scale, states, parents, primitive,
                                primitive_names, path_states, path_primitive, path_times)
        if plan is not None:
            self._plan = plan

    def cost_history(self, rows: list[tuple[float, int, float]]) -> None:
        """The planner's best cost over wall time and iterations (`planner/cost`); rows with
        no solution yet (non-finite cost) are left out."""
        self._check_open()
        log_cost_history(self._rec, rows)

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
                self._track_entity = f"model/{entity_name(root)}"
                self._track_index = named.index(root)
        if self.video_path is not None and self._video is None:
            from sim.video import VideoWriter

            self._video = VideoWriter(model, self.video_path, track_body=root)

    def log_geometry(self, geometry: ModelGeometry) -> None:
        """Static shapes under `model/<body>/<geom>` (body frame, MuJoCo's colours) and the
        buffers for the bodies' poses; may be called once."""
        self._check_open()
        if self._bodies.names:
            raise RuntimeError(f"RunRecorder({self.path}): the model geometry is logged once")
        self._bodies.log_geometry(geometry)

    def bodies(self, data: Any) -> None:
        """Buffer the world pose of every body logged by `model()` at `data.time` (any
        object with `time`, `xpos` and `xquat` like mujoco.MjData), and render a video
        frame when one is due."""
        if self.closed:
            raise RuntimeError(f"RunRecorder({self.path}): bodies() after close()")
        i = self._bodies.n
        full = self._bodies.add(data)
        if self._track_start is None and self._track_entity is not None:
            self._track_start = self._bodies.pos[i, self._track_index].astype(np.float64)
        if self._video is not None:
            self._video.capture(data)
        if full:
            self._bodies.send()

    # --- moving markers and outlines -----------------------------------------------------

    def attach_point(self, entity: str, rgb: Any, radius: float, label: str | None = None
                     ) -> None:
        """A static point drawn at the origin of marker `entity` (see `markers()`)."""
        self._check_open()
        self._markers.attach_point(entity, rgb, radius, label)

    def markers(self, t: float, points: dict[str, Any]) -> None:
        """Buffer moving points: `points[entity] = xyz` becomes the translation of
        `markers/<entity>` at time t. Give the same names in the same order every frame
        (the buffer is laid out for them at the first call)."""
        if self.closed:
            raise RuntimeError(f"RunRecorder({self.path}): markers() after close()")
        self._markers.markers(t, points)

    def outline(self, t: float, entity: str, points: Any, rgb: Any = (255, 255, 255)) -> None:
        """Buffer a closed polygon of at most `OUTLINE_POINTS - 1` corners, (k, 3), drawn at
        `outlines/<entity>` from time t on. A polygon within `OUTLINE_TOLERANCE` of the last
        one logged is not logged again (the viewer shows the latest one at any time): a
        support polygon changes only when a foot lands or lifts."""
        if self.closed:
            raise RuntimeError(f"RunRecorder({self.path}): outline() after close()")
        self._markers.outline(t, entity, points, rgb)

    def static_strips(self, entity: str, strips: list[Any], rgb: Any, radius: float = 0.004
                      ) -> None:
        """Static line strips (footprints, outlines) at `entity`."""
        self._check_open()
        self._markers.static_strips(entity, strips, rgb, radius)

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
        full = self._columns.add(t, poses, scalars)
        self.frames += 1
        self.last_time = t
        if full:
            self.flush()

    def flush(self) -> None:
        """Send the buffered frames as columns and push them to the file."""
        self._columns.send()
        self._bodies.send()
        self._markers.send()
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
            self._columns.send()
            self._bodies.send()
            self._markers.send()
            log_exec_path(self._rec, self._columns.base_path, self._columns.base_times,
                          self._plan)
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
                    self._columns.scalar_names, video=self._video_logged, scene=self._scene,
                    track=self._track_entity, start=self._track_start,
                    show_axes=not self._bodies.names))
        except Exception as exc:  # noqa: BLE001
            problems.append(f"recorder error while sending the blueprint: {exc}")
        try:
            log_result(self._rec, self.last_time, result, failure, problems)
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

    def _check_open(self) -> None:
        if self.closed:
            raise RuntimeError(f"RunRecorder({self.path}) is closed")


__all__ = [
    "APPLICATION_ID",
    "EXEC_Z",
    "OUTLINE_POINTS",
    "OUTLINE_TOLERANCE",
    "PLAN_Z",
    "PLANNER_ITERATION",
    "PLANNER_TIME",
    "SIM_TIME",
    "RunRecorder",
    "default_blueprint",
    "primitive_color",
    "result_markdown",
    "result_text",
]
