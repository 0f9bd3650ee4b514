"""Locomotion steering against the integrated unicycle dynamics, and its limits."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.state import TAU

pose = st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-3.1, 3.1), st.floats(0, 0.3))


def integrate(z0: np.ndarray, controls, dt: float) -> np.ndarray:
    """Midpoint integration of x' = v cos(th), y' = v sin(th), th' = omega."""
    x = z0[:3].copy()
    for v, omega in controls:
        th = x[2] + omega * dt / 2
        x += dt * np.array([v * np.cos(th), v * np.sin(th), omega])
    return x


@settings(max_examples=40, deadline=None)
@given(pose, pose)
def test_connect_is_reproduced_by_integrating_its_controls(locomotion, a, b):
    z0, z1 = np.array([*a, 0.0]), np.array([*b, 0.0])
    edge = locomotion.connect(z0, z1)
    if edge is None:
        return  # e.g. too fast to brake in the distance: refused, never faked
    dt = 2e-3
    n = int(edge.duration / dt)
    times = (np.arange(n) + 0.5) * dt
    end = integrate(z0, edge.controls(times), dt)
    rest = edge.duration - n * dt
    end = integrate(np.r_[end, 0, 0], edge.controls(np.array([edge.duration])), rest) \
        if rest > 0 else end
    assert np.hypot(*(end[:2] - z1[:2])) < 5e-3
    assert abs((end[2] - z1[2] + np.pi) % (2 * np.pi) - np.pi) < 5e-3
    sampled = edge.sample(np.array([0.0, edge.duration]))
    assert np.allclose(sampled[0, :4], z0[:4], atol=1e-6)
    assert np.allclose(sampled[1, :2], z1[:2], atol=1e-5)
    assert abs(sampled[1, 3] - z1[3]) < 1e-6


@settings(max_examples=40, deadline=None)
@given(pose, pose)
def test_edges_respect_speed_turn_rate_and_acceleration(locomotion, limits, a, b):
    edge = locomotion.steer(np.array([*a, 0.0]), np.array([*b, 0.0]))
    if edge is None or edge.duration == 0:
        return
    t = np.linspace(0, edge.duration, 2001)
    u = edge.controls(t)
    assert np.all(u[:, 0] >= -1e-9) and np.all(u[:, 0] <= limits.max_speed + 1e-9)
    assert np.all(np.abs(u[:, 1]) <= limits.max_turn_rate + 1e-6)
    dv = np.abs(np.diff(u[:, 0])) / (t[1] - t[0])
    assert np.all(dv <= limits.max_accel + 1e-6)
    assert edge.cost == edge.duration


def test_steer_stops_at_the_steering_range(locomotion):
    edge = locomotion.steer(np.zeros(5), np.array([4.0, 0.0, 0.0, 0.0, 0.0]))
    assert abs(np.hypot(*edge.end[:2]) - locomotion.max_length) < 1e-6
    assert edge.end[TAU] == 0.0


def test_locomotion_keeps_tau(locomotion):
    a = np.array([0.0, 0.0, 0.0, 0.0, 1.0])
    assert locomotion.connect(a, np.array([1.0, 0.0, 0.0, 0.0, 0.0])) is None
    assert locomotion.connect(a, np.array([1.0, 0.0, 0.0, 0.0, 1.0])).end[TAU] == 1.0


def test_one_state_is_a_member_as_its_row_is(open_world, limits):
    from tests_support import locomotion_space

    from planner.primitives.unicycle import UnicycleLocomotion

    walker = UnicycleLocomotion(locomotion_space(open_world), limits, sheets=(0.0, 1.0))
    rows = np.zeros((6, 5))
    rows[:, TAU] = [0.0, -0.0, 0.5, 1.0, np.nan, 1.0 + 1e-12]
    many = walker.members(rows, np.zeros(6, dtype=int))
    np.testing.assert_array_equal(many, [True, True, False, True, False, False])
    for row, inside in zip(rows, many, strict=True):
        one = walker.members(row, np.zeros(1, dtype=int))
        assert one.dtype == bool and one.tolist() == [inside]


def test_lower_bound_never_exceeds_the_true_time(locomotion):
    rng = np.random.default_rng(3)
    for _ in range(50):
        a = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-3, 3), rng.uniform(0, 0.3), 0]
        b = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-3, 3), rng.uniform(0, 0.3), 0]
        edge = locomotion.connect(a, b)
        if edge is not None:
            assert locomotion.cost_many(a[None], b[None])[0] <= edge.cost + 1e-9


@settings(max_examples=40, deadline=None)
@given(pose, pose)
def test_turns_on_the_spot_reproduce_their_controls(open_world, limits, a, b):
    from tests_support import locomotion_space

    from planner.primitives.unicycle import PointTurnEdge, UnicycleLocomotion

    walker = UnicycleLocomotion(locomotion_space(open_world), limits, turn_in_place=True)
    z0, z1 = np.array([*a[:3], 0.0, 0.0]), np.array([*b[:3], 0.0, 0.0])
    edges = [e for e in walker.connect_options(z0, z1) if isinstance(e, PointTurnEdge)]
    for edge in edges:
        dt = 1e-3
        n = int(edge.duration / dt)
        end = integrate(z0, edge.controls((np.arange(n) + 0.5) * dt), dt)
        assert np.hypot(*(end[:2] - z1[:2])) < 5e-3
        assert abs((end[2] - z1[2] + np.pi) % (2 * np.pi) - np.pi) < 5e-3
        u = edge.controls(np.linspace(0, edge.duration, 500))
        assert np.all(np.abs(u[:, 1]) <= limits.max_turn_rate + 1e-9)
        assert np.all((u[:, 1] == 0) | (u[:, 0] == 0))  # it turns standing, or drives


def test_turning_on_the_spot_beats_a_loop_when_facing_away(open_world, limits):
    from tests_support import locomotion_space

    from planner.primitives.unicycle import PointTurnEdge, UnicycleLocomotion

    walker = UnicycleLocomotion(locomotion_space(open_world), limits, turn_in_place=True)
    edge = walker.connect(np.array([0.0, 0, np.pi, 0, 0]), np.array([0.5, 0, 0.0, 0, 0]))
    assert isinstance(edge, PointTurnEdge) and abs(edge.turn1) == pytest.approx(np.pi)


def test_batched_connection_costs_are_the_fastest_option(locomotion, open_world, limits):
    """The compiled Near-set bound: never above any exact connection, equal to the
    fastest one, and inf exactly where no connection exists."""
    from tests_support import locomotion_space

    from planner.primitives.unicycle import UnicycleLocomotion

    walker = UnicycleLocomotion(locomotion_space(open_world), limits, turn_in_place=True)
    rng = np.random.default_rng(5)
    starts = np.c_[rng.uniform(-1, 1, (60, 2)), rng.uniform(-3, 3, 60),
                   rng.uniform(0, 0.3, 60) * (rng.random(60) < 0.7), np.zeros(60)]
    end = np.array([0.3, -0.2, 1.0, 0.1, 0.0])
    for primitive in (locomotion, walker):
        costs = primitive.connect_costs(starts, end[None, :])
        for z0, bound in zip(starts, costs, strict=True):
            options = [e.cost for e in primitive.connect_options(z0, end)]
            if not options:
                assert bound == np.inf or primitive is walker
                continue
            assert bound <= min(options) + 1e-9
            if primitive is locomotion:
                assert bound == pytest.approx(min(options), abs=1e-9)


def test_connection_cost_budgets_keep_every_cost_that_can_win(locomotion):
    """With a budget per pair, costs below it are the exact ones; the rest reach it."""
    rng = np.random.default_rng(11)
    starts = np.c_[rng.uniform(-1, 1, (80, 2)), rng.uniform(-3, 3, 80),
                   rng.uniform(0, 0.3, 80), np.zeros(80)]
    end = np.array([0.3, -0.2, 1.0, 0.1, 0.0])
    exact = locomotion.connect_costs(starts, end[None, :])
    budgets = rng.uniform(-1.0, 8.0, 80)
    cut = locomotion.connect_costs(starts, end[None, :], budgets)
    wins = exact < budgets
    assert wins.any() and (~wins).any()
    np.testing.assert_array_equal(cut[wins], exact[wins])
    assert np.all(cut[~wins] >= budgets[~wins])


@pytest.mark.parametrize("turn_in_place", [False, True])
def test_compiled_connection_choice_matches_trying_every_built_edge(limits, turn_in_place):
    """The compiled ChooseParent and Rewire choices (options ranked, timed and swept
    without building edges) against the slow truth: build each option's edge in turn
    and check it as the search would (`Primitive`'s own loop), among obstacles."""
    from tests_support import locomotion_space

    from planner.collision import DiscWorld
    from planner.primitive import Primitive
    from planner.primitives.unicycle import PointTurnEdge, UnicycleLocomotion

    world = DiscWorld((-1.5, 1.5, -1.5, 1.5), np.array([[-0.2, -0.6, 0.1, 0.4],
                                                        [0.5, 0.2, 0.8, 0.5]]), 0.15)
    walker = UnicycleLocomotion(locomotion_space(world), limits, turn_in_place=turn_in_place)
    rng = np.random.default_rng(7)
    n = 150
    starts = np.c_[rng.uniform(-1.4, 1.4, (n, 2)), rng.uniform(-3, 3, n),
                   rng.uniform(0, 0.3, n) * (rng.random(n) < 0.6), np.zeros(n)]
    starts = starts[world.points_free(starts[:, :2])]
    budgets = rng.uniform(2.0, 25.0, len(starts))
    after = [None] * len(starts)
    chosen = 0
    # arriving at speed, and stopped (where a turn on the spot can be the option taken)
    for end, first in [(np.array([0.3, -0.9, 1.0, v, 0.0]), first) for v in (0.1, 0.0)
                       for first in range(0, len(starts), 10)]:
        fast = walker.first_valid_connection(starts[first:], end, budgets[first:], after)
        slow = Primitive.first_valid_connection(walker, starts[first:], end, budgets[first:],
                                                after)
        assert (fast is None) == (slow is None)
        if fast is not None:
            chosen += 1
            assert fast[0] == slow[0] and type(fast[1]) is type(slow[1])
            assert fast[1].cost == slow[1].cost
            np.testing.assert_array_equal(fast[1].end, slow[1].end)
            np.testing.assert_array_equal(fast[1].geometry()[0], slow[1].geometry()[0])
    fast = walker.valid_connections(end, starts, budgets, None)  # from the stopped end
    slow = Primitive.valid_connections(walker, end, starts, budgets, None)
    found = [(a is None, b is None) for a, b in zip(fast, slow, strict=True)]
    assert all(x == y for x, y in found) and sum(not x for x, _ in found) >= 5
    for a, b in zip(fast, slow, strict=True):
        if a is not None:
            assert type(a) is type(b) and a.cost == b.cost
    assert chosen >= 5
    if turn_in_place:
        taken = [walker.first_valid_connection(starts[k:k + 1], end, budgets[k:k + 1], after)
                 for k in range(len(starts))]
        assert any(isinstance(t[1], PointTurnEdge) for t in taken if t is not None)


def _readable_edge(walker, z_from, z_to, r, w, exact):
    """The edge of option (r, w) built step by step with the readable functions (the
    reference for the compiled `build_into`)."""
    from planner.planar import wrap_angle
    from planner.primitives.dubins import WORDS, DubinsPath, word_lengths
    from planner.primitives.speed_profile import time_optimal
    from planner.primitives.unicycle_options import TURN
    from planner.primitives.unicycle_timing import WORK_SHAPE, point_turn_plan

    lim = walker.limits
    if w == TURN:
        _, d, bearing, turn1, turn2, v_end, _, _ = point_turn_plan(
            z_from, z_to, lim.max_speed, lim.max_turn_rate, lim.max_accel, exact,
            np.empty(WORK_SHAPE))
        profile = time_optimal([d], [lim.max_speed], 0.0, None if np.isnan(v_end) else v_end,
                               lim.max_accel)
        if not exact and d > walker.max_length:
            profile, turn2 = profile.truncated(walker.max_length), 0.0
        return profile, (bearing, turn1, turn2)
    radius = walker._radii[r]
    segments = [float(x) for x in word_lengths(*z_from[:3], *z_to[:3], radius)[w]]
    arc_speed = min(lim.max_speed, lim.max_turn_rate * radius)
    limits = [lim.max_speed if c == "S" else arc_speed for c in WORDS[w]]
    v_end = z_to[3] if exact else min(z_to[3], lim.max_speed)
    profile = time_optimal(segments, limits, z_from[3], v_end, lim.max_accel)
    if profile is None and not exact:
        profile = time_optimal(segments, limits, z_from[3], None, lim.max_accel)
    if not exact and profile.length > walker.max_length:
        profile = profile.truncated(walker.max_length)
    left, cut = profile.length, []
    for seg in segments:
        cut.append(min(seg, max(left, 0.0)) if profile.length < sum(segments) else seg)
        left -= cut[-1]
    x, y, theta = DubinsPath(tuple(z_from[:3]), radius, WORDS[w], tuple(cut)).end()
    return profile, (*cut, x, y, wrap_angle(theta))


@pytest.mark.parametrize("turn_in_place", [False, True])
def test_compiled_edge_numbers_match_the_readable_build(open_world, limits, turn_in_place):
    """Every option's profile, cut segments and end from the one compiled call are, bit
    for bit, those of building it with time_optimal, truncated and the Dubins path."""
    from tests_support import locomotion_space

    from planner.primitives.unicycle import UnicycleLocomotion
    from planner.primitives.unicycle_build import built_connection, built_options

    walker = UnicycleLocomotion(locomotion_space(open_world), limits,
                                turn_in_place=turn_in_place)
    lim = limits
    rng = np.random.default_rng(13)
    checked = 0
    for _ in range(150):
        a, b = (np.r_[rng.uniform(-reach, reach, 2), rng.uniform(-3, 3),
                      rng.uniform(0, top) * (rng.random() < 0.6), 0]
                for reach, top in ((1.0, 0.3), (1.5, 0.4)))  # b may be above the top speed
        for exact in (False, True):
            rows, phases, meta = built_options(a, b, walker._radii, lim.max_speed,
                                               lim.max_turn_rate, lim.max_accel, exact,
                                               turn_in_place, walker.alternatives,
                                               walker.max_length)
            for k, (_, r, w) in enumerate(rows.tolist()):
                numbers = [(phases[k], meta[k])]
                if exact:
                    numbers.append(built_connection(a, b, walker._radii, int(r), int(w),
                                                    lim.max_speed, lim.max_turn_rate,
                                                    lim.max_accel))
                profile, rest = _readable_edge(walker, a, b, int(r), int(w), exact)
                for ph, me in numbers:
                    n = int(me[0])
                    assert n == profile.s0.size
                    for row, want in zip(ph[:, :n], (profile.s0, profile.t0, profile.v0,
                                                     profile.acc), strict=True):
                        np.testing.assert_array_equal(row, want)
                    assert me[1:4].tolist() == [profile.length, profile.duration,
                                                profile.end_speed]
                    assert me[4:4 + len(rest)].tolist() == list(rest)
                    checked += 1
    assert checked > 300


def test_an_edge_makes_the_readable_path_and_profile_when_asked(locomotion, limits):
    """A Dubins edge keeps the build's numbers and makes its path and speed profile on
    first use: those of building the option with time_optimal, truncated, and the
    Dubins path of its cut segments."""
    from planner.primitives.dubins import WORDS
    from planner.primitives.unicycle import UnicycleEdge

    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(60):
        a, b = (np.r_[rng.uniform(-1, 1, 2), rng.uniform(-3, 3), rng.uniform(0, 0.3), 0]
                for _ in range(2))
        for exact, edges in ((False, locomotion.steer_options(a, b)),
                             (True, locomotion.connect_options(a, b))):
            for edge in edges:
                assert isinstance(edge, UnicycleEdge)
                r = locomotion._radius_of.index(edge.radius)
                profile, rest = _readable_edge(locomotion, a, b, r, edge.word, exact)
                for field in ("s0", "t0", "v0", "acc"):
                    np.testing.assert_array_equal(getattr(edge.profile, field),
                                                  getattr(profile, field))
                assert (edge.profile.length, edge.profile.duration, edge.profile.end_speed) \
                    == (profile.length, profile.duration, profile.end_speed)
                assert edge.path.word == WORDS[edge.word] and edge.path.radius == edge.radius
                assert edge.path.start == tuple(a[:3].tolist())
                assert edge.path.lengths == tuple(rest[:3])
                checked += 1
    assert checked > 100


def test_compiled_edge_check_agrees_with_the_swept_polyline(limits):
    """Locomotion's own validity (the early-exit sweep) against the generic check of
    the edge's polyline, among obstacles."""
    from tests_support import locomotion_space

    from planner.collision import DiscWorld
    from planner.primitive import Primitive
    from planner.primitives.unicycle import UnicycleLocomotion

    world = DiscWorld((-1.5, 1.5, -1.5, 1.5), np.array([[-0.2, -0.6, 0.1, 0.4],
                                                        [0.5, 0.2, 0.8, 0.5]]), 0.15)
    walker = UnicycleLocomotion(locomotion_space(world), limits, turn_in_place=True)
    rng = np.random.default_rng(17)
    verdicts = []
    for _ in range(300):
        a, b = (np.r_[rng.uniform(-1.4, 1.4, 2), rng.uniform(-3, 3),
                      rng.uniform(0, 0.3) * (rng.random() < 0.5), 0] for _ in range(2))
        for edge in [*walker.steer_options(a, b), *walker.connect_options(a, b)]:
            verdicts.append(walker.valid(edge, None))
            assert verdicts[-1] == Primitive.valid(walker, edge, None)
    assert 50 < sum(verdicts) < len(verdicts) - 50
