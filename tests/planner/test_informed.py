"""Informed search: the time bounds are admissible against the exact costs of the plans
the search finds, pruning keeps the tree's invariants and the best plan, the sampler
draws only where a cheaper plan could pass, and the search stays deterministic."""

import copy
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.informed import (
    ENTRY_ANGLE_STEP,
    ENTRY_CURVATURE_STEP,
    ENTRY_HEADING_STEP,
    ENTRY_SPEED_STEP,
    ENTRY_STEP,
    ENTRY_TRIES,
    JOINT_SHARE,
    JOINT_STEP,
    NEW_JOINT_SHARE,
    PATH_STEP,
    InformedSearch,
)
from planner.informed_bounds import TaskBounds, TimeBounds, first_admitted, time_bounds
from planner.planar import wrap_angle
from planner.primitives.speed_profile import least_run_time
from planner.psearch import PSearch
from planner.tree import Tree
from scenarios.problem import build_problem
from scenarios.schema import load_scenario

ITERATIONS = 700


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("mm_table_grasp")


def search(scenario, mode: str, informed: bool, seed: int = 0,
           iterations: int = ITERATIONS) -> tuple[PSearch, object]:
    problem, s = build_problem(scenario, seed=seed, mode=mode, max_iterations=iterations,
                               time_limit=1e9)
    planner = PSearch(problem, dataclasses.replace(s, informed=informed))
    return planner, planner.solve()


@pytest.fixture(scope="module", params=["parallel", "sequential"])
def uninformed(request, scenario):
    return search(scenario, request.param, informed=False)


def test_cost_to_come_bound_is_below_every_nodes_cost(uninformed):
    planner, result = uninformed
    bounds = time_bounds(planner.problem.start, planner.prims, planner.problem.goal)
    n = len(result.tree)
    lower = bounds.cost_to_come(result.tree.states[:n])
    assert np.all(lower <= result.tree.cost[:n] + 1e-9)
    assert lower[0] == 0.0


def test_cost_to_go_bound_is_below_the_rest_of_the_plan(uninformed):
    planner, result = uninformed
    bounds = time_bounds(planner.problem.start, planner.prims, planner.problem.goal)
    path = result.path_nodes()
    rest = result.cost - result.tree.cost[path]
    assert np.all(bounds.cost_to_go(result.tree.states[path]) <= rest + 1e-9)
    assert np.all(bounds.through(result.tree.states[path]) <= result.cost + 1e-9)
    # and not vacuous: the bound through the start is most of the plan's cost
    assert bounds.through(planner.problem.start[None])[0] > 0.6 * result.cost
    # and one state at a time (every new node asks) as for all at once
    states = result.tree.states[:len(result.tree)]
    assert [bounds.bounds_of(z) for z in states] == list(zip(
        bounds.cost_to_come(states).tolist(), bounds.cost_to_go(states).tolist(), strict=True))


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_bounds_are_admissible_on_the_humanoid(mode):
    planner, result = search(load_scenario("humanoid_remove_object"), mode, informed=False,
                             iterations=600)
    bounds = time_bounds(planner.problem.start, planner.prims, planner.problem.goal)
    n, path = len(result.tree), result.path_nodes()
    assert np.all(bounds.cost_to_come(result.tree.states[:n]) <= result.tree.cost[:n] + 1e-9)
    rest = result.cost - result.tree.cost[path]
    assert np.all(bounds.cost_to_go(result.tree.states[path]) <= rest + 1e-9)
    assert bounds.through(planner.problem.start[None])[0] > 0.9 * result.cost


def _bounds(trim: float) -> TimeBounds:
    task = TaskBounds(object_xy=(1.0, 0.0), radius=0.4, duration=3.0, trim_speed=trim)
    return TimeBounds(np.zeros(5), (3.0, 0.0), 0.05, 1.0, top_speed=0.3, accel=0.4,
                      task=task)


def test_owed_manipulation_adds_when_sequential_and_overlaps_when_parallel():
    at_goal = np.array([[3.0, 0.0, 0.0, 0.0, 0.5]])
    assert _bounds(0.0).cost_to_go(at_goal)[0] == pytest.approx(1.5)
    assert _bounds(0.29).cost_to_go(at_goal)[0] == pytest.approx(1.5)
    # 1 m to go with 1.5 s of task owed: standing still adds it, a trim speed near the
    # top speed hides most of it behind the driving
    away = np.array([[2.0, 0.0, 0.0, 0.3, 0.5]])
    drive = least_run_time(0.95, 0.3, 0.0, 0.3, 0.4)
    assert _bounds(0.0).cost_to_go(away)[0] == pytest.approx(drive + 1.5)
    parallel = _bounds(0.29).cost_to_go(away)[0]
    assert drive <= parallel < drive + 0.1
    # a state before the task must still detour by the object's disc
    before = np.array([[2.0, 1.5, 0.0, 0.0, 0.0]])
    assert _bounds(0.0).cost_to_go(before)[0] > _bounds(0.0).cost_to_go(
        before * [1, 1, 1, 1, 0] + [0, 0, 0, 0, 1])[0] + 3.0


def test_an_open_speed_is_bounded_by_distance_over_top_speed():
    z = np.array([[2.0, 0.0, 0.0, np.nan, 1.0]])
    assert _bounds(0.0).cost_to_go(z)[0] == pytest.approx(0.95 / 0.3)


class _StoredBound:
    """Bounds on the cost of a plan through each state, stored in its first coordinate."""

    def through(self, states):
        return states[:, 0]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 10**6), st.floats(0.01, 3.0), st.floats(0, 12.0),
                          st.booleans()), min_size=2, max_size=60),
       st.integers(0, 10**6))
def test_pruning_keeps_invariants_the_best_plan_and_drops_only_hopeless_nodes(ops, pick):
    tree = Tree(np.zeros(5), 1, capacity=4)
    for parent, cost, bound, rewire in ops:
        if rewire and len(tree) > 2:
            node = 1 + parent % (len(tree) - 1)
            options = [j for j in range(len(tree)) if not tree.is_ancestor(node, j)]
            tree.rewire(node, options[parent % len(options)], None, cost)
        else:
            tree.add(np.array([bound, len(tree), 0.0, 0.0, 0.0]), parent % len(tree), 0, None,
                     cost)
    goals = sorted({1 + pick % (len(tree) - 1), 1 + (pick // 7) % (len(tree) - 1)})
    for g in goals:
        tree.states[g, 0] = tree.cost[g]  # solved: the bound through it is at most its cost
    best_node = min(goals, key=lambda g: tree.cost[g])
    best = tree.cost[best_node]
    informed = InformedSearch.__new__(InformedSearch)
    informed.bounds, informed.prims = _StoredBound(), []
    informed._known_tree, informed._known = None, np.zeros(0)
    drop = informed.prunable(tree, best_node)
    n = len(tree)
    hopeless = tree.states[:n, 0] >= best - 1e-9
    assert not drop[tree.path_to(best_node)].any() and not drop[0]
    assert np.all(hopeless[drop])  # only nodes that cannot beat the best plan go
    for k in np.flatnonzero(~drop):  # a kept node's parent is kept
        assert k == 0 or not drop[tree.parent[k]]
    # and a node goes exactly when no node at or below it must stay
    must_stay = ~hopeless
    must_stay[[0, *tree.path_to(best_node)]] = True
    for k in range(n):
        below = [j for j in range(n) if tree.is_ancestor(k, j)]
        assert drop[k] == (not must_stay[below].any())
    pruned = informed.prune(tree, goals, best_node)
    if pruned is None:
        assert np.count_nonzero(drop) < 0.05 * n
        return
    new, new_goals = pruned
    new.check_invariants(atol=1e-9)  # cost = parent's + edge; one tree from the root
    assert len(new) == n - np.count_nonzero(drop)
    kept_ids = sorted(new.states[:len(new), 1].astype(int).tolist())
    assert kept_ids == sorted(np.flatnonzero(~drop).tolist())  # no dropped node is left
    order = [0]  # numbered breadth first, each node's children in their order
    for k in order:
        order.extend(c for c in tree.children[k] if not drop[c])
    assert new.states[:len(new), 1].astype(int).tolist() == order
    assert all(0 <= g < len(new) for g in new_goals)
    assert [int(new.states[g, 1]) for g in new_goals] == [g for g in goals if not drop[g]]
    assert min(new.cost[g] for g in new_goals) == pytest.approx(best, abs=1e-9)
    for k in range(1, len(new)):  # the same edges: each old cost is reproduced
        assert new.cost[k] == pytest.approx(tree.cost[int(new.states[k, 1])], abs=1e-9)
    # the bounds carried over to the new tree are those of its nodes' own states, and
    # a node added since is bounded anew
    assert np.array_equal(informed._through(new), new.states[:len(new), 0])
    new.add(np.array([bound, -1.0, 0.0, 0.0, 0.0]), 0, 0, None, cost)
    assert np.array_equal(informed._through(new), new.states[:len(new), 0])


@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_informed_search_stays_consistent_and_deterministic(scenario, mode):
    planner, result = search(scenario, mode, informed=True, seed=1)
    assert result.found
    result.tree.check_invariants(atol=1e-9)
    costs = np.array([c for _, _, c in result.cost_history])
    assert np.all(np.diff(costs) <= 1e-9)  # (a rewire's propagation may round the last)
    bounds = planner.informed.bounds
    n = len(result.tree)
    assert np.all(bounds.cost_to_come(result.tree.states[:n]) <= result.tree.cost[:n] + 1e-9)
    again = search(scenario, mode, informed=True, seed=1)[1]
    assert again.cost == result.cost and len(again.tree) == n
    assert np.array_equal(again.tree.states[:n], result.tree.states[:n])


def test_after_the_first_plan_samples_can_improve_it_and_goal_bias_stops(scenario):
    problem, s = build_problem(scenario, seed=2, max_iterations=400, time_limit=1e9)
    planner = PSearch(problem, s)
    drawn, goal_samples = [], []
    sample, goal_sample = planner._sample, problem.goal.sample

    def record(pi, p):
        out = sample(pi, p)
        if planner.goal_nodes and out is not None:
            drawn.append((pi, out, planner.best_cost))
        return out

    def record_goal(rng):
        goal_samples.append(bool(planner.goal_nodes))
        return goal_sample(rng)

    planner._sample = record
    problem.goal.sample = record_goal
    result = planner.solve()
    assert result.found and drawn and goal_samples and not any(goal_samples)
    bounds = planner.informed.bounds
    for pi, (z, exact), best in drawn:
        probe = z.copy()
        if not exact and pi == 1:
            probe[3] = np.nan  # the manipulation's samples leave the speed open
        if np.isnan(probe[4]):
            probe = np.array([probe, probe])
            probe[:, 4] = [0.0, 1.0]
        assert bounds.through(np.atleast_2d(probe)).min() < best


@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_after_the_first_plan_every_new_node_could_lie_on_a_cheaper_plan(scenario, mode):
    """ChooseParent and a primitive's completion add a node only if its cost plus the
    bound on its time to the goal beats the best plan at that moment (`_cost_cap`);
    with the cap lifted, many a node added does not."""
    hopeless = {}
    for capped in (True, False):
        problem, s = build_problem(scenario, seed=4, mode=mode, max_iterations=600,
                                   time_limit=1e9)
        planner = PSearch(problem, s)
        if not capped:
            planner._cost_cap = lambda z: math.inf
        added, local = [], planner._local_rrt_star

        def record(pi, z, exact=False, planner=planner, added=added, local=local):
            tree, best, n = planner.tree, planner.best_cost, len(planner.tree)
            local(pi, z, exact)
            if math.isfinite(best) and planner.tree is tree:  # (no prune in between)
                added.extend((tree.cost[k], tree.states[k].copy(), best)
                             for k in range(n, len(tree)))

        planner._local_rrt_star = record
        assert planner.solve().found and added
        costs, states, best = (np.array(column) for column in zip(*added, strict=True))
        hopeless[capped] = np.count_nonzero(
            costs + planner.informed.bounds.cost_to_go(states) >= best)
    assert hopeless[True] == 0 and hopeless[False] > 10


@pytest.fixture(scope="module")
def informed(scenario):
    """A search of mm_table_grasp, informed since its first plan."""
    planner, result = search(scenario, "parallel", informed=True, seed=3, iterations=400)
    assert result.found
    return planner


def test_the_cost_cap_is_the_best_cost_less_the_time_to_go_where_a_way_in_can_beat_it(
        informed):
    """`_cost_cap`: best - h_lb(z), or -inf where g_lb(z) already reaches that (the
    search then drops a steered state before Near); inf before a plan."""
    rng = np.random.default_rng(5)
    loco, best = informed.prims[0], informed.best_cost
    kinds = set()
    for _ in range(200):
        z = loco.sample(rng)
        z[4] = rng.choice([0.0, 1.0])
        come, go = informed.informed.bounds.bounds_of(z)
        cap = informed._cost_cap(z)
        assert cap == (best - go if come < best - go else -math.inf)
        kinds.add(cap == -math.inf)
    assert kinds == {True, False}
    fresh = PSearch(informed.problem, informed.settings)
    assert fresh._cost_cap(z) == math.inf


def test_a_batch_is_judged_as_its_bounds_on_each_sheet_say(informed):
    """The compiled judge of a batch against the plain rule on `through_sheets`: the
    first state with some sheet below the limit, pinned to the first such sheet unless
    all are."""
    bounds, sheets = informed.informed.bounds, np.array([0.0, 1.0])
    rng = np.random.default_rng(5)
    for b in (bounds, _bounds(0.29)):
        for _ in range(300):
            n = int(rng.integers(1, 6))
            s = np.column_stack([rng.uniform(-1, 4, n), rng.uniform(-2, 2, n),
                                 rng.uniform(-3, 3, n), rng.uniform(0, 0.3, n),
                                 rng.choice([np.nan, 0.0, 0.5, 1.0], n)])
            s[rng.random(n) < 0.3, 3] = np.nan
            below = float(rng.uniform(0.5, 1.5) * b.through_sheets(s, sheets).min())
            ok = b.through_sheets(s, sheets) < below
            rows = np.flatnonzero(ok.any(axis=1))
            want = (-1, -1) if rows.size == 0 else (
                int(rows[0]), -1 if ok[rows[0]].all() else int(np.argmax(ok[rows[0]])))
            assert first_admitted(s, sheets, below, b.lengths.bank, b.task is not None,
                                  b.terms) == want


def test_a_step_near_the_best_plan_is_a_clipped_gaussian_step_bit_for_bit(informed):
    """near_best's steps along the plan against numpy's normal and clip, drawn from
    generators of the same seed."""
    search = copy.copy(informed.informed)
    search._entries = [e[:0] for e in search._entries]  # only steps along the plan
    search._joints = [j[:0] for j in search._joints]
    ours, plain = np.random.default_rng(6), np.random.default_rng(6)
    for pi, p in enumerate(informed.prims):
        dims, (lo, hi) = list(p.space.dims), p.space.bounds.T
        along = search._along[pi]
        for _ in range(200):
            z, exact = search.near_best(pi, ours)
            want = along[plain.integers(len(along))].copy()
            want[dims] = np.clip(want[dims] + plain.normal(0.0, PATH_STEP[dims]), lo, hi)
            if 2 in dims:
                want[2] = wrap_angle(want[2])
            assert not exact and np.array_equal(z, want)
    assert ours.bit_generator.state == plain.bit_generator.state


def _plain_faster_entry(informed, entry, rng):
    """`InformedSearch._faster_entry` with each step drawn by its own numpy call."""
    m = informed._manipulation
    task, trim = m.task, informed.bounds.task.trim_speed
    mid, k = informed._best_pass()
    v = min(entry[3] + abs(rng.normal(0.0, ENTRY_SPEED_STEP)), trim)
    (ox, oy, _), (mx, my) = m.object_in_base(mid[None])[0], task.arm.mount_xy
    r = math.hypot(ox - mx, oy - my)
    a = mid[2] + math.atan2(my - oy, mx - ox)
    n = ENTRY_TRIES
    curvature = k + rng.normal(0.0, ENTRY_CURVATURE_STEP, n)
    reach = task.reach
    w = m.entries.half_window(v)
    widest = np.maximum([np.sqrt(max(reach ** 2 - w * w, 0.0)) - abs(c) * w * w / 2.0
                         for c in curvature], 1e-9)
    near = max(r + rng.normal(0.0, ENTRY_STEP), 0.0)
    turn = rng.normal(0.0, ENTRY_ANGLE_STEP, n)  # about the object, the heading with it
    z, ok = m.entries.candidates(v, 0.0, a + turn,
                                 mid[2] + turn + rng.normal(0.0, ENTRY_HEADING_STEP, n),
                                 curvature, np.minimum(near / widest, 1.0) ** 2)
    for i in np.flatnonzero(ok):
        if m.entries.first_completing(z[i:i + 1]) == 0:
            return z[i]
    return None


def test_a_faster_entry_is_the_one_its_steps_drawn_one_call_each_give(scenario):
    """`_faster_entry` draws all its Gaussian steps in one call: the same entries as
    drawing each by its own numpy call, and the generator left where that leaves it."""
    planner, result = search(scenario, "parallel", informed=True, seed=3, iterations=400)
    assert result.found
    informed = planner.informed
    entries = informed._entries[0]
    ours, plain = np.random.default_rng(5), np.random.default_rng(5)
    found = 0
    for i in range(60):
        entry = entries[i % len(entries)]
        z, want = informed._faster_entry(entry, ours), _plain_faster_entry(informed, entry,
                                                                           plain)
        assert (z is None) == (want is None)
        if z is not None:
            np.testing.assert_array_equal(z, want)
            found += 1
        assert ours.bit_generator.state == plain.bit_generator.state
    assert 0 < found < 60


def test_samples_near_the_best_plan_lie_near_it_in_each_primitives_space(scenario):
    planner, result = search(scenario, "parallel", informed=True, seed=3, iterations=400)
    assert result.found
    plan = result.to_plan(dt=0.02)
    xy = np.column_stack([plan.x, plan.y])
    rng = np.random.default_rng(0)
    sampler = copy.copy(planner.informed)
    sampler._joints = [j[:0] for j in sampler._joints]  # (moved joints: their own test)
    for pi, p in enumerate(planner.prims):
        draws = [d for d in (sampler.near_best(pi, rng) for _ in range(300))
                 if d is not None]
        drawn = np.array([z for z, exact in draws if not exact])
        entries = np.array([z for z, exact in draws if exact])
        if pi == 0:  # faster manipulation entries, on the sheet before the task
            assert len(entries) > 5 and np.all(entries[:, 4] == 0.0)
            trim = planner.informed.bounds.task.trim_speed
            slowest = planner.informed._entries[0][:, 3].min()
            assert np.all((entries[:, 3] >= slowest) & (entries[:, 3] <= trim))
            # each one placed so that the whole task completes from it
            placement = planner.prims[1].entries
            assert all(placement.first_completing(e[None]) == 0 for e in entries)
        else:
            assert len(entries) == 0
        lo, hi = p.space.bounds.T
        dims = list(p.space.dims)
        assert np.all((drawn[:, dims] >= lo) & (drawn[:, dims] <= hi))
        gap = np.min(np.hypot(*(drawn[:, None, :2] - xy[None, :, :]).transpose(2, 0, 1)),
                     axis=1)
        assert np.all(gap < 0.5) and np.median(gap) < 0.15
        if pi == 0:  # locomotion: on the plan's sheets, tau = 0 before the task, 1 after
            assert set(np.unique(drawn[:, 4])) <= {0.0, 1.0}
        else:
            assert np.all((drawn[:, 4] >= 0.0) & (drawn[:, 4] <= 1.0))


def _reference_bounds(b: TimeBounds, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of the module docstring on arrays (the straight line for every path)."""
    def length(points, to):
        return np.hypot(points[:, 0] - to[0], points[:, 1] - to[1])

    def run(d, v0, v1):
        v0, v1 = np.broadcast_to(v0, d.shape), np.broadcast_to(v1, d.shape)
        known = ~(np.isnan(v0) | np.isnan(v1))
        out = d / b.top_speed
        out[known] = [least_run_time(*row, b.top_speed, b.accel)
                      for row in zip(d[known], v0[known], v1[known], strict=True)]
        return out

    def with_task(d, v0, v1, owed):
        t = run(d, v0, v1)
        trim = b.task.trim_speed
        if trim <= 0.0:
            return t + owed
        return np.maximum(t, owed + np.maximum(d - trim * owed, 0.0) / b.top_speed)

    xy, v, tau = s[:, :2], s[:, 3], s[:, 4]
    come = length(xy, b.start[:2])
    go = np.maximum(length(xy, b.goal_xy) - b.goal_tolerance, 0.0)
    if b.task is None:
        return run(come, b.start[3], v), run(go, v, 0.0)

    def disc(points):
        return np.maximum(length(points, b.task.object_xy) - b.task.radius, 0.0)

    via_come = np.maximum(come, disc(b.start[None, :2]) + disc(xy))
    via_go = np.maximum(go, disc(xy) + np.maximum(disc(np.array([b.goal_xy]))
                                                  - b.goal_tolerance, 0.0))
    come = np.where(tau >= 1.0, via_come, come)
    go = np.where(tau <= 0.0, via_go, go)
    owed = np.maximum(b.goal_tau - tau, 0.0) * b.task.duration
    return (with_task(come, b.start[3], v, tau * b.task.duration),
            with_task(go, v, 0.0, owed))


@pytest.mark.parametrize("trim", [0.0, 0.29, None])
def test_the_compiled_bounds_are_the_formulas_bit_for_bit(trim):
    rng = np.random.default_rng(0)
    b = _bounds(trim or 0.0)
    if trim is None:  # no manipulation: a plain pose goal
        b = dataclasses.replace(b, task=None, goal_tau=0.0)
    s = np.column_stack([rng.uniform(-1, 4, 500), rng.uniform(-2, 2, 500),
                         rng.uniform(-3, 3, 500), rng.uniform(0, 0.3, 500),
                         rng.choice([0.0, 0.3, 1.0], 500)])
    s[::7, 3] = np.nan  # any speed
    come, go = _reference_bounds(b, s)
    np.testing.assert_array_equal(b.cost_to_come(s), come)
    np.testing.assert_array_equal(b.cost_to_go(s), go)
    np.testing.assert_array_equal(b.through(s), come + go)
    # a state with tau open is judged on each sheet as if tau were set to it
    sheets = np.array([0.0, 1.0])
    open_tau = s.copy()
    open_tau[::2, 4] = np.nan
    on_sheets = b.through_sheets(open_tau, sheets)
    for j, tau in enumerate(sheets):
        pinned = open_tau.copy()
        pinned[::2, 4] = tau
        np.testing.assert_array_equal(on_sheets[:, j], b.through(pinned))


def test_a_moved_joint_is_a_locomotion_joint_of_the_plan_moved_a_small_step(informed):
    """The plan's joints are its nodes between two edges of the same locomotion; a
    share JOINT_SHARE of near_best's draws is one of them (or, a share NEW_JOINT_SHARE
    of those, a state along the plan) moved by a clipped Gaussian step of JOINT_STEP,
    to be reached exactly, bit for bit against numpy."""
    tree, search = informed.tree, copy.copy(informed.informed)
    path = tree.path_to(informed._best_goal_node())
    search._record_best(tree, path[-1])
    want_joints = [tree.states[k] for k, c in zip(path[1:-1], path[2:], strict=True)
                   if tree.origin[k] == tree.origin[c] == 0]
    assert len(want_joints) and np.array_equal(search._joints[0], np.array(want_joints))
    assert len(search._joints[1]) == 0  # never the manipulation's
    search._entries = [e[:0] for e in search._entries]
    p, joints, along = informed.prims[0], search._joints[0], search._along[0]
    dims, (lo, hi) = list(p.space.dims), p.space.bounds.T
    ours, plain = np.random.default_rng(7), np.random.default_rng(7)
    moved = 0
    for _ in range(200):
        z, exact = search.near_best(0, ours)
        joint = plain.random() < JOINT_SHARE
        rows, step = (joints, JOINT_STEP) if joint else (along, PATH_STEP)
        if joint and plain.random() < NEW_JOINT_SHARE:
            rows = along
        want = rows[plain.integers(len(rows))].copy()
        want[dims] = np.clip(want[dims] + plain.normal(0.0, step[dims]), lo, hi)
        want[2] = wrap_angle(want[2])
        assert exact == joint and np.array_equal(z, want)
        moved += joint
    assert 0 < moved < 200 and ours.bit_generator.state == plain.bit_generator.state


def test_the_best_plans_states_are_its_edges_samples_whether_kept_or_sampled_anew(informed):
    """`_record_best` keeps the last best plan's edge samples for the next: the states
    it records are those a search without any kept samples records, bit for bit."""
    tree, best = informed.tree, informed._best_goal_node()
    kept = copy.copy(informed.informed)  # (`_record_best` replaces what it records)
    kept._record_best(tree, best)
    first = dict(kept._sampled)
    kept._record_best(tree, best)  # every edge's samples kept from the call before
    assert first and all(kept._sampled[k][1] is first[k][1] for k in first)
    fresh = InformedSearch(kept.bounds, kept.prims)
    fresh._record_best(tree, best)
    assert fresh._sampled.keys() == kept._sampled.keys()
    for a, b in zip(kept._along, fresh._along, strict=True):
        assert np.array_equal(a, b)
