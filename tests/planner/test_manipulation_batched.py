"""The manipulation primitive's compiled batch paths (a whole Near set's arcs, the reach
check of many states) against plain per-candidate references, over random states."""

import math

import numpy as np
import pytest

from planner.planar import wrap_angle
from planner.primitive import SAME_STATE_TOLERANCE, Primitive
from planner.primitives.arc import arc_end, arc_states
from planner.primitives.manipulation_connections import reproduces
from planner.primitives.manipulation_entries import completion_runs, completion_samples
from planner.state import TAU, THETA, V, X, Y
from scenarios.problem import build_problem
from scenarios.schema import load_scenario


@pytest.fixture(scope="module", params=["parallel", "sequential"])
def manip(request):
    return build_problem(load_scenario("mm_table_grasp"), mode=request.param)[0].primitives[1]


def reference_connection(m, z_from, z_to):
    """The exact arc onto z_to, one pair in plain floats (v, curvature, duration, rate)."""
    x0, y0, th0, v, tau0 = z_from.tolist()
    x1, y1, _, _, tau1 = z_to.tolist()
    progress = tau1 - tau0
    if progress < 1e-9 or tau1 > 1.0 or v > m._fastest:
        return None
    d = math.hypot(x1 - x0, y1 - y0)
    if v <= 1e-9:
        return None if d > 1e-9 else (0.0, 0.0, progress / m._rate, m._rate)
    if d < 1e-9:
        return None
    alpha = wrap_angle(math.atan2(y1 - y0, x1 - x0) - th0)
    k = 2.0 * math.sin(alpha) / d
    if abs(k) > min(m.task.max_turn_rate / v, 1.0 / m.task.min_turn_radius):
        return None
    arc = d * (alpha / math.sin(alpha)) if abs(alpha) > 1e-9 else d
    duration = arc / v
    if progress / duration > m._rate * (1 + 1e-9):
        return None
    return v, k, duration, progress / duration


def random_pairs(m, rng, n):
    """Starts around the object, some standing, some too fast, and ends mostly on arcs
    from them (reachable or a little too tight, tau a little too fast or not) or
    anywhere."""
    ox, oy, _ = m.task.object_position
    cap = m.task.max_base_speed
    starts = np.c_[ox + rng.uniform(-0.6, 0.6, n), oy + rng.uniform(-0.6, 0.6, n),
                   rng.uniform(-math.pi, math.pi, n),
                   rng.choice([0.0, 0.5 * cap, cap, 1.2 * cap], n) * rng.random(n) ** 0.2,
                   rng.uniform(0, 1, n) * (rng.random(n) < 0.7)]
    ends = starts.copy()
    for i in range(n):
        v = starts[i, V]
        k = rng.uniform(-1.3, 1.3) * min(m.task.max_turn_rate / max(v, 1e-9),
                                         1 / m.task.min_turn_radius)
        t = rng.uniform(0.0, 3.0)
        ends[i, :THETA + 1] = arc_end(starts[i], v, k, t)
        ends[i, TAU] = starts[i, TAU] + rng.uniform(-0.1, 1.3) * m._rate * t
    anywhere = rng.random(n) < 0.2
    ends[anywhere, X] += rng.normal(0, 0.3, anywhere.sum())
    ends[anywhere, Y] += rng.normal(0, 0.3, anywhere.sum())
    ends[:, TAU] = np.clip(ends[:, TAU], 0.0, 1.05)
    return starts, ends


def test_compiled_arcs_are_the_plain_arcs_bit_for_bit(manip):
    rng = np.random.default_rng(3)
    starts, ends = random_pairs(manip, rng, 3000)
    arcs = manip._connections(starts, ends)
    found = 0
    for z_from, z_to, arc in zip(starts, ends, arcs, strict=True):
        expected = reference_connection(manip, z_from, z_to)
        if expected is None:
            assert np.isnan(arc).all()
        else:
            found += 1
            assert tuple(arc.tolist()) == expected
    assert found >= 100
    # one start against many ends and many starts against one end broadcast alike
    np.testing.assert_array_equal(manip._connections(starts[:1], ends[:50]),
                                  manip._connections(starts[:1].repeat(50, 0), ends[:50]))
    np.testing.assert_array_equal(manip._connections(starts[:50], ends[:1]),
                                  manip._connections(starts[:50], ends[:1].repeat(50, 0)))



def test_connection_edges_end_on_the_arc_and_reproduce_as_same_state_says(manip):
    """A connection's edge ends where its arc does (`arc_end`, wrapped), at the end's
    tau and, when the base moves, exactly at its position; `reproduces` is `same_state`
    of that end, compiled."""
    rng = np.random.default_rng(4)
    starts, ends = random_pairs(manip, rng, 3000)
    reproduced = 0
    for z_from, z_to in zip(starts, ends, strict=True):
        arc = manip._connection(z_from, z_to)
        if arc is None:
            continue
        v, k, duration, _ = arc
        edge = manip.connect(z_from, z_to)
        x, y, theta = arc_end(z_from, v, k, duration)
        if v > 1e-9:
            x, y = z_to[X], z_to[Y]
        np.testing.assert_array_equal(edge.end, [x, y, wrap_angle(theta), v, z_to[TAU]])
        for end in (z_to, edge.end):
            same = manip.same_state(edge.end, end)
            assert reproduces(z_from, v, k, duration, end, SAME_STATE_TOLERANCE) == same
            reproduced += same
    assert reproduced >= 100

def same_edges(a, b):
    assert (a is None) == (b is None)
    if a is not None:
        assert (a.cost, a.duration, a.v, a.curvature, a.tau_rate) \
            == (b.cost, b.duration, b.v, b.curvature, b.tau_rate)
        np.testing.assert_array_equal(a.start, b.start)
        np.testing.assert_array_equal(a.end, b.end)


def test_batched_choose_parent_and_rewire_match_asking_each_candidate(manip):
    """ChooseParent and Rewire with every pair's arc from one compiled call pick the same
    parent and build the same edges as `Primitive`'s defaults, which ask each candidate
    in turn (`connect_options`)."""
    rng = np.random.default_rng(11)
    starts, ends = random_pairs(manip, rng, 400)
    found = 0
    for first in range(0, 400, 5):
        # candidates: the start of an arc onto z_to at other progress (with other costs,
        # so that each one found lowers the bar for the rest) among random others
        z_to = ends[first]
        variants = np.repeat(starts[first:first + 1], 8, axis=0)
        variants[:, TAU] += rng.uniform(-0.2, 1.0, 8) * (z_to[TAU] - variants[:, TAU])
        states = np.concatenate([starts, variants])
        costs = rng.uniform(0.0, 2.0 * manip.task.duration, len(states))
        candidates = rng.permutation(np.r_[rng.integers(0, 400, 20), 400 + np.arange(8)])
        names = np.array(["locomotion", None, "manipulation"], dtype=object)

        def after(ids, names=names):
            return names[ids % 3]

        for bar in (math.inf, float(np.median(costs[candidates])) + manip.task.duration):
            fast = manip.choose_parent(z_to, states, costs, candidates, after, bar)
            slow = Primitive.choose_parent(manip, z_to, states, costs, candidates, after, bar)
            assert (fast is None) == (slow is None)
            if fast is not None:
                found += 1
                assert fast[0] == slow[0]
                same_edges(fast[1], slow[1])
    assert found >= 10, found
    budgets = rng.uniform(0.0, 2.0 * manip.task.duration, len(ends))
    kept = 0
    for k in range(0, 400, 2):
        # ends reached from starts[k] exactly (so that same_state holds) among the rest
        near = ends.copy()
        edge = manip.connect(starts[k], ends[k])
        if edge is not None:
            near[k] = edge.end
        fast = manip.valid_connections(starts[k], near, budgets, "locomotion")
        slow = Primitive.valid_connections(manip, starts[k], near, budgets, "locomotion")
        for a, b in zip(fast, slow, strict=True):
            same_edges(a, b)
            kept += a is not None
    assert kept >= 10


def test_batched_rewiring_matches_the_default(manip):
    """Rewire with the bounds and arcs of a whole Near set from one compiled call picks
    the same improving ends with an edge (the rest Rewire skips) and builds the same
    edges as `Primitive.rewiring`, which bounds them with `cost_many` and asks
    `valid_connections`; and `cost_many` is tau's progress at the full rate."""
    rng = np.random.default_rng(12)
    starts, ends = random_pairs(manip, rng, 400)
    kept = improved = 0
    for k in range(0, 400, 4):
        near = ends.copy()
        edge = manip.connect(starts[k], ends[k])
        if edge is not None:
            near[k] = edge.end  # one end reached exactly (so that same_state holds)
        states = np.concatenate([near, starts[k:k + 1]])
        costs = rng.uniform(0.0, 3.0 * manip.task.duration, len(states))
        candidates = rng.permutation(np.r_[rng.integers(0, 400, 20), k])
        for cost_from in (0.0, float(costs[-1])):
            fast = manip.rewiring(starts[k], cost_from, states, costs, candidates, None)
            slow = Primitive.rewiring(manip, starts[k], cost_from, states, costs, candidates,
                                      None)
            with_edge = [e is not None for e in slow[1]]
            np.testing.assert_array_equal(fast[0], slow[0][with_edge])
            assert fast[0].dtype == slow[0].dtype
            for a, b in zip(fast[1], [e for e in slow[1] if e is not None], strict=True):
                same_edges(a, b)
            kept += fast[0].size
            improved += slow[0].size
    assert kept >= 10 and improved > kept
    for a, b in ((starts, ends[:1]), (starts[:1], ends), (starts, ends)):
        want = np.maximum(b[:, TAU] - a[:, TAU], 0.0) / manip.task.rate
        np.testing.assert_array_equal(manip.cost_many(a, b), want)


def reference_arm_reaches_each(m, states, group, n):
    """`_arm_reaches_each` in plain numpy: every check on every engaged state."""
    ok = np.ones(n, dtype=bool)
    for i in np.flatnonzero(states[:, TAU] >= m.task.engage_tau):
        x, y, th = states[i, :THETA + 1]
        c, s = math.cos(th), math.sin(th)
        dx, dy = m._obj[0] - x, m._obj[1] - y
        local = np.array([c * dx + s * dy, -s * dx + c * dy, m._obj[2]])
        mx, my = m.task.arm.mount_xy
        mount = np.array([[x + c * mx - s * my, y + s * mx + c * my]])
        ok[group[i]] &= bool(
            math.hypot(local[0] - mx, local[1] - my) <= m._reach
            and m.task.arm.reachable(local[None])[0]
            and m._arm_world.segments_free(mount, m._obj[None, :2])[0])
    return ok


def test_compiled_reach_check_matches_checking_each_state(manip):
    reach_check_matches_checking_each_state(manip)


def test_compiled_reach_check_of_both_humanoid_arms_matches_checking_each_state():
    """The same with the humanoid's two arms (`two_arms_reach`, the grids' cells)."""
    humanoid = build_problem(load_scenario("humanoid_remove_object"))[0].primitives[1]
    reach_check_matches_checking_each_state(humanoid)


def reach_check_matches_checking_each_state(manip):
    rng = np.random.default_rng(5)
    ox, oy, _ = manip.task.object_position
    n_edges = 300
    group = np.sort(rng.integers(0, n_edges, 3000))
    # each edge's states near one pose, whose distance from the object decides the most
    r, a = rng.uniform(0.0, 0.7, n_edges)[group], rng.uniform(-math.pi, math.pi, n_edges)[group]
    states = np.c_[ox + r * np.cos(a), oy + r * np.sin(a),
                   rng.uniform(-math.pi, math.pi, n_edges)[group], np.zeros(group.size),
                   rng.uniform(0.0, 1.0, group.size)]
    states[:, :THETA + 1] += rng.normal(0.0, 0.01, (group.size, 3))
    ok = manip._arm_reaches_each(states, group, n_edges)
    np.testing.assert_array_equal(ok, reference_arm_reaches_each(manip, states, group, n_edges))
    assert 10 <= ok.sum() <= n_edges - 10, ok.sum()
    assert manip._arm_reaches_each(states[:0], group[:0], 4).all()


def test_rewire_builds_no_edge_onto_another_speed_and_keeps_the_rest(manip):
    """Rewire leaves out the ends at another speed than z_from's (the arc keeps it):
    the same edges as judging every built edge by `same_state`."""
    rng = np.random.default_rng(5)
    starts, ends = random_pairs(manip, rng, 200)
    kept = 0
    for k in range(len(starts)):
        near = np.repeat(ends[k:k + 1], 3, axis=0)
        near[1, V] += 5e-7  # within same_state's tolerance
        near[2, V] += 1e-3
        budgets = np.full(3, 2.0 * manip.task.duration)
        fast = manip.valid_connections(starts[k], near, budgets, "locomotion")
        slow = Primitive.valid_connections(manip, starts[k], near, budgets, "locomotion")
        assert fast[2] is None
        for a, b in zip(fast, slow, strict=True):
            assert (a is None) == (b is None)
            if a is not None:
                same_edges(a, b)
                kept += 1
    assert kept >= 20


def random_arcs(m, rng, n):
    """Arc edges from random starts: moving and standing, straight and bending, tau
    rising past 1 on some."""
    starts, _ = random_pairs(m, rng, n)
    k = np.where(rng.random(n) < 0.3, 0.0, rng.uniform(-3.0, 3.0, n))
    duration = rng.uniform(0.0, 3.0, n) * (rng.random(n) < 0.95)
    return [m._edge(z, z[V], float(k[i]), float(duration[i]), rng.uniform(0.1, 0.5))
            for i, z in enumerate(starts)]


def test_compiled_arc_samples_and_chords_are_the_plain_arcs_bit_for_bit(manip):
    """The compiled samples Unfeasible checks are `ArcEdge.sample` at linspace, and the
    compiled chords the numpy arcs at linspace, bit for bit."""
    rng = np.random.default_rng(5)
    for edge in random_arcs(manip, rng, 400):
        for n in (2, 3, int(rng.integers(4, 60))):
            np.testing.assert_array_equal(edge.sample_evenly(n),
                                          edge.sample(np.linspace(0.0, edge.duration, n)))
        chords, sagitta = edge.geometry()
        t = np.linspace(0.0, edge.duration, len(chords)) if len(chords) > 1 else np.zeros(1)
        plain = arc_states(edge.start[None], edge.v, edge.curvature, 0.0, t)[:, :THETA]
        np.testing.assert_array_equal(chords, plain)
        if edge.v * edge.duration > 0 and abs(edge.curvature) > 1e-12:
            assert 0.0 < sagitta <= manip.max_sagitta * (1 + 1e-9)
        else:
            assert sagitta == 0.0 and len(chords) == (2 if edge.v * edge.duration > 0 else 1)


def reference_sample(m, rng, tries=50):
    """`Manipulation.sample` drawing its tries one by one."""
    z = np.zeros(5)
    radius = m._reach + math.hypot(*m.task.arm.mount_xy)
    for _ in range(tries):
        r = radius * math.sqrt(rng.random())
        a = rng.uniform(-math.pi, math.pi)
        z[X], z[Y] = m._obj[0] + r * math.cos(a), m._obj[1] + r * math.sin(a)
        if m.space.world.points_free(z[None, :2])[0]:
            break
    z[TAU] = 1.0 if rng.random() < 0.3 else rng.uniform(0.0, 1.0)
    return z


@pytest.mark.parametrize("tries", [1, 3, 50])
def test_sample_in_one_round_is_drawing_each_try_in_turn(manip, tries):
    """The compiled rejection round gives the same samples and leaves the random stream
    where drawing try after try would (some rounds find no free point at all)."""
    rng, ref = np.random.default_rng(8), np.random.default_rng(8)
    for _ in range(300):
        np.testing.assert_array_equal(manip.sample(rng, tries), reference_sample(manip, ref,
                                                                                 tries))
    assert rng.random() == ref.random()


def test_completion_runs_in_one_call_are_the_connections_onto_the_targets(manip):
    """The fused completion kernel gives bit for bit what asking for the completion
    targets, the connections onto them and the samples along them in turn gives."""
    rng = np.random.default_rng(12)
    starts, _ = random_pairs(manip, rng, 300)
    for n in (0, 1, 4, 300):
        entries = np.ascontiguousarray(starts[:n])
        arcs = manip._connections(entries, manip._completion_targets(entries))
        samples, edge = completion_samples(entries, arcs, manip.check_step)
        fused = completion_runs(entries, *manip.completion_constants, *manip._arc_constants,
                                manip.check_step)
        for a, b in zip(fused, (arcs, samples, edge), strict=True):
            np.testing.assert_array_equal(a, b)
