"""P-Search* end to end on the bundled grasp scenario: found, consistent, anytime,
deterministic, and the executed plan respects what the primitives promise."""

import numpy as np
import pytest

from planner.plan import Plan
from planner.psearch import PSearch
from planner.state import TAU
from scenarios.problem import CLEARANCE, build_problem, plan_scenario
from scenarios.schema import load_scenario

ITERATIONS = 1500
#: the tests compare trees grown by iterations; no time limit may cut one on a loaded machine
NO_CLOCK = 1e9


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("mm_table_grasp")


@pytest.fixture(scope="module")
def solved(scenario):
    return plan_scenario(scenario, seed=0, max_iterations=ITERATIONS, time_limit=NO_CLOCK)


def test_plan_is_found_and_improves_with_iterations(solved):
    plan, result = solved
    assert plan.found and result.stopped_by == "iterations"
    costs = [row[2] for row in plan.cost_history]
    assert costs == sorted(costs, reverse=True)
    assert costs[-1] < costs[0]  # anytime: later solutions are cheaper
    assert abs(plan.duration - plan.cost) < 1e-6  # cost is time


def test_tree_invariants_hold_after_rewiring(solved):
    _, result = solved
    result.tree.check_invariants(atol=1e-6)


def test_plan_respects_the_primitives(scenario, solved):
    plan, result = solved
    problem, _ = build_problem(scenario)
    loco, manip = problem.primitives
    assert np.all(np.diff(plan.t) > 0)
    assert np.all(np.diff(plan.tau) >= -1e-12) and plan.tau[0] == 0.0 and plan.tau[-1] == 1.0
    assert np.all(plan.v <= loco.limits.max_speed + 1e-9)
    manipulating = np.array([p == "manipulation" for p in plan.primitive])
    assert manipulating.any()
    assert np.all(plan.v[manipulating] <= manip.task.max_base_speed + 1e-9)
    z = np.stack([plan.x, plan.y, plan.theta, plan.v, plan.tau], axis=1)
    engaged = z[(z[:, TAU] >= manip.task.engage_tau) & manipulating]
    assert manip.task.arm.reachable(manip.object_in_base(engaged)).all()
    world = loco.space.world
    assert world.radius == pytest.approx(0.17 + CLEARANCE)
    assert world.points_free(z[:, :2]).all()
    goal = scenario.goal
    assert np.hypot(plan.x[-1] - goal.x, plan.y[-1] - goal.y) <= goal.tolerance
    assert plan.v[-1] == pytest.approx(0.0, abs=1e-9)


def test_same_seed_same_plan(scenario, solved):
    plan, result = solved
    again, result_again = plan_scenario(scenario, seed=0, max_iterations=ITERATIONS,
                                        time_limit=NO_CLOCK)
    n = len(result.tree)
    assert len(result_again.tree) == n
    assert np.array_equal(result.tree.states[:n], result_again.tree.states[:n])
    assert np.array_equal(result.tree.parent[:n], result_again.tree.parent[:n])
    assert np.array_equal(plan.x, again.x) and np.array_equal(plan.tau, again.tau)
    assert plan.cost == again.cost
    _, other = plan_scenario(scenario, seed=1, max_iterations=200)
    m = min(len(other.tree), n)
    assert not np.array_equal(other.tree.states[:m], result.tree.states[:m])


def test_plan_json_round_trip(solved, tmp_path):
    plan, _ = solved
    path = tmp_path / "plan.json"
    path.write_text(plan.to_json())
    back = Plan.load(path)
    assert back.primitive == plan.primitive and back.cost == plan.cost
    assert np.allclose(back.x, plan.x) and np.allclose(back.tau, plan.tau)
    ref = back.at(plan.t[len(plan) // 2] + 0.01)
    assert plan.t[0] <= ref.t <= plan.t[-1]


def test_no_plan_when_the_goal_is_walled_off(scenario):
    from dataclasses import replace

    from scenarios.schema import Box

    wall = Box((2.6, -1.0), (2.7, 1.5), 0.5)  # splits the room in two
    blocked = replace(scenario, obstacles=(*scenario.obstacles, wall))
    plan, _ = plan_scenario(blocked, seed=0, max_iterations=200)
    assert not plan.found and len(plan) == 0


def test_sequential_mode_manipulates_only_standing_still(scenario):
    plan, _ = plan_scenario(scenario, seed=2, mode="sequential", max_iterations=ITERATIONS)
    assert plan.found and plan.mode == "sequential"
    manipulating = np.array([p == "manipulation" for p in plan.primitive])
    assert manipulating.any() and np.all(plan.v[manipulating] == 0.0)


@pytest.mark.slow
def test_parallel_plans_are_faster_than_sequential(scenario):
    """Fig. 2 of the paper: grasping while driving saves time. Compared over seeds, since
    a single RRT* run is noisy."""
    costs = {}
    for mode in ("parallel", "sequential"):
        costs[mode] = [plan_scenario(scenario, seed=s, mode=mode, max_iterations=2000,
                                      time_limit=NO_CLOCK)[0].cost
                       for s in range(3)]
    assert all(np.isfinite(c) for cs in costs.values() for c in cs)
    assert np.mean(costs["parallel"]) < np.mean(costs["sequential"])


def test_a_search_told_to_stop_after_its_first_solution_stops_that_many_iterations_later(
        scenario, solved):
    full, _ = solved
    first = full.cost_history[0][1]  # the iteration of the first solution
    for after in (0, 25):
        plan, result = plan_scenario(scenario, seed=0, max_iterations=ITERATIONS,
                                     time_limit=NO_CLOCK, iterations_after_solution=after)
        assert result.stopped_by == "after_solution" and plan.stopped_by == "after_solution"
        assert result.iterations == first + after
        # the same search as the full one up to there: its costs are the full one's
        cut = [c for c in full.cost_history[:-1] if c[1] <= first + after]
        assert [c[1:] for c in plan.cost_history[:-1]] == [c[1:] for c in cut]
        assert full.cost <= plan.cost <= full.cost_history[0][2]
    # a budget that runs out first ends the search as before
    plan, result = plan_scenario(scenario, seed=0, max_iterations=first + 3,
                                 time_limit=NO_CLOCK, iterations_after_solution=10)
    assert result.stopped_by == "iterations" and result.iterations == first + 3


def test_a_time_limit_that_cuts_the_search_is_reported(scenario, capsys):
    plan, result = plan_scenario(scenario, seed=0, max_iterations=100_000, time_limit=0.05)
    assert result.stopped_by == "time_limit" and plan.stopped_by == "time_limit"
    assert plan.summary()["stopped_by"] == "time_limit"
    assert Plan.from_dict(plan.to_dict()).stopped_by == "time_limit"
    assert "time limit" in capsys.readouterr().err



def test_an_exact_sample_has_the_best_plans_nodes_among_its_near_candidates(scenario):
    """The plan's nodes on the sample's sheet join its Near set, after it, once each."""
    problem, settings = build_problem(scenario, seed=0, max_iterations=300, time_limit=NO_CLOCK)
    planner = PSearch(problem, settings)
    result = planner.solve()
    tree = result.tree
    assert result.found and planner.plan_nodes.tolist() == result.path_nodes()
    for k in planner.plan_nodes[1:].tolist():
        z = tree.states[k].copy()
        near = np.array([0, k], dtype=np.int64)
        got = planner._with_plan_nodes(0, near, z)  # (locomotion)
        admitted = [j for j in planner.plan_nodes.tolist() if tree.states[j, TAU] == z[TAU]]
        assert got[:2].tolist() == near.tolist() and len(set(got.tolist())) == got.size
        assert set(got.tolist()) == set(near.tolist()) | set(admitted)


class _PlainGoalConnections(PSearch):
    """`_try_edge` as it reads without its budget: connect's edge, its cost judged after
    it is built."""

    def _try_edge(self, node, qi, target, best=None):
        tree, q = self.tree, self.prims[qi]
        edge = None if target is None else q.connect(tree.states[node], target)
        if edge is None or best is not None and tree.cost[node] + edge.cost >= best:
            return None
        if not q.valid(edge, self._origin_names(node)):
            return None
        return tree.add(edge.end, node, qi, edge, edge.cost)


def test_goal_connections_under_the_best_plans_cost_grow_the_same_tree(scenario):
    """A goal connection is asked for only under the best plan's cost (none dearer is
    built): the tree, the goal nodes and the cost history are those of building every
    one and judging it after."""
    problem, settings = build_problem(scenario, seed=0, max_iterations=600, time_limit=NO_CLOCK)
    fast, plain = PSearch(problem, settings), _PlainGoalConnections(problem, settings)
    a, b = fast.solve(), plain.solve()
    n = len(a.tree)
    assert a.found and len(b.tree) == n and len(a.cost_history) > 2
    assert np.array_equal(a.tree.states[:n], b.tree.states[:n])
    assert np.array_equal(a.tree.parent[:n], b.tree.parent[:n])
    assert fast.goal_nodes == plain.goal_nodes
    assert [c for _, _, c in a.cost_history] == [c for _, _, c in b.cost_history]
