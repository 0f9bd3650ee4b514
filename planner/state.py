"""The full state z = [x, y, theta, v, tau] that every node of the search tree holds:
the base's planar pose, its forward speed, and the task's completion (0 before the
manipulation, 1 after it). Its layout lives here alone; code names the dimensions.
"""

from __future__ import annotations

import numpy as np

STATE_DIMS = ("x", "y", "theta", "v", "tau")
X, Y, THETA, V, TAU = range(len(STATE_DIMS))
STATE_SIZE = len(STATE_DIMS)
#: the base's planar position, as a slice: z[XY], states[:, XY]
XY = slice(X, Y + 1)


def state(x: float = 0.0, y: float = 0.0, theta: float = 0.0, v: float = 0.0,
          tau: float = 0.0) -> np.ndarray:
    """One full state (STATE_SIZE,)."""
    return np.array([x, y, theta, v, tau], dtype=float)


def states(n: int) -> np.ndarray:
    """n full states (n, STATE_SIZE), all zero: the base at the origin, still, task not
    begun."""
    return np.zeros((n, STATE_SIZE))
