"""What a `.rrd` recording holds, read with Rerun's own reader (`rerun.chunk.RrdReader`).

Why: `locoman inspect` and the tests need to see entities, component types, row counts and
time ranges without a viewer, and a bad file must give one clear message, not a traceback
from inside the Rust reader.

How files that are not whole recordings are treated (measured with rerun-sdk 0.41.0):

- missing, a directory, empty, not starting with Rerun's ``RRF2`` header (random bytes),
  shorter than a header, or holding no recording store: `RecordingError`.
- **cut inside a message** (a copy that stopped, a disk that filled up, a writer killed in
  the middle of a write): `RrdReader` refuses the whole file ("Message payload ... exceeds
  file size"); its public API offers no partial read, so this is a `RecordingError` that
  says the file is truncated.
- **cut at a message boundary, no footer** (a writer killed between two flushes, or a run
  still writing): `RrdReader` reads every complete message and warns that the footer is
  missing. This is a partial read: the dict has ``complete: False`` and the reason in
  ``warnings``. `RunRecorder` sends its buffer every `flush_every` frames, so a killed run
  leaves such a file.
- corrupted bytes inside a message usually give a CRC or codec error (`RecordingError`),
  but the reader can also *abort the process* from a Rust thread; `isolate=True` reads in
  a child process so that case too becomes a `RecordingError` (use it in CLIs).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc

RRD_MAGIC = b"RRF2"
_NO_FOOTER_HINT = "no footer/manifest"


class RecordingError(Exception):
    """The file is not a readable Rerun recording; the message names the file and why."""


def inspect_recording(path: str | Path, *, isolate: bool = False,
                      timeout: float | None = None) -> dict[str, Any]:
    """Summarise a recording: stores, entities with component types and row counts, and
    the time range of every timeline.

    The result is JSON-serialisable::

        {"path", "size_bytes", "complete", "warnings": [str],
         "recordings": [{"application_id", "recording_id"}], "blueprints": int,
         "chunks": int,
         "timelines": {name: {"kind": "duration"|"sequence"|"timestamp",
                              "min": float|int|str, "max": ..., "rows": int}},
         "entities": {"/path": {"rows": int, "static": bool,
                                "timelines": {name: [min, max]},
                                "components": {component: {"type": str, "archetype": str,
                                                           "rows": int, "static": bool}}}}}

    ``rows`` of an entity counts its temporal rows (static rows are not on any timeline);
    a component's ``rows`` counts its non-null rows. Durations are in seconds, timestamps
    are ISO 8601 strings. Raises `RecordingError` for anything that is not a recording,
    and (`isolate` only) for a reader that has not finished after `timeout` seconds.
    """
    path = Path(path)
    _check_file(path)
    if isolate:
        return _inspect_in_child(path, timeout)
    return _inspect(path)


def format_inspection(info: dict[str, Any]) -> str:
    """A human-readable table of `inspect_recording`'s result."""
    lines = [f"{info['path']}  ({info['size_bytes']:,} bytes)"]
    for rec in info["recordings"]:
        lines.append(f"recording {rec['recording_id']}  (application {rec['application_id']})")
    lines.append(
        f"blueprints: {info['blueprints']}   chunks: {info['chunks']}   "
        f"complete: {'yes' if info['complete'] else 'NO'}"
    )
    for warning in info["warnings"]:
        lines.append(f"warning: {warning}")
    for entity, video in sorted(videos(info).items()):
        lines.append(f"video {entity}: {video['frames']} frames referenced"
                     + (f" over {_fmt_time(video['start'])}..{_fmt_time(video['end'])}"
                        if video["start"] is not None else ""))
    lines.append("timelines:")
    if not info["timelines"]:
        lines.append("  (none)")
    for name, tl in sorted(info["timelines"].items()):
        lines.append(
            f"  {name:<20} {tl['kind']:<9} {_fmt_time(tl['min'])} .. {_fmt_time(tl['max'])}"
            f"  ({tl['rows']} rows)"
        )
    lines.append("entities:")
    width = max((len(e) for e in info["entities"]), default=10)
    for entity, ent in sorted(info["entities"].items()):
        where = "static" if ent["static"] else f"{ent['rows']} rows"
        if ent["static"] and ent["rows"]:
            where = f"{ent['rows']} rows + static"
        spans = ", ".join(
            f"{name} {_fmt_time(lo)}..{_fmt_time(hi)}"
            for name, (lo, hi) in ent["timelines"].items()
        )
        lines.append(f"  {entity:<{width}}  {where}" + (f"  [{spans}]" if spans else ""))
        for comp, c in sorted(ent["components"].items()):
            tag = " static" if c["static"] else ""
            lines.append(f"  {'':<{width}}    {comp:<32} {c['type']:<36} {c['rows']:>7}{tag}")
    return "\n".join(lines)


def videos(info: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The video streams of an `inspect_recording` result: entities holding an AssetVideo,
    with how many frames the recording references and their sim_time span."""
    out = {}
    for entity, ent in info["entities"].items():
        if "AssetVideo:blob" not in ent["components"]:
            continue
        refs = ent["components"].get("VideoFrameReference:timestamp", {"rows": 0})
        span = ent["timelines"].get("sim_time", [None, None])
        out[entity] = {"frames": refs["rows"], "start": span[0], "end": span[1]}
    return out


# --- reading ---------------------------------------------------------------------------


def _check_file(path: Path) -> None:
    """The checks that need no reader, so their messages are ours and exact."""
    if not path.exists():
        raise RecordingError(f"{path}: no such file")
    if path.is_dir():
        raise RecordingError(f"{path}: is a directory, not a recording file")
    try:
        size = path.stat().st_size
        with path.open("rb") as f:
            head = f.read(len(RRD_MAGIC))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot be read: {exc.strerror or exc}") from None
    if size == 0:
        raise RecordingError(f"{path}: empty file (0 bytes), not a Rerun recording")
    if len(head) < len(RRD_MAGIC) and RRD_MAGIC.startswith(head):
        raise RecordingError(f"{path}: truncated: {size} bytes, shorter than a Rerun header")
    if not head.startswith(RRD_MAGIC[:3]):  # "RRF0"/"RRF1" are older Rerun formats
        raise RecordingError(
            f"{path}: not a Rerun recording (it does not start with the {RRD_MAGIC.decode()} "
            f"header; first bytes {head!r})"
        )


def _inspect(path: Path) -> dict[str, Any]:
    from rerun.chunk import RrdReader

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            reader = RrdReader(path)
            recordings = reader.recordings()
            blueprints = reader.blueprints()
            if not recordings:
                raise RecordingError(
                    f"{path}: holds no recording (only {len(blueprints)} blueprint(s)); "
                    "it may have been cut off right after its header"
                )
            store = reader.stream(store=recordings[0]).collect()
            chunks = list(store.stream())
            batches = [(chunk, chunk.to_record_batch()) for chunk in chunks]
        except RecordingError:
            raise
        except Exception as exc:  # noqa: BLE001 - every reader failure becomes one message
            raise RecordingError(f"{path}: {_explain(str(exc))}") from None

    warnings_out = []
    complete = True
    for w in caught:
        text = str(w.message)
        if _NO_FOOTER_HINT in text:
            complete = False
            warnings_out.append(
                "no footer: the writer did not finish the file (a run that crashed or is "
                "still writing); showing every complete message"
            )
        else:
            warnings_out.append(text)

    info: dict[str, Any] = {
        "path": str(path),
        "size_bytes": path.stat().st_size,
        "complete": complete,
        "warnings": warnings_out,
        "recordings": [
            {"application_id": r.application_id, "recording_id": r.recording_id} for r in recordings
        ],
        "blueprints": len(blueprints),
        "chunks": len(chunks),
        "timelines": {},
        "entities": {},
    }
    if len(recordings) > 1:
        info["warnings"].append(
            f"{len(recordings)} recordings in the file; only the first is described"
        )
    for chunk, batch in batches:
        _add_chunk(info, chunk.entity_path, chunk.is_static, batch)
    return info


def _add_chunk(info: dict[str, Any], entity_path: str, is_static: bool, batch: pa.RecordBatch):
    ent = info["entities"].setdefault(
        entity_path, {"rows": 0, "static": False, "timelines": {}, "components": {}}
    )
    if is_static:
        ent["static"] = True
    else:
        ent["rows"] += batch.num_rows
    for field, column in zip(batch.schema, batch.columns, strict=True):
        meta = {k.decode(): v.decode() for k, v in (field.metadata or {}).items()}
        kind = meta.get("rerun:kind")
        if kind == "index":
            name = meta.get("rerun:index_name", field.name)
            _widen(info["timelines"], ent["timelines"], name, column, batch.num_rows)
        elif kind == "data":
            comp = meta.get("rerun:component", field.name)
            c = ent["components"].setdefault(
                comp,
                {
                    "type": meta.get("rerun:component_type", str(field.type)),
                    "archetype": meta.get("rerun:archetype", ""),
                    "rows": 0,
                    "static": False,
                },
            )
            c["rows"] += len(column) - column.null_count
            c["static"] = c["static"] or is_static


def _widen(
    timelines: dict[str, Any],
    ent_timelines: dict[str, list],
    name: str,
    column: pa.Array,
    rows: int,
) -> None:
    """Grow the recording's and the entity's range on timeline `name` to cover `column`."""
    if len(column) == column.null_count:
        return
    kind, lo, hi = _range(column)
    tl = timelines.setdefault(name, {"kind": kind, "min": lo, "max": hi, "rows": 0})
    tl["min"], tl["max"] = min(tl["min"], lo), max(tl["max"], hi)
    tl["rows"] += rows
    span = ent_timelines.setdefault(name, [lo, hi])
    span[0], span[1] = min(span[0], lo), max(span[1], hi)


def _range(column: pa.Array) -> tuple[str, Any, Any]:
    """(kind, min, max) of an index column in JSON-friendly units."""
    typ = column.type
    mm = pc.min_max(column.cast(pa.int64()))  # pyarrow has no min_max kernel for durations
    lo, hi = mm["min"].as_py(), mm["max"].as_py()
    if pa.types.is_duration(typ) or pa.types.is_timestamp(typ):
        per_second = {"s": 1, "ms": 10**3, "us": 10**6, "ns": 10**9}[typ.unit]
        lo, hi = lo / per_second, hi / per_second
        if pa.types.is_duration(typ):
            return "duration", lo, hi
        iso = [datetime.fromtimestamp(x, tz=UTC).isoformat() for x in (lo, hi)]
        return "timestamp", iso[0], iso[1]
    return "sequence", int(lo), int(hi)


def _explain(reader_message: str) -> str:
    """Turn the reader's message into what is wrong with the file, keeping its detail."""
    m = reader_message
    if "file too small" in m:
        return f"truncated: shorter than a Rerun file header (Rerun reader: {m})"
    if "exceeds file size" in m or "unexpected end" in m.lower():
        return f"truncated: the file ends inside a message (Rerun reader: {m})"
    if "Not an RRD file" in m or "FourCC" in m:
        return f"not a Rerun recording (Rerun reader: {m})"
    if "CRC" in m or "Codec error" in m or "decode" in m.lower():
        return f"corrupt: a message could not be decoded (Rerun reader: {m})"
    if "version" in m.lower():
        return f"written by an incompatible Rerun version (Rerun reader: {m})"
    return f"could not be read as a Rerun recording (Rerun reader: {m})"


# --- isolation ---------------------------------------------------------------------------


def _inspect_in_child(path: Path, timeout: float | None = None) -> dict[str, Any]:
    """Run `_inspect` in a child process, so a reader that aborts cannot take us down."""
    repo_root = str(Path(__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (repo_root, env.get("PYTHONPATH")) if p)
    env.setdefault("RUST_BACKTRACE", "0")
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "sim.rrd_inspect", "--json", str(path)],
            capture_output=True,
            text=True,
            env=env,
            check=False,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        raise RecordingError(f"{path}: the Rerun reader did not finish in {timeout:g} s") from None
    if proc.returncode == 0:
        return json.loads(proc.stdout)
    if proc.returncode == 2:  # a RecordingError in the child: its message, verbatim
        raise RecordingError(proc.stderr.strip())
    detail = next(
        (ln.strip() for ln in proc.stderr.splitlines() if "panicked" in ln or "Error" in ln), ""
    )
    raise RecordingError(
        f"{path}: corrupt: the Rerun reader crashed on it (exit status {proc.returncode})"
        + (f": {detail}" if detail else "")
    )


def _main(argv: list[str] | None = None) -> int:
    """`python -m sim.rrd_inspect [--json] FILE.rrd`; exit 2 when it is not a recording."""
    args = list(sys.argv[1:] if argv is None else argv)
    as_json = "--json" in args
    files = [a for a in args if a != "--json"]
    if len(files) != 1:
        print("usage: python -m sim.rrd_inspect [--json] FILE.rrd", file=sys.stderr)
        return 2
    try:
        info = inspect_recording(files[0])
    except RecordingError as exc:
        print(exc, file=sys.stderr)
        return 2
    print(json.dumps(info) if as_json else format_inspection(info))
    return 0


def _fmt_time(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3f}s"
    return str(value)


if __name__ == "__main__":
    sys.exit(_main())
