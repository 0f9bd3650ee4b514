"""`locoman run --video`: refused before any work when it cannot be honoured; a real run
leaves an .mp4 that decodes and a recording that lists it."""

import av
import pytest

from scenarios.cli import main
from sim.rrd_inspect import inspect_recording


@pytest.mark.parametrize("extra, message", [
    (["--no-rrd"], "--video: the video goes into the recording too; drop --no-rrd"),
    (["--rrd", "{tmp}/r.rrd", "--video", "{tmp}/clip.avi"], "the file must end in .mp4"),
])
def test_video_options_that_cannot_be_honoured_exit_2(tmp_path, capsys, extra, message):
    args = [a.format(tmp=tmp_path) for a in extra]
    if "--video" not in args:
        args += ["--video", str(tmp_path / "clip.mp4")]
    assert main(["run", "mm_table_grasp", "--seed", "0", *args]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_run_with_video_leaves_a_decodable_mp4_listed_by_the_recording(tmp_path):
    rrd, mp4 = tmp_path / "run.rrd", tmp_path / "run.mp4"
    assert main(["run", "mm_table_grasp", "--seed", "0", "--rrd", str(rrd),
                 "--video", str(mp4)]) == 0
    with av.open(str(mp4)) as container:
        frames = sum(1 for _ in container.decode(video=0))
    video = inspect_recording(rrd)["entities"]["/video"]
    assert frames > 100
    assert video["components"]["VideoFrameReference:timestamp"]["rows"] == frames


def test_video_without_an_offscreen_opengl_exits_2_before_planning(tmp_path, capsys,
                                                                  monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr("ctypes.util.find_library", lambda name: None)
    code = main(["run", "mm_table_grasp", "--rrd", str(tmp_path / "r.rrd"),
                 "--video", str(tmp_path / "r.mp4")])
    assert code == 2
    err = capsys.readouterr().err
    assert "--video: no offscreen OpenGL context" in err and "libosmesa6" in err
    assert list(tmp_path.iterdir()) == []
