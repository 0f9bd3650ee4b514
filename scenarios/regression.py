"""The regression suite file (scenarios/regression.toml): which scenarios, modes and
seeds to run, and the success-rate floor each must keep; which disturbance campaigns
(scenarios/campaign.py), with the floor their replanning rows must keep; and the saving
of grasping on the move (parallel over sequential completion time) a scenario must keep."""

from __future__ import annotations

import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from scenarios.schema import MODES, SCENARIO_DIR, ScenarioError

REGRESSION_FILE = SCENARIO_DIR / "regression.toml"


@dataclass(frozen=True)
class Check:
    scenario: str
    mode: str
    seeds: int
    min_success_rate: float


def load_checks(path: Path = REGRESSION_FILE) -> list[Check]:
    checks = []
    for key, row in _entries(path, "check", {"scenario", "mode", "seeds", "min_success_rate"}):
        with _required(path, key):
            check = Check(str(row["scenario"]), str(row.get("mode", "parallel")),
                          int(row["seeds"]), float(row["min_success_rate"]))
        if check.mode not in MODES:
            raise ScenarioError(path, f"{key}.mode", f"must be one of {', '.join(MODES)}")
        if check.seeds <= 0 or not 0.0 < check.min_success_rate <= 1.0:
            raise ScenarioError(path, key, "seeds must be > 0 and the floor in (0, 1]")
        checks.append(check)
    if not checks:
        raise ScenarioError(path, "check", "the suite names no [[check]]")
    return checks


@dataclass(frozen=True)
class CampaignCheck:
    scenario: str
    disturb: str
    magnitude: float
    replan: str
    seeds: int
    min_success_rate: float


_CAMPAIGN_KEYS = {"scenario", "disturb", "magnitude", "replan", "seeds", "min_success_rate"}


def load_campaign_checks(path: Path = REGRESSION_FILE) -> list[CampaignCheck]:
    """The suite's `[[campaign]]` checks (none is fine)."""
    from scenarios.campaign import KINDS

    checks = []
    for key, row in _entries(path, "campaign", _CAMPAIGN_KEYS):
        with _required(path, key):
            check = CampaignCheck(str(row["scenario"]), str(row["disturb"]),
                                  float(row["magnitude"]), str(row.get("replan", "on")),
                                  int(row["seeds"]), float(row["min_success_rate"]))
        if check.disturb not in KINDS:
            raise ScenarioError(path, f"{key}.disturb", f"must be one of {', '.join(KINDS)}")
        if check.replan not in ("on", "off"):
            raise ScenarioError(path, f"{key}.replan", "must be on or off")
        if check.seeds <= 0 or check.magnitude <= 0 or not 0.0 < check.min_success_rate <= 1.0:
            raise ScenarioError(path, key, "seeds and magnitude must be > 0 and the floor in "
                                "(0, 1]")
        checks.append(check)
    return checks


@dataclass(frozen=True)
class SavingCheck:
    """Mean completion time over the seeds, parallel against sequential: parallel must be
    at least `min_saving` (a fraction) faster, and both modes must succeed every seed."""

    scenario: str
    seeds: int
    min_saving: float


def load_saving_checks(path: Path = REGRESSION_FILE) -> list[SavingCheck]:
    """The suite's `[[saving]]` checks (none is fine)."""
    checks = []
    for key, row in _entries(path, "saving", {"scenario", "seeds", "min_saving"}):
        with _required(path, key):
            check = SavingCheck(str(row["scenario"]), int(row["seeds"]),
                                float(row["min_saving"]))
        if check.seeds <= 0 or not 0.0 < check.min_saving < 1.0:
            raise ScenarioError(path, key, "seeds must be > 0 and the saving in (0, 1)")
        checks.append(check)
    return checks


def _entries(path: Path, table: str, keys: set[str]) -> Iterator[tuple[str, dict]]:
    """Each row of the suite's `[[table]]` with its key for messages; unknown keys refused."""
    try:
        data = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ScenarioError(path, "", f"cannot be read as TOML: {err}") from None
    for i, row in enumerate(data.get(table, [])):
        key = f"{table}[{i}]"
        unknown = set(row) - keys
        if unknown:
            raise ScenarioError(path, f"{key}.{sorted(unknown)[0]}", "unknown key")
        yield key, row


@contextmanager
def _required(path: Path, key: str) -> Iterator[None]:
    """A missing required key of the row read inside, named as bad input."""
    try:
        yield
    except KeyError as err:
        raise ScenarioError(path, f"{key}.{err.args[0]}", "missing required key") from None
