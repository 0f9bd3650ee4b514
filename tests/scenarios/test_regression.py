"""Success-rate regression: each check of scenarios/regression.toml keeps its floor.

Slow (it runs the closed loop over many seeds): `make test-slow`, which CI runs.
"""

import os

import pytest

from scenarios.batch import format_table, run_batch
from scenarios.campaign import format_campaign, run_campaign
from scenarios.regression import load_campaign_checks, load_checks, load_saving_checks
from scenarios.schema import load_scenario

CHECKS = load_checks()
CAMPAIGNS = load_campaign_checks()
SAVINGS = load_saving_checks()


def test_suite_file_is_valid():
    assert all(c.min_success_rate > 0 for c in CHECKS)


@pytest.mark.slow
@pytest.mark.parametrize("check", CHECKS, ids=lambda c: f"{c.scenario}-{c.mode}")
def test_success_rate_keeps_its_floor(check):
    workers = max(1, min(2, os.cpu_count() or 1))
    table = run_batch([load_scenario(check.scenario)], seeds=range(check.seeds),
                      workers=workers, mode=check.mode, progress=False)
    print(format_table(table))
    (row,) = table["rows"]
    assert row["success_rate"] >= check.min_success_rate, (
        f"{check.scenario} [{check.mode}]: success {row['success_rate']:.0%} fell below "
        f"the floor {check.min_success_rate:.0%}; failures {row['failures']}")


def test_campaign_checks_are_valid():
    assert all(c.min_success_rate > 0 and c.seeds > 0 for c in CAMPAIGNS)


@pytest.mark.slow
@pytest.mark.parametrize("check", CAMPAIGNS,
                         ids=lambda c: f"{c.scenario}-{c.disturb}-{c.magnitude}-{c.replan}")
def test_campaign_keeps_its_floor(check):
    workers = max(1, min(2, os.cpu_count() or 1))
    table = run_campaign(load_scenario(check.scenario), check.disturb, [check.magnitude],
                         range(check.seeds), replan=check.replan, workers=workers,
                         progress=False)
    print(format_campaign(table))
    (row,) = table["rows"]
    assert row["success_rate"] >= check.min_success_rate, (
        f"{check.scenario} {check.disturb} {check.magnitude} [replan {check.replan}]: "
        f"success {row['success_rate']:.0%} fell below the floor "
        f"{check.min_success_rate:.0%}; failures {row['failures']}")


def test_saving_checks_are_valid():
    assert SAVINGS and all(0 < c.min_saving < 1 and c.seeds > 0 for c in SAVINGS)


@pytest.mark.slow
@pytest.mark.parametrize("check", SAVINGS, ids=lambda c: c.scenario)
def test_grasping_on_the_move_keeps_its_saving(check):
    workers = max(1, min(2, os.cpu_count() or 1))
    table = run_batch([load_scenario(check.scenario)], seeds=range(check.seeds),
                      workers=workers, mode="both", progress=False)
    print(format_table(table))
    rows = {row["mode"]: row for row in table["rows"]}
    assert rows["parallel"]["success_rate"] == rows["sequential"]["success_rate"] == 1.0
    par = rows["parallel"]["mean_completion_time_s"]
    seq = rows["sequential"]["mean_completion_time_s"]
    assert 1.0 - par / seq >= check.min_saving, (
        f"{check.scenario}: parallel done in {par:.2f} s against sequential {seq:.2f} s, "
        f"a saving of {1 - par / seq:.1%} below the floor {check.min_saving:.0%}")
