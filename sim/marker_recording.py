"""Moving points and polygons of a run recording: ``markers/<name>`` (the G1's CoM, ZMP
and DCM) and ``outlines/<name>`` (the support polygon), buffered in blocks and sent as
columns like the recorder's frames; static line strips (footsteps) go out at once.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from sim.recording_layout import SIM_TIME, rgb_u8

OUTLINE_POINTS = 16  # outline() polygons are padded to this many points (a closed 15-gon)
OUTLINE_TOLERANCE = 1e-3  # m; an outline that moved less is not logged again


class MarkerTracks:
    """One block for all marker names and one per outline entity, `capacity` frames each."""

    def __init__(self, rec: rr.RecordingStream, capacity: int) -> None:
        self._rec = rec
        self.capacity = int(capacity)
        self._names: tuple[str, ...] = ()
        self._t = np.empty(self.capacity, dtype=np.float64)
        self._xyz = np.zeros((self.capacity, 0, 3), dtype=np.float32)
        self._n = 0
        self._outlines: dict[str, list] = {}  # entity -> [name, times, strips, count, last]

    def attach_point(self, entity: str, rgb: Any, radius: float, label: str | None = None
                     ) -> None:
        """A static point drawn at the origin of marker `entity`."""
        self._rec.log(
            f"markers/{entity.strip('/')}",
            rr.Points3D([[0.0, 0.0, 0.0]], colors=[rgb_u8(rgb)], radii=[radius],
                        labels=None if label is None else [label], show_labels=False),
            static=True,
        )

    def markers(self, t: float, points: dict[str, Any]) -> None:
        """Buffer `points[entity] = xyz` as the translation of `markers/<entity>` at t."""
        if tuple(points) != self._names:
            if self._n:
                self.send()
            self._names = tuple(points)
            self._xyz = np.zeros((self.capacity, len(points), 3), dtype=np.float32)
        i = self._n
        self._t[i] = t
        self._xyz[i] = list(points.values())
        self._n = i + 1
        if self._n == self.capacity:
            self.send()

    def outline(self, t: float, entity: str, points: Any, rgb: Any) -> None:
        """Buffer a closed polygon (k, 3) at `outlines/<entity>` from t on, unless it is
        within `OUTLINE_TOLERANCE` of the last one logged there."""
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
        k = len(pts)
        if not 0 < k < OUTLINE_POINTS:
            raise ValueError(f"outline: {k} corners; 1 to {OUTLINE_POINTS - 1} are drawn")
        buf = self._outlines.get(entity)
        if buf is None:
            name = entity.strip("/")
            self._rec.log(f"outlines/{name}",
                          rr.LineStrips3D.from_fields(colors=[rgb_u8(rgb)], radii=[0.004]),
                          static=True)
            buf = self._outlines[entity] = [name, np.empty(self.capacity),
                                            np.zeros((self.capacity, OUTLINE_POINTS, 3),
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
        if buf[3] == self.capacity:
            self._send_outline(buf)

    def static_strips(self, entity: str, strips: list[Any], rgb: Any, radius: float) -> None:
        """Static line strips (footprints, outlines) at `entity`."""
        self._rec.log(entity.strip("/"),
                      rr.LineStrips3D([np.asarray(s, dtype=np.float64) for s in strips],
                                      colors=[rgb_u8(rgb)], radii=[radius]),
                      static=True)

    def send(self) -> None:
        """Send the buffered markers and outlines."""
        n = self._n
        if n:
            index = [rr.TimeColumn(SIM_TIME, duration=self._t[:n].copy())]
            xyz = np.ascontiguousarray(self._xyz[:n].transpose(1, 0, 2))
            for j, name in enumerate(self._names):
                self._rec.send_columns(f"markers/{name.strip('/')}", indexes=index,
                                       columns=rr.Transform3D.columns(translation=xyz[j]))
            self._n = 0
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
