"""The manipulation primitive: trigger, exact connection, speed and reach checks."""

import numpy as np
import pytest

from planner.planar import to_world
from planner.primitives.manipulation_entries import EntryPlacement, draw_blocks
from planner.state import TAU
from scenarios.problem import build_problem
from scenarios.schema import load_scenario


@pytest.fixture(scope="module")
def problems():
    scenario = load_scenario("mm_table_grasp")
    return {mode: build_problem(scenario, mode=mode)[0] for mode in ("parallel", "sequential")}


def beside_object(manip, v=0.08, lateral=0.27, theta=np.pi):
    ox, oy, _ = manip.task.object_position
    return np.array([ox, oy - lateral, theta, v, 0.0])


def test_trigger_needs_reach_and_low_speed(problems):
    manip = problems["parallel"].primitives[1]
    near = beside_object(manip)
    assert manip.trigger(near[None])[0]
    far = near.copy()
    far[1] -= 0.5
    assert not manip.trigger(far[None])[0]
    fast = near.copy()
    fast[3] = manip.task.max_base_speed + 0.01
    assert not manip.trigger(fast[None])[0]
    seq = problems["sequential"].primitives[1]
    assert not seq.trigger(near[None])[0] and seq.trigger(beside_object(seq, v=0.0)[None])[0]


def test_grasp_while_driving_past_the_object(problems):
    manip = problems["parallel"].primitives[1]
    z0 = beside_object(manip, v=0.08)
    z0[0] += 0.12  # start a little before the object, driving west past it
    edge = manip.steer(z0, np.array([z0[0] - 0.5, z0[1], 0, 0, 1.0]))
    assert edge is not None and edge.end[TAU] > z0[TAU]
    assert abs(edge.end[3] - 0.08) < 1e-12  # the trim speed is kept
    assert not manip.unfeasible(edge, "locomotion")
    # tau rises no faster than the arm allows
    assert (edge.end[TAU] - z0[TAU]) / edge.duration <= manip.task.rate + 1e-9


def test_connect_is_exact_in_x_y_tau(problems):
    manip = problems["parallel"].primitives[1]
    z0 = beside_object(manip, v=0.08)
    first = manip.steer(z0, np.array([z0[0] - 0.2, z0[1] + 0.01, 0, 0, 0.4]))
    edge = manip.connect(z0, first.end)
    assert np.allclose(edge.end[[0, 1, 4]], first.end[[0, 1, 4]], atol=1e-9)
    sampled_end = edge.sample(np.array([edge.duration]))[0]
    assert np.allclose(sampled_end[:2], first.end[:2], atol=1e-6)
    # tau cannot fall, and a stopped base cannot move
    assert manip.connect(first.end, z0) is None
    stopped = z0.copy()
    stopped[3] = 0.0
    moved = stopped.copy()
    moved[0] -= 0.05
    moved[TAU] = 0.3
    assert manip.connect(stopped, moved) is None


def test_unfeasible_when_the_object_leaves_the_reach(problems):
    manip = problems["parallel"].primitives[1]
    z0 = beside_object(manip, v=0.1)
    z0[TAU] = 0.6  # the hand must be at the object from here on
    z0[0] -= 0.15  # ... but the base is already past it and driving away
    edge = manip.steer(z0, np.array([z0[0] - 0.5, z0[1], 0, 0, 1.0]))
    assert edge is not None
    assert manip.unfeasible(edge, "manipulation")
    reach = manip.task.arm.reachable(manip.object_in_base(edge.sample(np.array([edge.duration]))))
    assert not reach[0]


def test_too_fast_to_manipulate_is_refused(problems):
    manip = problems["parallel"].primitives[1]
    z0 = beside_object(manip, v=manip.task.max_base_speed + 0.01)
    assert manip.steer(z0, np.array([z0[0] - 0.2, z0[1], 0, 0, 0.5])) is None


def test_the_reaching_arm_must_clear_other_obstacles():
    from dataclasses import replace as dc_replace

    from scenarios.schema import Box

    scenario = load_scenario("mm_table_grasp")
    ox, oy, _ = scenario.object.position
    # a thin post between the table's edge and the path, lower than the object
    post = Box((ox - 0.02, oy - 0.10), (ox + 0.02, oy - 0.06), 0.25)
    problem, _ = build_problem(dc_replace(scenario, obstacles=(*scenario.obstacles, post)))
    manip = problem.primitives[1]
    clear = build_problem(scenario)[0].primitives[1]
    z0 = beside_object(manip, v=0.0)
    z0[TAU] = 0.7
    edge = manip.steer(z0, np.array([z0[0], z0[1], 0, 0, 1.0]))
    assert not clear.unfeasible(edge, "manipulation")
    assert manip.unfeasible(edge, "manipulation")


@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_entries_can_complete_the_task_straight_on(problems, mode):
    """Moving entries are placed for the grasp: the whole task run straight on from an
    entry at its speed is free, within reach wherever the hand must be at the object,
    and passes Unfeasible (all but the few that exhaust their tries beside the table);
    in sequential mode every entry stands still."""
    manip = problems[mode].primitives[1]
    rng = np.random.default_rng(7)
    entries = [manip.entry_sample(rng) for _ in range(100)]
    moving = [z for z in entries if z[3] > 0]
    assert (len(moving) > 50) == (mode == "parallel")
    complete = 0
    for z in entries:
        edge = manip.connect(z, manip.completion_target(z))
        assert edge is not None and edge.end[TAU] == 1.0
        assert edge.duration == pytest.approx(manip.task.duration)
        complete += bool(manip.space.world.polyline_free(*edge.geometry())
                         and not manip.unfeasible(edge, "locomotion"))
    assert complete >= 95


def test_trigger_reaches_as_far_as_the_base_drives_before_engaging(problems):
    """The hand needs the object only from engage_tau on: a base at speed v may start
    v engage_tau duration metres farther than the reach, a stopped one may not."""
    manip = problems["parallel"].primitives[1]
    task = manip.task
    v = task.max_base_speed
    mx, _ = task.arm.mount_xy
    ox, oy, _ = task.object_position
    ahead = task.reach + task.lead(v)  # the yaw axis this far before the object, heading at it
    z = np.array([ox - mx - ahead + 0.005, oy, 0.0, v, 0.0])
    assert manip.trigger(z[None])[0]
    assert not manip.trigger(np.array([[*z[:3], 0.0, 0.0]]))[0]
    z[0] -= 0.01
    assert not manip.trigger(z[None])[0]


def test_entries_at_the_speed_cap_keep_the_grasp_in_reach(problems):
    """Moving entries work back from the engaged window centred on the object: at the
    speed cap most placements succeed, and each one's whole task (straight or on an arc)
    passes Unfeasible, with the yaw axis farther than the reach when it starts."""
    manip = problems["parallel"].primitives[1]
    task = manip.task
    rng = np.random.default_rng(3)
    placed = [manip.entries.place(rng, task.max_base_speed, task.reach * np.sqrt(0.3), 400)
              for _ in range(60)]
    entries = [z for z, ok in placed if ok]
    assert len(entries) >= 36
    bends = []
    for z in entries:
        assert z[3] == task.max_base_speed
        edge = manip.connect(z, manip.completion_target(z))
        assert edge is not None and not manip.unfeasible(edge, "locomotion")
        bends.append(abs(edge.curvature))
    assert max(bends) > 0.5 and max(bends) <= 1.0 / task.min_turn_radius + 1e-9  # curved passes
    start_distance = [np.hypot(*(manip._obj[:2] - to_world(z[:3], *task.arm.mount_xy)))
                      for z in entries]
    assert max(start_distance) > task.reach


def _completes_one_by_one(manip, z):
    """The completion check of one entry through the public edge API: the exact
    connection onto its completion target, free, within reach all along."""
    edge = manip.connect(z, manip.completion_target(z))
    if edge is None or not manip.space.world.polyline_free(*edge.geometry()):
        return False
    n = max(2, int(np.ceil(edge.duration / manip.check_step)) + 1)
    return manip._arm_reaches(edge.sample(np.linspace(0.0, edge.duration, n)))


@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_batched_completion_check_picks_the_first_completing_entry(problems, mode):
    """Entry sampling checks its candidates together: per candidate the verdict is the
    one-by-one check's, and of many the first that completes is chosen."""
    manip = problems[mode].primitives[1]
    task = manip.task
    rng = np.random.default_rng(11)
    ox, oy, _ = task.object_position
    n = 400
    z = np.zeros((n, 5))
    r = rng.uniform(0.0, task.reach + 0.2, n)
    a = rng.uniform(-np.pi, np.pi, n)
    z[:, 0], z[:, 1] = ox + r * np.cos(a), oy + r * np.sin(a)
    z[:, 2] = rng.uniform(-np.pi, np.pi, n)
    z[:, 3] = np.where(rng.random(n) < 0.3, 0.0, rng.uniform(0.0, manip._speed_cap(), n))
    z = z[manip.trigger(z)]
    verdicts = np.array([_completes_one_by_one(manip, e) for e in z])
    assert 10 < verdicts.sum() < len(z) - 10  # both outcomes are exercised
    batched = np.array([manip.entries.first_completing(e[None]) == 0 for e in z])
    assert np.array_equal(batched, verdicts)
    for start in range(0, len(z), 37):
        later = np.flatnonzero(verdicts[start:])
        expected = int(later[0]) if later.size else None
        assert manip.entries.first_completing(z[start:]) == expected


def _plain_arc(x, y, th, k, s):
    if abs(k) < 1e-12:
        return x + s * np.cos(th), y + s * np.sin(th), th
    return (x + (np.sin(th + k * s) - np.sin(th)) / k,
            y - (np.cos(th + k * s) - np.cos(th)) / k, th + k * s)


def test_completion_arc_passes_the_object_mid_window(problems):
    """The compiled completion arc: its end lies v duration along the arc of its
    curvature, and on that arc the yaw axis is abreast of the object (no along-track
    offset) lead + w metres from the entry, w half the engaged window; bending within
    the manipulation's turn limit; the completion target is that end, tau 1."""
    from planner.primitives.manipulation_connections import completion_arcs

    manip = problems["parallel"].primitives[1]
    task = manip.task
    rng = np.random.default_rng(5)
    ox, oy, _ = task.object_position
    mx, my = task.arm.mount_xy
    n = 300
    z = np.zeros((n, 5))
    r = rng.uniform(0.0, task.reach, n)
    a = rng.uniform(-np.pi, np.pi, n)
    z[:, 0], z[:, 1] = ox + r * np.cos(a), oy + r * np.sin(a)
    z[:, 2] = rng.uniform(-np.pi, np.pi, n)
    z[:, 3] = rng.uniform(0.02, manip._speed_cap(), n)
    arcs = completion_arcs(z, ox, oy, mx, my, task.engage_tau, task.duration,
                           task.max_turn_rate, 1.0 / task.min_turn_radius)
    abreast = 0
    for e, (k, x1, y1, th1) in zip(z, arcs, strict=True):
        x, y, th, v, _ = e
        assert abs(k) <= min(task.max_turn_rate / v, 1.0 / task.min_turn_radius)
        ex, ey, eth = _plain_arc(x, y, th, k, v * task.duration)
        assert np.allclose([x1, y1], [ex, ey], atol=1e-12)
        assert abs(np.angle(np.exp(1j * (th1 - eth)))) < 1e-12
        w = v * (1.0 - task.engage_tau) * task.duration / 2.0
        px, py, pth = _plain_arc(x, y, th, k, task.lead(v) + w)
        axis = (px + np.cos(pth) * mx - np.sin(pth) * my, py + np.sin(pth) * mx + np.cos(pth) * my)
        along = (ox - axis[0]) * np.cos(pth) + (oy - axis[1]) * np.sin(pth)
        if k != 0.0:
            assert abs(along) < 2e-3
            abreast += 1
    assert abreast >= 10  # (random headings: most arcs never come abreast of it)
    targets = z.copy()
    targets[:, 0], targets[:, 1], targets[:, 2], targets[:, 4] = *arcs[:, 1:].T, 1.0
    np.testing.assert_array_equal(manip._completion_targets(z), targets)
    stopped = z[:3].copy()
    stopped[:, 3] = 0.0
    still = completion_arcs(stopped, ox, oy, mx, my, task.engage_tau, task.duration,
                            task.max_turn_rate, 1.0 / task.min_turn_radius)
    assert np.array_equal(still[:, 0], np.zeros(3))
    assert np.array_equal(still[:, 1:3], stopped[:, :2])


def _reference_trigger(manip, s):
    """The trigger on arrays: tau 0, slow enough, the yaw axis within the reach grown by
    the lead."""
    task = manip.task
    (mx, my), c, sn = task.arm.mount_xy, np.cos(s[:, 2]), np.sin(s[:, 2])
    axis = np.column_stack([s[:, 0] + c * mx - sn * my, s[:, 1] + sn * mx + c * my])
    reach = task.reach + task.lead(np.maximum(s[:, 3], 0.0))
    slow = s[:, 3] <= (0.0 if task.sequential else task.max_base_speed) + 1e-12
    return (s[:, 4] == 0.0) & slow & (np.hypot(*(task.object_position[:2] - axis).T) <= reach)


def _reference_arc(s, k, length):
    """States `length` (M,) metres along arcs of curvature k (N,) from s (N, 5)."""
    out = np.repeat(s[:, None, :], length.size, axis=1)
    th, kk = s[:, 2, None], k[:, None]
    bend = np.where(np.abs(kk) < 1e-12, 1.0, kk)
    th1 = th + kk * length
    straight = np.abs(kk) < 1e-12
    out[:, :, 0] = np.where(straight, s[:, 0, None] + length * np.cos(th),
                            s[:, 0, None] + (np.sin(th1) - np.sin(th)) / bend)
    out[:, :, 1] = np.where(straight, s[:, 1, None] + length * np.sin(th),
                            s[:, 1, None] - (np.cos(th1) - np.cos(th)) / bend)
    out[:, :, 2] = (np.where(straight, th, th1) + np.pi) % (2 * np.pi) - np.pi
    return out


def _reference_candidates(manip, v, r_min, a, heading, k, u):
    """`EntryPlacement.candidates` on arrays, as the module docstring describes them."""
    task = manip.task
    mx, my = task.arm.mount_xy
    ox, oy, _ = task.object_position
    theta = (heading + np.pi) % (2 * np.pi) - np.pi
    w = v * (1.0 - task.engage_tau) * task.duration / 2.0
    r_max = np.sqrt(max(task.reach ** 2 - w * w, 0.0)) - np.abs(k) * w * w / 2.0
    r = np.sqrt(r_min ** 2 + u * (np.maximum(r_max, r_min) ** 2 - r_min ** 2))
    c, sn = np.cos(theta), np.sin(theta)
    mid = np.zeros((a.size, 5))
    mid[:, 0] = ox + r * np.cos(a) - (c * mx - sn * my)
    mid[:, 1] = oy + r * np.sin(a) - (sn * mx + c * my)
    mid[:, 2], mid[:, 3] = theta, v
    z = _reference_arc(mid, k, np.array([-(task.lead(v) + w)]))[:, 0]
    world = manip.space.world
    ok = (r_max > r_min) & _reference_trigger(manip, z) & world.points_free(z[:, :2])
    if v > 0.0:
        along = _reference_arc(z, k, v * task.duration * np.linspace(0.0, 1.0, 7))
        ok &= world.points_free(along[:, :, :2].reshape(-1, 2)).reshape(a.size, -1).all(1)
    return z, ok


@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_the_compiled_trigger_and_entry_candidates_are_the_formulas(problems, mode):
    manip = problems[mode].primitives[1]
    rng = np.random.default_rng(0)
    ox, oy, _ = manip.task.object_position
    s = np.column_stack([ox + rng.uniform(-0.8, 0.8, 2000), oy + rng.uniform(-0.8, 0.8, 2000),
                         rng.uniform(-4, 4, 2000), rng.uniform(-0.05, 0.2, 2000),
                         rng.choice([0.0, 0.5], 2000)])
    np.testing.assert_array_equal(manip.trigger(s), _reference_trigger(manip, s))
    assert [manip.trigger(z)[0] for z in s[:200]] == list(_reference_trigger(manip, s[:200]))
    n = 400
    a, heading = rng.uniform(-np.pi, np.pi, n), rng.uniform(-7, 7, n)
    k = np.where(rng.random(n) < 1 / 3, 0.0, rng.uniform(-2.0, 2.0, n))
    u = rng.random(n)
    speeds = (0.0,) if mode == "sequential" else (0.0, 0.04, manip.task.max_base_speed)
    passing = 0
    for v in speeds:
        r_min = manip.task.reach * np.sqrt(0.3)
        z, ok = manip.entries.candidates(v, r_min, a, heading, k if v else 0 * k, u)
        want_z, want_ok = _reference_candidates(manip, v, r_min, a, heading, k if v else 0 * k,
                                                u)
        np.testing.assert_array_equal(z, want_z)
        np.testing.assert_array_equal(ok, want_ok)
        passing += np.count_nonzero(ok)
    assert 0 < passing < n * len(speeds)  # both kinds were judged


def test_completion_samples_are_the_edges_own_samples(problems):
    """The compiled completion samples, per arc, are its edge's `sample` at Unfeasible's
    times, bit for bit."""
    from planner.primitives.manipulation_entries import completion_samples

    manip = problems["parallel"].primitives[1]
    rng = np.random.default_rng(3)
    starts = np.column_stack([rng.uniform(0, 2, 50), rng.uniform(-1, 1, 50),
                              rng.uniform(-3, 3, 50), np.where(np.arange(50) % 5, 0.05, 0.0),
                              rng.uniform(0, 0.5, 50)])
    k = np.where(np.arange(50) % 3, rng.uniform(-2, 2, 50), 0.0)
    duration, rate = rng.uniform(0.01, 3.0, 50), rng.uniform(0.1, 0.4, 50)
    arcs = np.column_stack([starts[:, 3], k, duration, rate])
    arcs[7] = np.nan  # an entry without an arc has no samples
    samples, edge = completion_samples(starts, arcs, manip.check_step)
    assert not np.any(edge == 7)
    for e in set(range(50)) - {7}:
        arc = manip._edge(starts[e], starts[e, 3], k[e], duration[e], rate[e])
        n = 2 if starts[e, 3] == 0.0 else max(2, int(np.ceil(duration[e] / manip.check_step)) + 1)
        np.testing.assert_array_equal(samples[edge == e],
                                      arc.sample(np.linspace(0.0, duration[e], n)))


def _reference_place(placement, rng, v, r_min, tries):
    """`EntryPlacement.place` as plain numpy makes it, block by block (16, 64, the rest:
    a row of uniform draws per number, a stop's heading step after them), checking
    every candidate of a block: the first that survives and completes, else the last."""
    m = placement.primitive
    toward = placement.toward is not None
    for n in draw_blocks(tries):
        u = rng.random((3 + toward + 2 * (v > 0.0), n))
        a = -np.pi + 2 * np.pi * u[0]
        heading = a + np.pi + np.where(u[1] < 0.5, -0.5, 0.5) * np.pi
        if toward:
            gx, gy = placement.toward[0] - m._obj[0], placement.toward[1] - m._obj[1]
            flip = (u[2] < 0.8) & (np.cos(heading) * gx + np.sin(heading) * gy < 0)
            heading = heading + np.where(flip, np.pi, 0.0)
        if v == 0.0:
            k = np.zeros(n)
            heading = heading + rng.normal(0.0, 0.3, n)
        else:
            k_max = m._max_curvature(v)
            k = np.where(u[2 + toward] < 1 / 3, 0.0, -k_max + 2 * k_max * u[3 + toward])
        z, ok = placement.candidates(v, r_min, a, heading, k, u[-1])
        for i in np.flatnonzero(ok):
            if placement.first_completing(z[i:i + 1]) == 0:
                return z[i], True
    return z[-1], False


@pytest.mark.parametrize("mode", ["parallel", "sequential"])
def test_lazy_placement_is_the_plain_placement(problems, mode):
    """`place` draws in fewer calls and tests candidates lazily: the same entry, the
    same verdict and the generator where the plain placement leaves it, at any speed,
    with or without a heading to carry on toward, whether or not one completes."""
    manip = problems[mode].primitives[1]
    placement = manip.entries
    r_min = manip.task.reach * np.sqrt(0.3)
    speeds = (0.0,) if mode == "sequential" else (0.0, 0.03, manip.task.max_base_speed)
    outcomes = set()
    for toward in (placement.toward, None):
        for v in speeds:
            for seed in range(6):
                for tries in (3, 40, 400):
                    ours = EntryPlacement(manip, toward, placement.stop_share)
                    rng, plain = np.random.default_rng(seed), np.random.default_rng(seed)
                    z, completes = ours.place(rng, v, r_min, tries)
                    want_z, want = _reference_place(ours, plain, v, r_min, tries)
                    np.testing.assert_array_equal(z, want_z)
                    assert completes == want
                    assert rng.bit_generator.state == plain.bit_generator.state
                    outcomes.add(completes)
    assert outcomes == {True, False}


def test_placement_draws_a_few_candidates_first_then_the_rest():
    assert draw_blocks(400) == [16, 64, 320]
    assert draw_blocks(40) == [16, 24]
    assert draw_blocks(3) == [3]
    assert draw_blocks(80) == [16, 64]


def test_pass_radii_are_the_pass_radius(problems):
    from planner.primitives.manipulation_entries import pass_radius

    manip = problems["parallel"].primitives[1]
    k = np.random.default_rng(2).uniform(-3.0, 3.0, 40)
    w, radii = manip.entries.widest_pass(manip.task.max_base_speed, k)
    assert radii.tolist() == [pass_radius(manip.task.reach, w, c) for c in k.tolist()]
