"""Capture stepping: a sideways push away from the stance foot moves the next footstep.

Why: pushed toward its swing side, the G1 cannot hold its capture point over the stance
sole (the DCM feedback rolls that foot over its inner edge); the swing foot can catch it.
The LIPM says how far: a capture-point error e now grows to e * exp(omega * T) by the
touchdown T seconds ahead, so the next footstep moves sideways by `gain` times that,
keeping the planned offset between footstep and capture point (the rest is left to the
DCM feedback). Only away from the stance foot: toward it, the swing foot would have to
cross (that push is waited out in double support, walking/step_timing.py).

Offsets are lateral, in the stance foot's axes; `preview_window` still clips the step to
what the legs allow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.walking.footsteps import Footstep
from controllers.walking.step_timing import outward_error


@dataclass
class CaptureStep:
    """The next footstep moved against a push away from the stance foot.

    `gain`: share of the capture point's predicted touchdown error the footstep takes;
    `threshold`: capture-point error (m) toward the swing side that starts moving it;
    `clip`: largest shift (m); `resolution`: smaller changes of the shift are not
    re-planned; `min_remaining`: single support time (s) a re-plan needs before the
    touchdown.
    """

    gain: float
    threshold: float
    clip: float
    resolution: float = 0.01
    min_remaining: float = 0.08
    _index: int | None = None          # the footstep being moved ...
    _nominal: Footstep | None = None   # ... where the plan had it ...
    _placed: Footstep | None = None    # ... and where it is now
    _shift: float = 0.0

    def adjust(self, footsteps: list[Footstep], index: int, stance_side: str,
               stance_yaw: float, lateral_error: float, remaining: float,
               omega: float) -> bool:
        """Move `footsteps[index]` (the next touchdown) for the capture-point error
        `lateral_error` (stance axes, y to the left) with `remaining` s of single support
        left; True if it moved (the trajectory must then be re-planned)."""
        if remaining < self.min_remaining or index >= len(footsteps):
            return False
        current = footsteps[index]
        if index != self._index or current is not self._placed:
            if -outward_error(stance_side, lateral_error) <= self.threshold:
                return False
            self._index, self._nominal, self._placed, self._shift = index, current, current, 0.0
        shift = self.gain * lateral_error * math.exp(omega * remaining)
        if -outward_error(stance_side, shift) < 0.0:
            shift = 0.0                   # never toward the stance foot
        shift = max(-self.clip, min(self.clip, shift))
        if abs(shift - self._shift) <= self.resolution:
            return False
        n = self._nominal
        c, s = math.cos(stance_yaw), math.sin(stance_yaw)
        self._placed = Footstep(n.side, n.x - s * shift, n.y + c * shift, n.yaw)
        self._shift = shift
        footsteps[index] = self._placed
        return True
