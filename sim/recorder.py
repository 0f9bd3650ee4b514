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
  ``base_entity`` at height ``EXEC_Z``.
- ``image_space/tree/<primitive>``: LineStrips3D (edges parent -> child in (x, y, tau),
  grouped and coloured by the child's primitive) plus Points3D (the nodes), static.
- ``image_space/path``: LineStrips3D (one segment per waypoint pair, coloured by the
  segment's primitive) plus Points3D (the waypoints), static.
- ``signals/<name>``: Scalars [sim_time]; one per key of ``frame(scalars=...)``.
- ``planner/cost``: Scalars [planner_time (wall seconds), planner_iteration]; best cost.
- ``events``, ``replans``, ``world/event_box_<i>``, ``replan/<k>/...``: logged once each
  with `log_at` by sim/event_recording.py (what happened, at its sim time).
- ``result``: TextLog [sim_time = last frame time]; level INFO on success, ERROR on
  failure; first line ``OK`` or ``FAILED: <reason>``, then the result dict as JSON.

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
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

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


def _entity_name(name: str) -> str:
    """A primitive or box name as one entity-path part (no '/', no spaces)."""
    cleaned = "".join(c if c.isalnum() or c in "_-." else "_" for c in str(name))
    return cleaned or "_"


def default_blueprint() -> rrb.Blueprint:
    """The layout a recording opens with: world, image space, signals, planner cost, result."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(
                    name="world",
                    origin="/",
                    contents=["+ /**", "- /image_space/**", "- /signals/**", "- /planner/**"],
                ),
                rrb.TextLogView(name="result", origin="/result"),
                row_shares=[4, 1],
            ),
            rrb.Vertical(
                rrb.Spatial3DView(name="image space (x, y, tau)", origin="/image_space"),
                rrb.TimeSeriesView(name="signals", origin="/signals"),
                rrb.TimeSeriesView(name="planner cost", origin="/planner"),
                row_shares=[3, 2, 1],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )


class RunRecorder:
    """Writes one run (world, plan, executed poses and signals, result) to one `.rrd` file.

    `flush_every` frames are buffered before they are sent as columns; `base_entity` names
    the pose whose (x, y) becomes `exec/base_path` at close.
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
        self._rec.send_blueprint(blueprint if blueprint is not None else default_blueprint())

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
        self._base_path: list[np.ndarray] = []  # (k, 3) blocks of flushed base positions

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
    ) -> None:
        """The search tree and the chosen path in the image space (x, y, tau), one colour per
        primitive as in the P-Search* figures, and the planned base path on the floor.

        `states` is (N, 5) with columns x y theta v tau; `parents[i]` is the parent node of
        node i (-1 for the root); `primitive[i]` the primitive that reached node i.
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
            self._log_exec_path()
        except Exception as exc:  # noqa: BLE001 - the result entry must still be written
            problems.append(f"recorder error while flushing: {type(exc).__name__}: {exc}")
        try:
            text, failed = result_text(result, failure)
            if problems:
                text = "\n".join([text, *problems])
            self._rec.set_time(SIM_TIME, duration=self.last_time)
            level = rr.TextLogLevel.ERROR if failed else rr.TextLogLevel.INFO
            self._rec.log("result", rr.TextLog(text, level=level))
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
        self._rec.log(
            "exec/base_path",
            rr.LineStrips3D([path], colors=[[0, 220, 255]], radii=[0.008]),
            static=True,
        )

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
    "result_text",
]
