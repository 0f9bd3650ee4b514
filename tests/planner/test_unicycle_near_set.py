"""The unicycle's whole-Near-set ChooseParent and Rewire (one compiled call each) against
`Primitive`'s own pair-by-pair loops over the same primitive, on random trees: the same
parent or rewired nodes, the same edges, bit for bit."""

import numpy as np
import pytest
from tests_support import locomotion_space

from planner.collision import DiscWorld
from planner.primitive import Primitive
from planner.primitives.unicycle import UnicycleLimits, UnicycleLocomotion

#: a room with two boxes (the mobile base's limits) and a corridor that tight turns
#: leave (the humanoid's: most connections fail at the bounds there)
WORLDS = {
    "room": (DiscWorld((-1.5, 1.5, -1.5, 1.5), np.array([[-0.2, -0.6, 0.1, 0.4],
                                                         [0.5, 0.2, 0.8, 0.5]]), 0.15),
             UnicycleLimits(max_speed=0.3, max_accel=0.4, max_turn_rate=1.0,
                            min_turn_radius=0.12)),
    "corridor": (DiscWorld((-0.5, 4.0, -0.7, 0.7), np.array([[1.5, 0.4, 1.9, 0.7]]), 0.38),
                 UnicycleLimits(max_speed=0.35, max_accel=0.65, max_turn_rate=0.5,
                                min_turn_radius=0.2)),
}


def random_tree(rng: np.random.Generator, world: DiscWorld, top: float, n: int
                ) -> tuple[np.ndarray, np.ndarray]:
    """n free states (tau 0, stopped, cruising or in between) and costs-to-come."""
    b = world.bounds
    xy = np.c_[rng.uniform(b[0], b[1], 4 * n), rng.uniform(b[2], b[3], 4 * n)]
    xy = xy[world.points_free(xy)][:n]
    speed = rng.choice([0.0, top, 0.5 * top], len(xy)) * (rng.random(len(xy)) < 0.8) \
        + rng.uniform(0, top, len(xy)) * (rng.random(len(xy)) < 0.2)
    states = np.c_[xy, rng.uniform(-np.pi, np.pi, len(xy)), np.minimum(speed, top),
                   np.zeros(len(xy))]
    return states, rng.uniform(0.0, 20.0, len(xy))


def same_edge(a, b) -> bool:
    return (type(a) is type(b) and a.cost == b.cost and a.duration == b.duration
            and np.array_equal(a.start, b.start) and np.array_equal(a.end, b.end)
            and np.array_equal(a.geometry()[0], b.geometry()[0])
            and np.array_equal(a.sample(np.linspace(0, a.duration, 7)),
                               b.sample(np.linspace(0, b.duration, 7))))


def walker_in(world_name: str, turn_in_place: bool) -> UnicycleLocomotion:
    """The unicycle of one of WORLDS, with or without turns on the spot."""
    world, limits = WORLDS[world_name]
    return UnicycleLocomotion(locomotion_space(world, limits.max_speed), limits,
                              turn_in_place=turn_in_place)


@pytest.mark.parametrize("turn_in_place", [False, True])
@pytest.mark.parametrize("world_name", sorted(WORLDS))
def test_near_set_choices_match_the_pair_by_pair_loops(world_name, turn_in_place):
    world, limits = WORLDS[world_name]
    walker = walker_in(world_name, turn_in_place)
    rng = np.random.default_rng(17)
    parents = empty = rewired = 0
    for _ in range(60):
        states, costs = random_tree(rng, world, limits.max_speed, 80)
        candidates = rng.permutation(len(states))[:rng.integers(1, 60)]
        z = random_tree(rng, world, limits.max_speed, 1)[0][0]
        names = np.array(["walk"] * len(states), dtype=object)
        for bar in (np.inf, rng.uniform(5.0, 25.0)):
            fast = walker.choose_parent(z, states, costs, candidates, names.__getitem__, bar)
            slow = Primitive.choose_parent(walker, z, states, costs, candidates,
                                           names.__getitem__, bar)
            assert (fast is None) == (slow is None)
            if fast is not None:
                assert fast[0] == slow[0] and same_edge(fast[1], slow[1])
            parents += fast is not None
            empty += fast is None
        cost_z = rng.uniform(0.0, 10.0)
        fast_k, fast_edges = walker.rewiring(z, cost_z, states, costs, candidates, "walk")
        slow_k, slow_edges = Primitive.rewiring(walker, z, cost_z, states, costs, candidates,
                                                "walk")
        np.testing.assert_array_equal(fast_k, slow_k)
        assert fast_k.dtype == slow_k.dtype and len(fast_edges) == len(slow_edges)
        for a, b in zip(fast_edges, slow_edges, strict=True):
            assert (a is None) == (b is None) and (a is None or same_edge(a, b))
            rewired += a is not None
    assert parents >= 20 and empty >= 5 and rewired >= 20
