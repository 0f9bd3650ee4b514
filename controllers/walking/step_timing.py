"""Step timing adaptation: a sideways push toward the stance foot is waited out on both feet.

Why: pushed toward its stance foot in single support, the G1's capture point runs to that
sole's outer edge. The swing foot cannot land beyond it (the legs would cross), and
lifting the pushed foot at the planned time leaves the capture point far outside the next
stance: the trunk rolls over the foot's outer edge. Landing the swing foot on time and
then staying on both feet longer lets the centre of pressure, held at the pushed foot's
outer edge by the DCM feedback, bring the capture point back (in the LIPM it runs away
from the centre of pressure) before that foot is lifted.

The walker asks once per single support, every tick until the answer is yes; the hold
is a re-plan of the placo trajectory with the coming double support stretched.
"""

from __future__ import annotations

from dataclasses import dataclass


def outward_error(stance_side: str, lateral_error: float) -> float:
    """The capture point's lateral error (stance axes, y to the left) toward the stance
    sole's outer side: positive when the robot is pushed over its stance foot."""
    return lateral_error if stance_side == "left" else -lateral_error


@dataclass
class DoubleSupportHold:
    """When the double support after a pushed single support is stretched, and how much.

    `threshold`: outward capture-point error (m) that counts as a push toward the stance;
    `stretch`: the held double support's duration in nominal double supports;
    `min_remaining`: the single support time (s) that must be left for the re-plan to
    reach the swing foot before it lands.
    """

    threshold: float
    stretch: float
    min_remaining: float = 0.08
    _held_stance: int | None = None   # the footstep whose double support is already held

    def stretch_for(self, stance_index: int, stance_side: str, lateral_error: float,
                    remaining: float) -> float | None:
        """The stretch to plan now for the double support that ends this single support
        (None: walk on as planned). Once per stance footstep (`stance_index`)."""
        if stance_index == self._held_stance or remaining < self.min_remaining:
            return None
        if outward_error(stance_side, lateral_error) <= self.threshold:
            return None
        self._held_stance = stance_index
        return self.stretch
