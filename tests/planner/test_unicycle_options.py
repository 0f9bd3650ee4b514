"""The compiled locomotion choice's shortcuts against slow truths: its lower bounds never
exceed a computed duration, its early-exit sweep agrees with the full polyline check,
and the pruned least duration is the plain minimum over every word."""

import math

import numpy as np
from numba import njit

from planner.collision import DiscWorld, polyline_free
from planner.primitives.dubins import cut_lengths, polyline_of, word_lengths
from planner.primitives.unicycle_options import (
    fastest_word_bound,
    fastest_words,
    forget,
    pair_solutions,
    solutions,
    solve_once,
)
from planner.primitives.unicycle_timing import (
    N_WORDS,
    WORK_SHAPE,
    distance_time_bound,
    radius_time_bound,
    time_lower_bounds,
    word_table,
    word_time_bound,
    word_timing,
)
from planner.primitives.unicycle_valid import _shortest_landing, _word_free

LIMITS = dict(max_speed=0.3, turn_rate=1.0, accel=0.4)
RADII = np.array([0.12, 0.3])


def random_states(rng: np.random.Generator, n: int) -> np.ndarray:
    """Poses near each other, at rest, cruising or in between (tau 0)."""
    speed = rng.choice([0.0, 0.05, 0.12, 0.3], n) * (rng.random(n) < 0.8) \
        + rng.uniform(0, 0.3, n) * (rng.random(n) < 0.2)
    return np.c_[rng.uniform(-1, 1, (n, 2)), rng.uniform(-np.pi, np.pi, n),
                 np.minimum(speed, 0.3), np.zeros(n)]


def test_bounds_never_exceed_a_computed_duration():
    rng = np.random.default_rng(1)
    starts, ends = random_states(rng, 1500), random_states(rng, 1500)
    work = np.empty(WORK_SHAPE)
    timed = 0
    for a, b in zip(starts, ends, strict=True):
        for radius in RADII:
            arc_speed = min(LIMITS["max_speed"], LIMITS["turn_rate"] * radius)
            per_radius = radius_time_bound(a, b, radius, LIMITS["max_speed"],
                                           LIMITS["turn_rate"], LIMITS["accel"])
            rows = word_lengths(a[0], a[1], a[2], b[0], b[1], b[2], radius)
            for w in range(N_WORDS):
                if math.isnan(rows[w, 0]):
                    continue
                duration = word_timing(rows[w].copy(), w, arc_speed, LIMITS["max_speed"],
                                       a[3], b[3], LIMITS["accel"], False, work)[0]
                bound = word_time_bound(rows[w].copy(), w, arc_speed, LIMITS["max_speed"],
                                        a[3], b[3], LIMITS["accel"])
                assert bound <= duration and per_radius <= duration
                timed += math.isfinite(duration)
    assert timed > 1000


def test_pruned_least_duration_is_the_minimum_over_every_word():
    rng = np.random.default_rng(2)
    end = np.array([0.2, -0.1, 0.5, 0.0, 0.0])
    close = end + np.c_[rng.uniform(-0.05, 0.05, (40, 2)), np.zeros((40, 3))]
    close[:, 3] = 0.35  # above every arc's speed limit: no word has a profile
    starts = np.r_[random_states(rng, 400), close]
    fast = fastest_words(starts, end[None, :], RADII, LIMITS["max_speed"], LIMITS["turn_rate"],
                         LIMITS["accel"], np.full(len(starts), np.inf), False)
    slow = np.array([word_table(a, end, RADII, LIMITS["max_speed"], LIMITS["turn_rate"],
                                LIMITS["accel"], end[3], False)[1].min() for a in starts])
    np.testing.assert_array_equal(fast, slow)
    assert np.isfinite(fast).sum() > 100 and np.isinf(fast).sum() > 10
    budgets = rng.uniform(0.0, 12.0, len(starts))
    cut = fastest_words(starts, end[None, :], RADII, LIMITS["max_speed"], LIMITS["turn_rate"],
                        LIMITS["accel"], budgets, False)
    wins = slow < budgets
    assert wins.any() and (~wins).any()
    np.testing.assert_array_equal(cut[wins], slow[wins])
    assert np.all(cut[~wins] >= budgets[~wins])
    # a turn on the spot competes from a standstill, by its lower bound
    standing = starts[:, 3] <= 1e-12
    turn = time_lower_bounds(starts, end[None, :], LIMITS["max_speed"], LIMITS["turn_rate"],
                             LIMITS["accel"])
    with_turn = fastest_words(starts, end[None, :], RADII, LIMITS["max_speed"],
                              LIMITS["turn_rate"], LIMITS["accel"], budgets, True)
    want = np.where(standing, np.minimum(slow, turn), slow)
    wins = want < budgets
    assert standing.sum() > 20 and (wins & standing).any()
    np.testing.assert_array_equal(with_turn[wins], want[wins])
    assert np.all(with_turn[~wins] >= budgets[~wins])



def test_least_bound_never_exceeds_the_least_duration():
    """`fastest_word_bound`, which ranks a Near set before any word is solved, is
    admissible for `fastest_word` (with and without turns on the spot), and not idle;
    `distance_time_bound`, which rules candidates out before it, is below it."""
    rng = np.random.default_rng(3)
    starts, ends = random_states(rng, 2000), random_states(rng, 2000)
    ends[::3, :2] = starts[::3, :2] + rng.uniform(-0.1, 0.1, (len(ends[::3]), 2))  # close
    for turn_in_place in (False, True):
        least = fastest_words(starts, ends, RADII, LIMITS["max_speed"], LIMITS["turn_rate"],
                              LIMITS["accel"], np.full(len(starts), np.inf), turn_in_place)
        bound = np.array([fastest_word_bound(a, b, RADII, LIMITS["max_speed"],
                                             LIMITS["turn_rate"], LIMITS["accel"],
                                             turn_in_place)
                          for a, b in zip(starts, ends, strict=True)])
        distance = np.array([distance_time_bound(a, b, LIMITS["max_speed"])
                             for a, b in zip(starts, ends, strict=True)])
        finite = np.isfinite(least)
        assert finite.sum() > 1000 and np.all(distance <= bound) and np.all(bound <= least)
        assert np.median(bound[finite] / least[finite]) > 0.3


@njit
def _sweeps(starts, ends, radius, world_bounds, boxes, disc, max_sagitta, keep):
    """Both sweeps of each pair's landing words, cut to `keep` of their length (as a
    profile may end them): the early-exit one and the full one."""
    out = []
    vertices, frames = np.empty((256, 2)), np.empty((6, 5))
    for i in range(starts.shape[0]):
        a, b = starts[i], ends[i]
        rows = word_lengths(a[0], a[1], a[2], b[0], b[1], b[2], radius)
        for w in range(6):
            if math.isnan(rows[w, 0]):
                continue
            seg = rows[w].copy()
            cut_lengths(seg, keep * (seg[0] + seg[1] + seg[2]))
            early = _word_free(a, radius, w, seg, max_sagitta, world_bounds, boxes, disc,
                               vertices, frames)
            pts, sagitta = polyline_of(a[0], a[1], a[2], radius, w, seg, max_sagitta)
            full = polyline_free(pts, world_bounds, boxes, disc + sagitta, sagitta)
            out.append((early, full))
    return out


def test_early_exit_sweep_agrees_with_the_full_polyline_check():
    world = DiscWorld((-1.5, 1.5, -1.5, 1.5), np.array([[-0.2, -0.6, 0.1, 0.4],
                                                        [0.5, 0.2, 0.8, 0.5]]), 0.15)
    bounds, boxes, disc = world.arrays()
    rng = np.random.default_rng(3)
    starts, ends = random_states(rng, 300), random_states(rng, 300)
    for radius, max_sagitta, keep in ((0.12, 0.003, 1.0), (0.7, 0.003, 1.0),
                                      (0.3, 0.0005, 1.0), (0.12, 0.003, 0.6)):
        pairs = _sweeps(starts, ends, radius, bounds, boxes, disc, max_sagitta, keep)
        assert all(early == full for early, full in pairs)
        assert 0 < sum(full for _, full in pairs) < len(pairs)


def test_shortest_landing_word_is_the_shortest_of_word_lengths():
    """Checked shortest first, the first option's word is still the shortest of those
    that land (the first of equal ones), as `word_lengths` finds it."""
    rng = np.random.default_rng(4)
    starts, ends = random_states(rng, 400), random_states(rng, 400)
    ends[:50, :3] = starts[:50, :3] + rng.normal(0, 1e-3, (50, 3))  # near-degenerate pairs
    known = pair_solutions(solutions(1, RADII.size), 0)
    found = 0
    for a, b in zip(starts, ends, strict=True):
        forget(known)
        for r, radius in enumerate(RADII):
            solve_once(a, b, RADII, r, LIMITS["max_speed"], LIMITS["turn_rate"],
                       LIMITS["accel"], *known)
            totals = word_lengths(a[0], a[1], a[2], b[0], b[1], b[2], radius).sum(axis=1)
            want = int(np.nanargmin(totals)) if np.isfinite(totals).any() else -1
            assert _shortest_landing(a, b, RADII, r, known) == want
            found += want >= 0
    assert found > 700
