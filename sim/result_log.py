"""The `result` entries of a run recording: a log line a program parses back (verdict, then
the result dict as JSON) and a short markdown summary a person reads at a glance."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from sim.recording_layout import SIM_TIME


def log_result(rec: rr.RecordingStream, t: float, result: dict | None, failure: str | None,
               problems: list[str]) -> None:
    """`result` at sim time `t` (the recorder's `problems` appended) and `result_summary`."""
    text, failed = result_text(result, failure)
    if problems:
        text = "\n".join([text, *problems])
    rec.set_time(SIM_TIME, duration=t)
    level = rr.TextLogLevel.ERROR if failed else rr.TextLogLevel.INFO
    rec.log("result", rr.TextLog(text, level=level))
    rec.log("result_summary",
            rr.TextDocument(result_markdown(result, failure, problems),
                            media_type=rr.MediaType.MARKDOWN),
            static=True)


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


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    return repr(value)
