"""Every file the CLI writes goes through here: checked before any work, written without harm.

Why: an output path is user input. Run as root (CI is), `--out /dev/null` must not replace
the device with a JSON file; `--out` naming a symlink must leave the link in place; a
result must never be half-written; and a path that cannot be written must be refused
(exit 2) before minutes of planning or simulation, not after them.

The rules, for a path as the user gave it:

- a symlink is followed: its target is written by the rules below, the link is kept;
- an existing regular file is replaced atomically (a temporary file in the same folder,
  then `os.replace`), keeping its permission bits;
- a new file is created the same way; missing parent folders are created only when the
  file is written (after all validation and work), never by the check;
- an existing character device or fifo (`/dev/null`, a pipe with a reader) is written in
  place, never replaced; a fifo waits for its reader, as a shell redirection does (this
  holds for streamed recordings too: Rerun's file sink writes a `.rrd` front to back);
- refused (`OutputError`): a folder, a block device (writing in place would overwrite a
  disk), a socket, any path inside a kernel filesystem (`/proc`, `/sys`, ...), a parent
  that is not a folder, a folder or file this process may not write.

`write_text` writes a whole file, `streamed` hands a path to a writer that opens it itself
(Rerun's file sink), `append_line` appends to a log in place; `check_distinct` refuses two
outputs that are one file, or an output over an input.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

# Filesystems whose files are kernel interfaces, never a place for a result.
KERNEL_FILESYSTEMS = frozenset({
    "proc", "sysfs", "cgroup", "cgroup2", "debugfs", "tracefs", "securityfs", "configfs",
    "pstore", "bpf", "efivarfs", "fusectl", "binfmt_misc", "mqueue", "hugetlbfs", "autofs",
    "rpc_pipefs", "nsfs",
})
KERNEL_PREFIXES = ("/proc", "/sys")  # used when the mount table cannot be read


class OutputError(ValueError):
    """An output path that cannot or must not be written; the message names the flag."""


@dataclass(frozen=True)
class Output:
    """A checked output: where the user asked, where the bytes go, and how."""

    path: Path       # as given (what messages and result files report)
    target: Path     # the file written: `path` with every symlink followed (a device or
                     # fifo: `path` as given, which the open follows: /dev/stdout)
    in_place: bool   # an existing device or fifo: opened and written, never replaced
    flag: str        # the option that named it, for messages ("--out")


def check_output(path: str | Path, flag: str) -> Output:
    """Decide how `path` will be written and refuse it now if it cannot be.

    Creates nothing on disk. Raises `OutputError` naming `flag` and `path`.
    """
    path = Path(path)
    where = f"{flag} {path}"
    if str(path) == "" or path.name in ("", ".", ".."):
        raise OutputError(f"{where}: is a folder, not a file")
    with contextlib.suppress(OSError):
        # `/dev/stdout` is a link into /proc whose end is a pipe or a terminal: open the
        # path as given, in place, before the kernel-filesystem rule sees /proc
        if _is_stream(os.stat(path).st_mode):
            if not os.access(path, os.W_OK):
                raise OutputError(f"{where}: is not writable")
            return Output(path, path, in_place=True, flag=flag)
    target = Path(os.path.realpath(path))
    fs = _filesystem_of(target)
    if fs is not None:
        raise OutputError(f"{where}: lies in {fs}, a kernel filesystem; write it elsewhere")
    try:
        st = os.stat(target)
    except (FileNotFoundError, NotADirectoryError):
        _check_new_file_parent(target, where)
        return Output(path, target, in_place=False, flag=flag)
    except OSError as err:
        raise OutputError(f"{where}: cannot be written: {err.strerror}") from None
    mode = st.st_mode
    if stat.S_ISDIR(mode):
        raise OutputError(f"{where}: is a folder, not a file")
    if stat.S_ISBLK(mode):
        raise OutputError(f"{where}: is a block device; writing into it would overwrite a disk")
    if stat.S_ISSOCK(mode):
        raise OutputError(f"{where}: is a socket, which cannot be opened as a file")
    if not os.access(target, os.W_OK):
        raise OutputError(f"{where}: is not writable")
    if not stat.S_ISREG(mode):
        raise OutputError(f"{where}: is neither a regular file, a device nor a fifo")
    if not os.access(target.parent, os.W_OK | os.X_OK):
        raise OutputError(f"{where}: its folder {target.parent} is not writable (the file is "
                          "replaced through a temporary file next to it)")
    return Output(path, target, in_place=False, flag=flag)


def write_text(output: Output, text: str) -> None:
    """Write `text` to a checked output by its rules (in place, or atomically)."""
    data = text.encode("utf-8")
    try:
        if output.in_place:
            fd = os.open(output.target, os.O_WRONLY)  # no O_CREAT, no O_TRUNC: a device stays
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            return
        with _replacing(output) as tmp, open(tmp, "xb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except OSError as err:
        raise OutputError(f"{output.flag} {output.path}: writing failed: "
                          f"{err.strerror or err}") from None


def append_line(output: Output, line: str) -> None:
    """Append one line to a log that a re-run reads back (JSON lines of finished runs).

    A regular file is appended to in place (created with its folders if missing), never
    truncated or replaced: a killed process can leave at most an unterminated last line,
    which a reader skips. A device or fifo is written in place.
    """
    flags = os.O_WRONLY | os.O_APPEND
    try:
        if not output.in_place:
            _make_folders(output.target.parent)
            flags |= os.O_CREAT
        fd = os.open(output.target, flags, 0o666)
        with os.fdopen(fd, "ab") as f:
            f.write((line.rstrip("\n") + "\n").encode("utf-8"))
    except OSError as err:
        raise OutputError(f"{output.flag} {output.path}: writing failed: "
                          f"{err.strerror or err}") from None


def check_distinct(outputs: Sequence[Output | None], inputs: Sequence[Path] = ()) -> None:
    """Refuse two outputs that are one file, or an output that is one of the inputs."""
    seen: dict[Path, Output] = {}
    for out in outputs:
        if out is None or out.in_place:
            continue
        if out.target in seen:
            other = seen[out.target]
            raise OutputError(f"{other.flag} {other.path} and {out.flag} {out.path} name the "
                              "same file")
        seen[out.target] = out
        for path in inputs:
            if Path(os.path.realpath(path)) == out.target:
                raise OutputError(f"{out.flag} {out.path}: is the input {path}; it would be "
                                  "overwritten")


@contextlib.contextmanager
def streamed(output: Output,
             discard_on: tuple[type[BaseException], ...] = ()) -> Iterator[Path]:
    """The path to hand a writer that opens the file itself (Rerun's file sink).

    For a device or fifo that is the target itself. Otherwise it is a temporary file next
    to the target that replaces it when the block ends, also when the block raises (a
    closed recording of a failed or interrupted run is worth keeping), except for the
    exceptions in `discard_on` (bad input: nothing is left on disk). A killed process
    leaves the temporary file and the previous file untouched.
    """
    if output.in_place:
        yield output.target
        return
    with _replacing(output, keep_on_error=True, discard_on=discard_on) as tmp:
        yield tmp


@contextlib.contextmanager
def _replacing(output: Output, keep_on_error: bool = False,
               discard_on: tuple[type[BaseException], ...] = ()) -> Iterator[Path]:
    """A fresh temporary path next to the target (the writer creates it) that replaces
    the target when the block ends."""
    target = output.target
    created = _make_folders(target.parent)
    # hidden, and ending in the target's suffix: writers that pick a format by the name
    # (matplotlib's savefig, a video writer) still pick the right one
    tmp = target.parent / f".{target.stem}.{secrets.token_hex(4)}.tmp{target.suffix}"
    try:
        yield tmp
    except BaseException as err:
        # an empty file means the writer never started: the previous file stays
        keep = keep_on_error and not isinstance(err, discard_on) and _size(tmp) > 0
        if keep:
            _commit(tmp, target)
        else:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            for folder in reversed(created):  # leave no folder behind either
                with contextlib.suppress(OSError):
                    folder.rmdir()
        raise
    if os.path.lexists(tmp):
        _commit(tmp, target)


def _commit(tmp: Path, target: Path) -> None:
    with contextlib.suppress(OSError):
        os.chmod(tmp, stat.S_IMODE(os.stat(target).st_mode))  # replacing: keep its mode
    os.replace(tmp, target)


def _size(path: Path) -> int:
    try:
        return os.stat(path).st_size
    except OSError:
        return 0


def _make_folders(folder: Path) -> list[Path]:
    """Create `folder` and its missing parents; the ones created, outermost first."""
    missing = []
    while not os.path.lexists(folder):
        missing.append(folder)
        folder = folder.parent
    missing.reverse()
    for f in missing:
        f.mkdir(exist_ok=True)
    return missing


def _is_stream(mode: int) -> bool:
    return stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)


def _check_new_file_parent(target: Path, where: str) -> None:
    """The nearest existing folder above a new file must be a writable folder."""
    folder = target.parent
    while not os.path.lexists(folder):
        folder = folder.parent
    if not folder.is_dir():
        raise OutputError(f"{where}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        missing = "" if folder == target.parent else " (to create the folders below it)"
        raise OutputError(f"{where}: the folder {folder} is not writable{missing}")


def _filesystem_of(target: Path) -> str | None:
    """The kernel filesystem `target` lies in ('/proc (proc)'), or None for a real one."""
    try:
        with open("/proc/self/mounts", encoding="utf-8", errors="replace") as f:
            mounts = [line.split()[1:3] for line in f if len(line.split()) >= 3]
    except OSError:
        for prefix in KERNEL_PREFIXES:
            if target == Path(prefix) or Path(prefix) in target.parents:
                return prefix
        return None
    best: tuple[int, str, str] | None = None
    for point, fstype in mounts:
        point = point.replace("\\040", " ")
        mp = Path(point)
        if (target == mp or mp in target.parents) and (best is None or len(point) > best[0]):
            best = (len(point), point, fstype)
    if best is not None and best[2] in KERNEL_FILESYSTEMS:
        return f"{best[1]} ({best[2]})"
    return None
