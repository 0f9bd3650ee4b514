"""The run's video: MuJoCo's offscreen render encoded by PyAV, decoded back with PyAV."""

from __future__ import annotations

from pathlib import Path

import av
import mujoco
import numpy as np
import pytest

from sim.recorder import RunRecorder
from sim.rrd_inspect import format_inspection, inspect_recording, videos
from sim.video import VideoError, VideoWriter, check_backend

# A box sliding along x past a fixed post, so the tracked body's surroundings move.
SLIDER = """
<mujoco>
  <option timestep="0.01" gravity="0 0 0"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom type="plane" size="5 5 0.1" rgba="0.8 0.8 0.8 1"/>
    <geom type="cylinder" pos="0.5 0.4 0.2" size="0.08 0.2" rgba="0.1 0.3 0.9 1"/>
    <body name="cart" pos="0 0 0.1">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.1 0.1 0.1" rgba="0.9 0.2 0.1 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def slide(model: mujoco.MjModel, seconds: float, each_step) -> None:
    data = mujoco.MjData(model)
    data.qvel[0] = 0.8
    mujoco.mj_forward(model, data)
    while data.time < seconds - 1e-9:
        mujoco.mj_step(model, data)
        each_step(data)


def decode(path: Path) -> list[np.ndarray]:
    with av.open(str(path)) as container:
        return [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]


def test_a_short_run_decodes_to_one_frame_per_video_tick(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(SLIDER)
    out = tmp_path / "slide.mp4"
    video = VideoWriter(model, out, track_body=None, width=160, height=120, fps=20)
    slide(model, 1.5, video.capture)
    times = video.close()
    frames = decode(out)
    assert len(frames) == len(times) == 31  # video ticks 0, 0.05, ..., 1.5 s at 20 fps
    assert frames[0].shape == (120, 160, 3)
    np.testing.assert_allclose(np.diff(times), 0.05, atol=0.011)  # one per video tick
    # the fixed camera sees the box move: the picture changes from frame to frame
    change = [np.abs(b.astype(int) - a.astype(int)).mean()
              for a, b in zip(frames[:-1], frames[1:], strict=True)]
    assert min(change) > 0.05
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 2.0
    assert frames[0].std() > 5  # a picture, not a blank frame


def test_the_recording_holds_the_same_frames_as_a_video_stream(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(SLIDER)
    rrd, mp4 = tmp_path / "slide.rrd", tmp_path / "slide.mp4"
    rec = RunRecorder(rrd, "slide", video=mp4)
    rec.model(model, root="cart")  # a camera that tracks the cart
    slide(model, 1.0, rec.bodies)
    rec.close({"success": True})
    info = inspect_recording(rrd)
    video = info["entities"]["/video"]
    frames = decode(mp4)
    assert len(frames) == 21  # ticks 0, 0.05, ..., 1 s at the default 20 fps
    assert video["components"]["VideoFrameReference:timestamp"]["rows"] == len(frames)
    assert video["components"]["AssetVideo:blob"]["static"]
    assert mp4.stat().st_size > 1000
    # the tracking camera follows the cart: the cart stays put, the post moves past
    assert np.abs(frames[-1].astype(int) - frames[0].astype(int)).mean() > 1.0
    assert videos(info) == {"/video": {"frames": len(frames), "start": pytest.approx(0.01),
                                       "end": pytest.approx(1.0)}}
    assert f"video /video: {len(frames)} frames referenced" in format_inspection(info)
    # and the cart's own pose is in the recording, as the body poses
    assert info["entities"]["/model/cart"]["rows"] == 100


def test_an_unknown_tracked_body_is_refused(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(SLIDER)
    with pytest.raises(ValueError, match="no body named 'nope'"):
        VideoWriter(model, tmp_path / "x.mp4", track_body="nope")


def test_a_missing_backend_is_named_with_what_to_install(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr("ctypes.util.find_library", lambda name: None)
    with pytest.raises(VideoError, match=r"osmesa: its library \(libOSMesa\) is not installed"
                       r".*install libegl1 \(EGL\) or libosmesa6"):
        check_backend()
