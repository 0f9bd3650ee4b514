"""A run as a video: MuJoCo's offscreen renderer behind a camera that tracks the robot,
encoded to H.264 in an .mp4 with PyAV (FFmpeg's libraries).

Why this shape: runs are headless (CI, batch workers, a server), so rendering needs an
offscreen OpenGL context: EGL where the system has it (Mesa's software EGL works without a
GPU), OSMesa otherwise. MuJoCo picks its backend from MUJOCO_GL once, when it is imported,
long before anyone asks for a video, so the context is made here instead: MUJOCO_GL when it
names egl or osmesa, else EGL, then OSMesa. Frames are taken at a fixed video rate from the
recorder's frames, so a 20 s run gives 20 s of video whatever the recording rate.
"""

from __future__ import annotations

import ctypes.util
import os
from fractions import Fraction
from pathlib import Path
from typing import Any

import av
import mujoco
import numpy as np

WIDTH, HEIGHT, FPS = 640, 480, 20
BACKENDS = ("egl", "osmesa")


class VideoError(RuntimeError):
    """No offscreen OpenGL context could be made (the message says what each backend said)."""


def gl_context(width: int, height: int) -> tuple[Any, str]:
    """A current offscreen GL context and the backend's name."""
    wanted = os.environ.get("MUJOCO_GL", "").strip().lower()
    order = (wanted,) if wanted in BACKENDS else BACKENDS
    errors = []
    for name in order:
        # PyOpenGL binds one platform for the process when first imported, so a backend
        # whose library is missing must not be tried at all: OSMesa could not follow it
        if ctypes.util.find_library("EGL" if name == "egl" else "OSMesa") is None:
            errors.append(f"{name}: its library (lib{'EGL' if name == 'egl' else 'OSMesa'}) "
                          "is not installed")
            continue
        try:
            if name == "egl":
                from mujoco.egl import GLContext
            else:
                from mujoco.osmesa import GLContext
            ctx = GLContext(width, height)
            ctx.make_current()
            return ctx, name
        except Exception as exc:  # noqa: BLE001 - each backend fails in its own way
            errors.append(f"{name}: {type(exc).__name__}: {exc}")
    raise VideoError("no offscreen OpenGL context for the video (" + "; ".join(errors) + "); "
                     "install libegl1 (EGL) or libosmesa6 (OSMesa)")


def check_backend() -> str:
    """The offscreen backend a video would use, found by making (and freeing) a tiny
    context; raises VideoError, so a CLI can refuse `--video` before any work."""
    ctx, name = gl_context(16, 16)
    ctx.free()
    return name


class VideoWriter:
    """Renders `model` from a camera tracking body `track_body` (the world's centre when
    None) into `path`; `capture(data)` takes a frame when one is due, `close()` finishes
    the file and returns the simulated time of every frame written."""

    def __init__(self, model: mujoco.MjModel, path: str | Path, *, track_body: str | None = None,
                 width: int = WIDTH, height: int = HEIGHT, fps: int = FPS,
                 azimuth: float = 20.0, elevation: float = -35.0) -> None:
        self.path = Path(path)
        self.model, self.width, self.height, self.fps = model, int(width), int(height), int(fps)
        # the offscreen buffer must hold the frame (visual settings only, no physics change)
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), self.width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), self.height)
        # Without a GPU (Mesa's llvmpipe) multisampling, shadows and reflections are most of
        # a frame's cost; the video is for seeing what happened, so they are off.
        model.vis.quality.offsamples = 0
        self._ctx, self.backend = gl_context(self.width, self.height)
        self._scene = mujoco.MjvScene(model, maxgeom=10_000)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self._scene.flags[flag] = False
        self._option = mujoco.MjvOption()
        self._perturb = mujoco.MjvPerturb()
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._viewport = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.zeros((self.height, self.width, 3), dtype=np.uint8)
        self.camera = mujoco.MjvCamera()
        self._track = -1
        if track_body is not None:
            self._track = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, track_body)
            if self._track < 0:
                raise ValueError(f"VideoWriter: the model has no body named {track_body!r}")
            self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            self.camera.trackbodyid = self._track
        else:
            self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
            self.camera.lookat[:] = model.stat.center
        self.camera.azimuth, self.camera.elevation = azimuth, elevation
        self.camera.distance = 1.5 * float(model.stat.extent)
        self._framed = False

        self.path.parent.mkdir(parents=True, exist_ok=True)
        # the format by name, not by suffix: the path may be a temporary file or a device
        self._container = av.open(str(self.path), mode="w", format="mp4")
        self._stream = self._container.add_stream("libx264", rate=self.fps)
        self._stream.width, self._stream.height = self.width, self.height
        self._stream.pix_fmt = "yuv420p"
        # no B-frames (Rerun's video decoder and seeking want them off), a keyframe a second
        self._stream.codec_context.options = {"crf": "23", "preset": "veryfast",
                                              "tune": "zerolatency", "g": str(self.fps)}
        self._stream.codec_context.time_base = Fraction(1, self.fps)
        self.times: list[float] = []
        self._next = 0.0
        self.closed = False

    def capture(self, data: mujoco.MjData) -> bool:
        """Render and encode a frame if the video's clock is due at `data.time`."""
        if self.closed or data.time + 1e-9 < self._next:
            return False
        if not self._framed:
            self._frame_robot(data)
        self._ctx.make_current()
        mujoco.mjv_updateScene(self.model, data, self._option, self._perturb, self.camera,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        mujoco.mjr_render(self._viewport, self._scene, self._context)
        mujoco.mjr_readPixels(self._rgb, None, self._viewport, self._context)
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(self._rgb[::-1]), format="rgb24")
        frame.pts = len(self.times)
        for packet in self._stream.encode(frame):
            self._container.mux(packet)
        self.times.append(float(data.time))
        self._next = len(self.times) / self.fps
        return True

    def close(self) -> list[float]:
        """Flush the encoder and close the file; returns the frames' simulated times."""
        if not self.closed:
            self.closed = True
            try:
                for packet in self._stream.encode(None):
                    self._container.mux(packet)
            finally:
                self._container.close()
                self._context.free()
                self._ctx.free()
        return self.times

    def _frame_robot(self, data: mujoco.MjData) -> None:
        """Camera distance from the tracked robot's size (its bodies' spread at the start),
        so a 0.3 m mobile base and a 1.3 m humanoid both fill the picture."""
        self._framed = True
        if self._track < 0:
            return
        tree = self.model.body_rootid[self._track]
        ids = np.flatnonzero(self.model.body_rootid == tree)
        spread = float(np.ptp(data.xpos[ids], axis=0).max()) if len(ids) > 1 else 0.5
        self.camera.distance = 1.8 * max(spread, 0.5) + 0.5


__all__ = ["VideoError", "VideoWriter", "check_backend", "gl_context"]
