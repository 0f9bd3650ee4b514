"""When the walker re-plans, as explicit state.

The walker looks at each part of its trajectory (one support each) once, at the first
tick inside it. A double support, or a start or end support, has nothing to re-plan
from. At a new single support the walker re-anchors its footsteps on the measured stance
foot; the schedule then decides whether to re-plan: at once if the stance had drifted
from the plan, else every `every` single supports, when the preview window slides.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum


class Replan(Enum):
    """What a new single support asks of the walk's trajectory."""

    KEEP = "keep"           # walk on: the preview window still reaches far enough
    SLIDE = "slide"         # `every` single supports since the last re-plan: slide the window
    REANCHOR = "reanchor"   # the measured stance drifted from the plan: re-plan from it now


@dataclass
class ReplanSchedule:
    """Where the walker stands in its once-per-support decisions.

    `settled_until`: walk time (the trajectory's clock) at which the part the walker has
    dealt with ends; nothing is due before. `since_replan`: single supports since the
    window last slid.
    """

    every: int
    settled_until: float = -math.inf
    since_replan: int = 0

    def due(self, walk_time: float) -> bool:
        """Is `walk_time` past the part already dealt with?"""
        return walk_time >= self.settled_until

    def settle(self, part_end: float) -> None:
        """The current part is dealt with: nothing is due until `part_end`."""
        self.settled_until = part_end

    def new_stance(self, drifted: bool) -> Replan:
        """Count a new single support; `drifted`: its stance foot was re-anchored."""
        self.since_replan += 1
        if not drifted and self.since_replan < self.every:
            return Replan.KEEP
        self.since_replan = 0
        return Replan.REANCHOR if drifted else Replan.SLIDE
