"""The replanner's planner: attempts run in the schedule's order, each with its own seed
and within what is left of the replan's wall-clock cap, until one finds a plan; each
stops a fixed number of iterations after its first solution; a
sequential scenario stays sequential, and a refused scenario is a replan that found
nothing."""

from __future__ import annotations

import dataclasses
import types

import numpy as np
import pytest

import scenarios.replan_planner as rp
from planner.plan import Plan
from planner.tree import Tree
from scenarios.schema import ScenarioError
from sim.episodes.mm_hand_cases import table_scenario

SCENE = table_scenario(goal_x=2.6)


def fake_planner(found_on: int, calls: list):
    """A plan_scenario stand-in that finds a plan on attempt `found_on` (0-based)."""

    def plan_scenario(scenario, seed, mode, time_limit, max_iterations,
                      iterations_after_solution):
        calls.append(dict(seed=seed, mode=mode, time_limit=time_limit,
                          iterations=max_iterations, after=iterations_after_solution))
        tree = Tree(np.zeros(5), 1)
        if len(calls) - 1 == found_on:
            one = np.zeros(1)
            plan = Plan(t=one, x=one, y=one, theta=one, v=one, tau=one, primitive=["start"])
        else:
            plan = Plan.not_found()
        return plan, types.SimpleNamespace(tree=tree)

    return plan_scenario


@pytest.mark.parametrize("found_on", [0, 2, 3])
def test_attempts_follow_the_schedule_until_one_finds_a_plan(monkeypatch, found_on) -> None:
    calls: list = []
    monkeypatch.setattr(rp, "plan_scenario", fake_planner(found_on, calls))
    replanned = rp.replan_function(3)(SCENE, 1)
    assert replanned.plan.found
    assert len(calls) == found_on + 1
    after = rp.AFTER_SOLUTION
    expected = [(m, round(share * rp.REPLAN_ITERATIONS) + after, after)
                for m, share in rp.SCHEDULE]
    assert [(c["mode"], c["iterations"], c["after"]) for c in calls] == expected[:found_on + 1]
    assert len({c["seed"] for c in calls}) == len(calls)  # a fresh tree each time
    assert all(0 < c["time_limit"] <= rp.REPLAN_TIME_LIMIT for c in calls)


def test_without_a_stop_after_the_solution_an_attempt_runs_its_budget(monkeypatch) -> None:
    calls: list = []
    monkeypatch.setattr(rp, "plan_scenario", fake_planner(-1, calls))
    rp.replan_function(0, after_solution=None)(SCENE, 0)
    assert [(c["iterations"], c["after"]) for c in calls] == [
        (round(share * rp.REPLAN_ITERATIONS), None) for _, share in rp.SCHEDULE]


def test_no_attempt_finding_a_plan_is_a_replan_that_found_nothing(monkeypatch) -> None:
    calls: list = []
    monkeypatch.setattr(rp, "plan_scenario", fake_planner(-1, calls))
    assert not rp.replan_function(0)(SCENE, 0).plan.found
    assert len(calls) == len(rp.SCHEDULE)


def test_the_wall_clock_cap_covers_all_attempts(monkeypatch) -> None:
    calls: list = []
    planner = fake_planner(-1, calls)
    clock = iter(np.arange(0.0, 100.0, 1.5))  # each look at the clock: 1.5 s later
    monkeypatch.setattr(rp, "plan_scenario", planner)
    monkeypatch.setattr(rp.time, "perf_counter", lambda: float(next(clock)))
    assert not rp.replan_function(0, time_limit=4.0)(SCENE, 0).plan.found
    assert [c["time_limit"] for c in calls] == [2.5, 1.0]  # 4 s less what had gone


def test_a_sequential_scenario_replans_sequentially(monkeypatch) -> None:
    calls: list = []
    monkeypatch.setattr(rp, "plan_scenario", fake_planner(-1, calls))
    sequential = dataclasses.replace(SCENE, planner=dataclasses.replace(SCENE.planner,
                                                                        mode="sequential"))
    rp.replan_function(0)(sequential, 0)
    assert {c["mode"] for c in calls} == {"sequential"}


def test_a_refused_scenario_finds_nothing_and_warms_nothing(monkeypatch) -> None:
    def refuse(*args, **kwargs):
        raise ScenarioError("s.toml", "start", "inside an obstacle")

    monkeypatch.setattr(rp, "plan_scenario", refuse)
    replanned = rp.replan_function(0, warm_for=SCENE)(SCENE, 0)
    assert not replanned.plan.found
    assert "inside an obstacle" in replanned.refused  # the replan record says why
