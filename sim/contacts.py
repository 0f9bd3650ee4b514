"""Which geoms of one set touch which of another right now, from MuJoCo's contact list:
the one reading of contacts that "the robot touches the object" and "both finger pads
hold it" share."""

from __future__ import annotations

import math
from collections.abc import Collection

import mujoco
import numpy as np


def contacts_between(data: mujoco.MjData, first: Collection[int], second: Collection[int],
                     max_dist: float = math.inf) -> set[tuple[int, int]]:
    """(geom of `first`, geom of `second`) for every contact between the two sets, in
    either order in the contact list, whose distance is at most `max_dist` (m; MuJoCo
    lists contacts a little before the surfaces meet, at a positive distance)."""
    n = data.ncon
    if n == 0 or not first or not second:
        return set()
    geom = data.contact.geom[:n]
    near = data.contact.dist[:n] <= max_dist
    a = np.isin(geom, np.fromiter(first, dtype=int))
    b = np.isin(geom, np.fromiter(second, dtype=int))
    forward = geom[near & a[:, 0] & b[:, 1]]
    backward = geom[near & b[:, 0] & a[:, 1]]
    return ({(int(g), int(h)) for g, h in forward}
            | {(int(h), int(g)) for g, h in backward})
