"""Path lengths around inflated boxes from below: never above a free path's length,
never below the straight line, and close to the truth (a polygon circumscribing the
rounded rectangles gives free paths, hence an upper bound)."""

import math

import numpy as np

from planner.collision import DiscWorld
from planner.geodesic import CORNER_CHORDS, GeodesicDistance, PathLengths, inscribed_polygons

BOXES = np.array([[0.6, -0.3, 0.9, 0.3], [1.5, 0.3, 1.8, 0.6]])
RADIUS = 0.2


def world(radius: float = RADIUS) -> DiscWorld:
    return DiscWorld((-0.5, 3.5, -1.0, 1.5), BOXES, radius)


def test_the_polygons_lie_inside_the_inflated_boxes():
    w = world()
    polygons = inscribed_polygons(w)
    vertices = polygons.reshape(-1, 2)
    assert w.points_free(vertices, margin=-1e-9).all()  # on the boundary
    assert not w.points_free(vertices, margin=1e-9).any()
    midpoints = (polygons + np.roll(polygons, -1, axis=1)).reshape(-1, 2) / 2
    assert not w.points_free(midpoints, margin=1e-9).any()  # and the edges: inside or on it


def test_a_clear_line_is_the_straight_distance_and_an_obstacle_lengthens_it():
    to_goal = GeodesicDistance(world(), (3.0, 0.0))
    d = to_goal(np.array([[2.0, 0.0], [3.0, 1.0], [0.0, 0.0]]))
    assert d[0] == 1.0 and d[1] == 1.0
    # behind the pillar: around its rounded corner, over it or under it
    assert 3.0 + 0.2 < d[2] < 3.0 + 0.3


def test_bounds_are_between_the_straight_line_and_a_free_path():
    rng = np.random.default_rng(0)
    inner = world()
    # a polygon inscribed in corners of this radius has its chords tangent to the
    # robot's: it holds the rounded rectangles, so paths around it are free
    outer = world(RADIUS / math.cos(math.pi / (4 * CORNER_CHORDS)))
    points = rng.uniform((-0.5, -1.0), (3.5, 1.5), (4000, 2))
    points = points[outer.points_free(points)]
    for source in ((0.0, 0.0), (3.0, 0.0), (1.2, -0.8)):
        lower = GeodesicDistance(inner, source)(points)
        upper = GeodesicDistance(outer, source)(points)
        straight = np.hypot(*(points - source).T)
        assert np.all(lower >= straight - 1e-12)
        assert np.all(lower <= upper + 1e-12)
        assert np.max(upper - lower) < 0.04  # and tight: within 4 cm of a free path
        assert np.mean(lower > straight + 1e-6) > 0.05  # not the straight line everywhere


def test_a_query_is_the_shortest_path_via_any_vertex_in_sight():
    """The compiled query (vertices tried in order of their path) against the plain
    minimum over every vertex in sight, on points all round the pillars."""
    from planner.geodesic import _blocked

    rng = np.random.default_rng(1)
    points = rng.uniform((-0.5, -1.0), (3.5, 1.5), (300, 2))
    g = GeodesicDistance(world(), (3.0, 0.0))
    got = g(points)
    for p, d in zip(points, got, strict=True):
        direct = np.hypot(*(p - g.source))
        if not _blocked(p[0], p[1], *g.source, g.normals, g.offsets):
            want = direct
        else:
            via = [np.hypot(*(p - v)) + t for v, t in zip(g.vertices, g.to_vertex, strict=True)
                   if not _blocked(p[0], p[1], v[0], v[1], g.normals, g.offsets)]
            want = min(via, default=math.inf)
            want = want if want < math.inf else direct
        assert d == want


def test_a_bank_of_sources_gives_each_sources_own_lengths_bit_for_bit():
    """PathLengths judges a point against several sources, each around its own
    obstacles, in one call: the same as each GeodesicDistance alone, and as the
    straight line (numpy's) for a source without one."""
    rng = np.random.default_rng(2)
    points = rng.uniform((-0.5, -1.0), (3.5, 1.5), (400, 2))
    pillar = DiscWorld((-0.5, 3.5, -1.0, 1.5), BOXES[1:], RADIUS)
    both, one = GeodesicDistance(world(), (3.0, 0.0)), GeodesicDistance(pillar, (0.0, 0.2))
    straight = np.array([1.2, -0.8])
    bank = PathLengths([(both.source, both), (straight, None), (one.source, one)])
    got = bank(points)
    assert got.shape == (3, len(points))
    np.testing.assert_array_equal(got[0], both(points))
    np.testing.assert_array_equal(got[1], np.hypot(points[:, 0] - straight[0],
                                                   points[:, 1] - straight[1]))
    np.testing.assert_array_equal(got[2], one(points))
    # each around its own obstacles: not those of the source beside it
    assert np.any(got[2] < GeodesicDistance(world(), one.source)(points))
