"""The unicycle's Steer - ObstacleFree in one compiled call (`first_valid_steer`) against
`Primitive`'s own loop over `steer_options` and `valid`: the same edge, bit for bit,
whether the first option is free, a later one is, or none."""

import numpy as np
import pytest
from test_unicycle_near_set import WORLDS, random_tree, same_edge, walker_in

from planner.primitive import Primitive
from planner.primitives.unicycle import PointTurnEdge


@pytest.mark.parametrize("turn_in_place", [False, True])
@pytest.mark.parametrize("world_name", sorted(WORLDS))
def test_steer_matches_the_loop_over_the_options(world_name, turn_in_place):
    world, limits = WORLDS[world_name]
    walker = walker_in(world_name, turn_in_place)
    rng = np.random.default_rng(5)
    first = later = blocked = turns = 0
    for _ in range(40):
        states, _ = random_tree(rng, world, limits.max_speed, 40)
        for a in states:
            z = walker.sample(rng)
            fast = walker.first_valid_steer(a, z, "walk")
            slow = Primitive.first_valid_steer(walker, a, z, "walk")
            assert (fast is None) == (slow is None)
            if fast is None:
                blocked += 1
                continue
            assert same_edge(fast, slow)
            turns += isinstance(fast, PointTurnEdge)
            taken_first = same_edge(slow, next(walker.steer_options(a, z)))
            first += taken_first
            later += not taken_first
    assert first >= 500 and later >= 100 and blocked >= 100
    assert turns >= 100 if turn_in_place else turns == 0
