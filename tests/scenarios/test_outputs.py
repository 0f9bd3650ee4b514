"""Outputs: devices and fifos written in place, symlinks kept, files replaced atomically,
and a path that cannot be written refused before any work."""

import json
import os
import re
import socket
import stat
import threading
from pathlib import Path

import pytest

from scenarios import outputs
from scenarios.cli import main
from scenarios.outputs import (
    OutputError,
    append_line,
    check_distinct,
    check_output,
    streamed,
    write_text,
)
from scenarios.schema import SCENARIO_DIR


def files_in(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


class FifoReader:
    """Reads a fifo to its end in a thread, as a `cat fifo > copy` would."""

    def __init__(self, path: Path):
        self.path, self.data = path, b""
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        with open(self.path, "rb") as f:
            self.data = f.read()

    def join(self) -> bytes:
        self.thread.join(timeout=60)
        assert not self.thread.is_alive(), "the writer never closed the fifo"
        return self.data


# --- the rules, one by one ----------------------------------------------------------------

def test_regular_file_is_replaced_atomically_keeping_its_mode(tmp_path):
    target = tmp_path / "result.json"
    target.write_text("old")
    target.chmod(0o640)
    inode = target.stat().st_ino
    write_text(check_output(target, "--out"), '{"new": 1}')
    assert json.loads(target.read_text()) == {"new": 1}
    assert target.stat().st_ino != inode  # a new file renamed over the old one
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert files_in(tmp_path) == {"result.json"}  # no temporary file left


def test_an_interrupted_write_leaves_the_old_file_whole(tmp_path, monkeypatch):
    target = tmp_path / "result.json"
    target.write_text("old")
    output = check_output(target, "--out")

    def interrupted_fsync(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs.os, "fsync", interrupted_fsync)
    with pytest.raises(KeyboardInterrupt):
        write_text(output, "new")
    assert target.read_text() == "old"
    assert files_in(tmp_path) == {"result.json"}


def test_symlink_is_followed_and_kept(tmp_path):
    real = tmp_path / "data" / "real.json"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    output = check_output(link, "--out")
    assert output.target == real.resolve() and output.path == link
    write_text(output, "new")
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_text() == "new"


def test_dangling_symlink_creates_its_target(tmp_path):
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "made.json")
    write_text(check_output(link, "--out"), "x")
    assert link.is_symlink() and (tmp_path / "made.json").read_text() == "x"


def test_fifo_is_written_in_place(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    output = check_output(fifo, "--out")
    assert output.in_place
    reader = FifoReader(fifo)
    write_text(output, "through the pipe")
    assert reader.join() == b"through the pipe"
    assert stat.S_ISFIFO(fifo.lstat().st_mode)


def private_device(tmp_path, name: str, minor: int):
    """A private node of a memory device (1, minor) in tmp_path: tests never write to the
    machine's own /dev entries."""
    node = tmp_path / name
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, minor))
    except (PermissionError, OSError) as err:
        pytest.skip(f"cannot create a device node here: {err}")
    return node


def test_character_device_is_written_in_place(tmp_path):
    null = private_device(tmp_path, "null", 3)
    write_text(check_output(null, "--out"), "gone")
    st = null.lstat()
    assert stat.S_ISCHR(st.st_mode) and st.st_rdev == os.makedev(1, 3)


def test_symlink_to_a_null_device_keeps_the_device(tmp_path):
    null = private_device(tmp_path, "null", 3)
    link = tmp_path / "null.json"
    link.symlink_to(null)
    before = os.stat(null)
    output = check_output(link, "--out")
    assert output.in_place
    write_text(output, "{}")
    after = os.stat(null)
    assert stat.S_ISCHR(after.st_mode) and after.st_ino == before.st_ino
    assert link.is_symlink()


def test_a_full_device_is_written_in_place_and_its_error_named(tmp_path):
    full = private_device(tmp_path, "full", 7)
    link = tmp_path / "full.json"
    link.symlink_to(full)
    with pytest.raises(OutputError, match="--out .*full.json: writing failed: No space left"):
        write_text(check_output(link, "--out"), "{}")
    assert stat.S_ISCHR(os.stat(full).st_mode) and link.is_symlink()


def test_a_symlink_loop_is_refused(tmp_path):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    with pytest.raises(OutputError, match="cannot be written"):
        check_output(tmp_path / "a", "--out")


def test_block_device_and_socket_are_refused(tmp_path):
    sock_path = tmp_path / "sock"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    try:
        with pytest.raises(OutputError, match="--out .*sock: is a socket"):
            check_output(sock_path, "--out")
    finally:
        sock.close()
    block = tmp_path / "disk"
    try:
        os.mknod(block, stat.S_IFBLK | 0o600, os.makedev(7, 250))
    except (PermissionError, OSError):
        return  # no device nodes in this sandbox; the socket case ran
    with pytest.raises(OutputError, match="block device"):
        check_output(block, "--out")


@pytest.mark.parametrize("path", ["/proc/x.json", "/sys/x.json", "/proc/self/x.rrd",
                                  "/sys/kernel/new/x.json"])
def test_kernel_filesystems_are_refused(path):
    with pytest.raises(OutputError, match="kernel filesystem"):
        check_output(path, "--out")


def test_parent_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "file.txt").write_text("")
    with pytest.raises(OutputError, match="file.txt is not a folder"):
        check_output(tmp_path / "file.txt" / "sub" / "x.json", "--out")


def test_folder_is_refused(tmp_path):
    with pytest.raises(OutputError, match="is a folder"):
        check_output(tmp_path, "--out")
    with pytest.raises(OutputError, match="is a folder"):
        check_output(tmp_path / "..", "--out")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder_is_refused(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        with pytest.raises(OutputError, match="not writable"):
            check_output(folder / "new" / "x.json", "--out")
    finally:
        folder.chmod(0o755)


def test_check_creates_nothing_and_write_creates_the_folders(tmp_path):
    target = tmp_path / "a" / "b" / "x.json"
    output = check_output(target, "--out")
    assert files_in(tmp_path) == set()
    write_text(output, "x")
    assert target.read_text() == "x"


def test_streamed_file_replaces_the_target_at_the_end(tmp_path):
    target = tmp_path / "logs" / "run.rrd"
    with streamed(check_output(target, "--rrd")) as sink:
        assert sink.parent == target.parent and sink != target
        assert sink.name.startswith(".run.") and sink.suffix == ".rrd"  # format by suffix
        sink.write_bytes(b"recorded")
        assert not target.exists()
    assert target.read_bytes() == b"recorded"
    assert files_in(tmp_path) == {"logs", "logs/run.rrd"}


def test_streamed_keeps_a_closed_recording_of_an_interrupted_run(tmp_path):
    target = tmp_path / "run.rrd"
    with pytest.raises(KeyboardInterrupt), streamed(check_output(target, "--rrd")) as sink:
        sink.write_bytes(b"partial but closed")
        raise KeyboardInterrupt
    assert target.read_bytes() == b"partial but closed"


def test_an_interrupt_before_the_writer_started_keeps_the_previous_file(tmp_path):
    target = tmp_path / "run.rrd"
    target.write_bytes(b"the last good recording")
    with pytest.raises(KeyboardInterrupt), streamed(check_output(target, "--rrd")) as sink:
        sink.write_bytes(b"")  # the sink opened the file, then Ctrl-C before any byte
        raise KeyboardInterrupt
    assert target.read_bytes() == b"the last good recording"
    assert files_in(tmp_path) == {"run.rrd"}


def test_streamed_discards_on_bad_input_and_removes_the_folders_it_made(tmp_path):
    target = tmp_path / "new" / "deeper" / "run.rrd"
    with pytest.raises(ValueError), streamed(check_output(target, "--rrd"),
                                             discard_on=(ValueError,)) as sink:
        sink.write_bytes(b"refused")
        raise ValueError("refused plan")
    assert files_in(tmp_path) == set()


def test_recording_streams_into_a_fifo(tmp_path):
    """Rerun's file sink writes a .rrd front to back, so a reader of a fifo gets it whole."""
    from sim.recorder import RunRecorder
    from sim.rrd_inspect import inspect_recording

    fifo = tmp_path / "live.rrd"
    os.mkfifo(fifo)
    reader = FifoReader(fifo)
    with streamed(check_output(fifo, "--rrd")) as sink:
        assert sink == fifo
        with RunRecorder(sink, "fifo-test") as rec:
            rec.world([("floor", (0, 0, 0), (1, 1, 0.01), (200, 200, 200))])
    copy = tmp_path / "copy.rrd"
    copy.write_bytes(reader.join())
    info = inspect_recording(copy)
    assert info["complete"] and "/world/floor" in "".join(info["entities"])
    assert stat.S_ISFIFO(fifo.lstat().st_mode)


# --- through the CLI ----------------------------------------------------------------------

def quick_walk(folder: Path) -> Path:
    """The bundled walk with a small search budget: a plan in a fraction of a second."""
    text = (SCENARIO_DIR / "humanoid_walk.toml").read_text()
    path = folder / "walk.toml"
    path.write_text(re.sub(r"max_iterations = \d+", "max_iterations = 300", text))
    return path


def test_plan_out_through_a_symlink_and_a_fifo(tmp_path, capsys):
    scenario = quick_walk(tmp_path)
    real = tmp_path / "real.json"
    link = tmp_path / "link.json"
    link.symlink_to(real)
    assert main(["plan", str(scenario), "--out", str(link)]) == 0
    assert link.is_symlink() and json.loads(real.read_text())["found"]

    fifo = tmp_path / "plan.fifo"
    os.mkfifo(fifo)
    reader = FifoReader(fifo)
    assert main(["plan", str(scenario), "--out", str(fifo)]) == 0
    through_fifo = json.loads(reader.join())
    assert through_fifo["waypoints"] == json.loads(real.read_text())["waypoints"]
    assert stat.S_ISFIFO(fifo.lstat().st_mode)


@pytest.mark.parametrize("flag,path", [("--out", "/proc/x.json"), ("--out", "/sys/x.json"),
                                       ("--rrd", "/proc/x.rrd")])
def test_doomed_outputs_exit_2_before_any_planning(flag, path, monkeypatch, capsys):
    import scenarios.execute
    import scenarios.problem

    def no_planning(*args, **kwargs):
        raise AssertionError("planning started before the output was checked")

    monkeypatch.setattr(scenarios.problem, "plan_scenario", no_planning)
    monkeypatch.setattr(scenarios.execute, "plan_scenario", no_planning)
    command = "plan" if flag == "--out" else "run"
    assert main([command, "mm_table_grasp", flag, path]) == 2
    err = capsys.readouterr().err
    assert f"{flag} {path}" in err and "kernel filesystem" in err and "Traceback" not in err
    if command == "plan":
        assert main(["run", "mm_table_grasp", "--no-rrd", flag, path]) == 2


def test_missing_parent_is_not_created_on_exit_2(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n')
    assert main(["run", str(bad), "--out", "out/deep/result.json",
                 "--rrd", "rec/x.rrd"]) == 2
    assert main(["plan", str(bad), "--out", "out/deep/plan.json"]) == 2
    assert files_in(tmp_path) == {"bad.toml"}


def test_append_line_appends_in_place_and_creates_folders_when_writing(tmp_path):
    log = tmp_path / "runs" / "done.jsonl"
    output = check_output(log, "--jsonl")
    assert files_in(tmp_path) == set()
    append_line(output, '{"seed": 0}')
    inode = log.stat().st_ino
    append_line(output, '{"seed": 1}\n')
    assert log.read_text() == '{"seed": 0}\n{"seed": 1}\n' and log.stat().st_ino == inode


def test_append_line_into_a_fifo(tmp_path):
    fifo = tmp_path / "lines"
    os.mkfifo(fifo)
    reader = FifoReader(fifo)
    append_line(check_output(fifo, "--jsonl"), "one")
    assert reader.join() == b"one\n"


def test_two_outputs_naming_one_file_and_an_output_over_the_input_are_refused(tmp_path,
                                                                              capsys):
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "same.json")
    with pytest.raises(OutputError, match="name the same file"):
        check_distinct([check_output(tmp_path / "same.json", "--out"),
                        check_output(link, "--rrd")])
    scenario = quick_walk(tmp_path)
    before = scenario.read_text()
    assert main(["plan", str(scenario), "--out", str(scenario)]) == 2
    assert "it would be overwritten" in capsys.readouterr().err
    assert main(["run", str(scenario), "--out", str(link), "--rrd",
                 str(tmp_path / "same.json")]) == 2
    assert "name the same file" in capsys.readouterr().err
    assert scenario.read_text() == before and not (tmp_path / "same.json").exists()
