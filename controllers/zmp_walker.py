"""The G1's closed-loop ZMP walker: the names other packages import.

The walker lives in `controllers.walking` (one piece per module); this module keeps the
import path the simulation, the arm controller, the scenarios and the tests use.
"""

from controllers.walking.footsteps import Footstep, clip_step, plan_footsteps
from controllers.walking.placo_bridge import CTRL_QUANTUM, QPOS_QUANTUM, TORQUE_QUANTUM
from controllers.walking.upper_body import REACH_POSTURE_WEIGHT
from controllers.walking.walkable import PlanNotWalkable, check_walkable
from controllers.walking.walker import FEEDBACK_PATHS, ZmpWalker

__all__ = [
    "CTRL_QUANTUM",
    "FEEDBACK_PATHS",
    "QPOS_QUANTUM",
    "REACH_POSTURE_WEIGHT",
    "TORQUE_QUANTUM",
    "Footstep",
    "PlanNotWalkable",
    "ZmpWalker",
    "check_walkable",
    "clip_step",
    "plan_footsteps",
]
