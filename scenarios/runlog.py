"""The JSON-lines log of a batch's finished runs, so a killed batch loses nothing.

Each finished run is one line, written and flushed to disk the moment it ends. A batch
started again with the same log reads it back and skips every (scenario file content,
seed, mode) already there (a campaign's rows add the disturbance, its size and whether
it replans to that key). A line cut short by a kill is ignored (and the file is ended
with a newline before the next append), so the log stays valid JSON lines.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

from scenarios.schema import Scenario

RunKey = tuple[object, ...]  # a batch's (scenario sha256, seed, mode); a campaign's has more


def scenario_digest(scenario: Scenario) -> str:
    """sha256 of the scenario file's bytes and of the scenario as parsed: an edited file,
    or a scenario changed in Python after loading, is a different experiment."""
    h = hashlib.sha256()
    if scenario.path and Path(scenario.path).is_file():
        h.update(Path(scenario.path).read_bytes())
    parsed = {k: v for k, v in asdict(scenario).items() if k != "path"}
    h.update(json.dumps(parsed, sort_keys=True, default=str).encode())
    return h.hexdigest()


def run_key(row: dict) -> RunKey:
    """A batch row's key: (scenario sha256, seed, mode)."""
    return row["scenario_sha256"], int(row["seed"]), row["mode"]


class RunLog:
    """Append-only JSON-lines file of run rows (each a result dict plus its key), keyed
    by `key` (a batch's run_key unless told)."""

    def __init__(self, path: Path, key: Callable[[dict], RunKey] = run_key) -> None:
        self.path = Path(path)
        self.key = key

    def read(self) -> dict[RunKey, dict]:
        """Every complete row in the file by key (the first of duplicates wins)."""
        rows: dict[RunKey, dict] = {}
        if not self.path.exists():
            return rows
        with self.path.open() as f:
            for number, line in enumerate(f, 1):
                if not line.strip():
                    continue
                try:
                    row = json.loads(line)
                    key = self.key(row)
                except (ValueError, KeyError, TypeError):
                    print(f"locoman: {self.path}:{number}: skipping a line that is not a "
                          "complete run (cut short by a kill?)", file=sys.stderr)
                    continue
                rows.setdefault(key, row)
        return rows

    def append(self, row: dict) -> None:
        """Add one row, on disk (flushed and synced) before this returns."""
        self._end_last_line()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a") as f:
            f.write(json.dumps(finite_json(row), allow_nan=False) + "\n")
            f.flush()
            os.fsync(f.fileno())

    def _end_last_line(self) -> None:
        if not self.path.exists() or self.path.stat().st_size == 0:
            return
        with self.path.open("rb+") as f:
            f.seek(-1, os.SEEK_END)
            if f.read(1) != b"\n":
                f.write(b"\n")


def finite_json(value):
    """The value with NaN and infinities as null: JSON has no numbers for them."""
    if isinstance(value, float):
        return value if value == value and abs(value) != float("inf") else None
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_json(v) for v in value]
    return value
