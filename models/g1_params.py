"""The Unitree G1 humanoid's numbers, defined once.

The MuJoCo model (models/g1.py), the ZMP walker (controllers/zmp_walker.py) and the
planner's walking primitive all read this file, so the plan never asks the walker for a
speed or a turn it cannot follow. The walk numbers are the recipe measured on this
machine (shared/notes/humanoid-g1-placo.md); the limits follow from them:
one step every (single support + double support) seconds, at most `max_step_length`
forward and `max_step_turn` of heading per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class G1WalkParams:
    """Walk pattern generator settings and the limits a plan must respect."""

    # --- pattern generator (placo HumanoidParameters) ---
    single_support_duration: float = 0.40   # s
    single_support_timesteps: int = 10      # LIPM planning steps per single support
    double_support_ratio: float = 0.25      # of the single support duration
    startend_double_support_ratio: float = 2.0
    planned_timesteps: int = 48             # preview horizon (x 0.04 s = 1.9 s)
    zmp_margin: float = 0.01                # m inside the sole
    # m: the single-support ZMP reference this far inside the sole centre, toward the
    # other foot, so the planned sway leaves the outer half of the sole to a push toward
    # the stance foot (0.35 m/s, 10 N s pushes: 10/16 held at 0, 13/16 at 0.03)
    zmp_inward: float = 0.03
    com_height: float = 0.62                # m, the LIPM height
    feet_spacing: float = 0.20              # m between the feet centres
    foot_height: float = 0.05               # m, swing apex
    foot_length: float = 0.16               # m, the ZMP support polygon
    foot_width: float = 0.06                # m
    trunk_pitch: float = 0.0                # rad
    # --- footsteps from a plan ---
    # m forward per step: 0.35 m/s at the 0.52 s step period, the target, where
    # the 10 N s sideways push margin holds at every phase measured.
    # benchmarks/g1_push_scan.py (3 m straight, pushed at 8 phases of a step x +-y,
    # 10 N s) and g1_speed_sweep.py (5 m straight), 2026-12-15, step period 0.52 s, with
    # push recovery (walking/step_timing.py, walking/step_adjustment.py, zmp_inward):
    #   speed m/s (step m):  0.19 (0.10) 0.25 (0.13) 0.30 (0.156) 0.35 (0.182) 0.40 (0.21)
    #   10 N s held:         16/16       16/16       15/16        16/16        15/16
    #   before (no recovery) 16/16       13/16       12/16        10/16        8/16
    # 0.35 m/s also holds all 32 cases of a 16-phase scan. With the double-support hold
    # alone (no capture stepping yet): 0.45 held 13/16, 0.50 11/16. Unpushed, 5 m walks
    # hold up to 0.60 m/s (0.65 falls).
    max_step_length: float = 0.182
    max_step_turn: float = 0.26             # rad of heading per step (15 degrees)
    preview_steps: int = 4                  # footsteps planned ahead of the current one
    replan_every: int = 2                   # steps between re-plans (drift re-plans at once)
    far_preview_coarsening: int = 3         # LIPM timesteps / k beyond the next re-plan
    step_catchup: float = 1.3               # a footstep may stretch to 1.3 nominal steps
    # --- control ---
    control_dt: float = 0.01                # s, 100 Hz kinematics solver and feedback
    physics_dt: float = 0.002               # s, MuJoCo timestep
    dcm_gain: float = 1.0                   # CoM target shift per metre of DCM error
    dcm_clip: float = 0.08                  # m, largest CoM target shift (0.05: falls at 12 N s)
    replan_threshold: float = 0.02          # m of stance-foot drift that re-anchors the steps
    # a push toward the stance foot is waited out on both feet (walking/step_timing.py):
    # beyond this outward capture-point error (m) in single support, the double support
    # after it lasts `push_hold_stretch` nominal ones
    push_hold_threshold: float = 0.03
    push_hold_stretch: float = 3.0
    # a push away from it moves the next footstep sideways (walking/step_adjustment.py):
    # by `push_step_gain` of the capture point's predicted touchdown error once that
    # error passes `push_step_threshold` (m), at most `push_step_clip` (m)
    push_step_gain: float = 0.3
    push_step_threshold: float = 0.01
    push_step_clip: float = 0.20
    # --- planner-facing limits (derived in __post_init__ when left at 0) ---
    max_speed: float = 0.0                  # m/s
    max_accel: float = 0.65                 # m/s^2: a full step-length change per step
    max_turn_rate: float = 0.0              # rad/s
    min_turn_radius: float = 0.0            # m; 0 means it can turn on the spot
    footprint_radius: float = 0.35          # m: 0.29 body and arms from above + sway
    # --- fall detection ---
    fall_pelvis_height: float = 0.45        # m, below this the robot has fallen
    fall_tilt: float = 0.70                 # rad of trunk tilt from vertical
    # --- initial crouch, before the first step (hip pitch, knee, ankle pitch) ---
    crouch: tuple[float, float, float] = (-0.35, 0.70, -0.35)

    def __post_init__(self) -> None:
        period = self.step_period
        if self.max_speed == 0.0:
            object.__setattr__(self, "max_speed", self.max_step_length / period)
        if self.max_turn_rate == 0.0:
            object.__setattr__(self, "max_turn_rate", self.max_step_turn / period)

    @property
    def double_support_duration(self) -> float:
        """placo rounds support durations to whole planning steps."""
        steps = math.floor(self.double_support_ratio * self.single_support_timesteps + 0.5)
        return steps * self.planning_dt

    @property
    def startend_double_support_duration(self) -> float:
        steps = math.floor(self.startend_double_support_ratio * self.single_support_timesteps
                           + 0.5)
        return steps * self.planning_dt

    @property
    def step_period(self) -> float:
        """Time between two footfalls: one single plus one double support."""
        return self.single_support_duration + self.double_support_duration

    @property
    def planning_dt(self) -> float:
        return self.single_support_duration / self.single_support_timesteps

    @property
    def omega(self) -> float:
        """LIPM natural frequency sqrt(g / h)."""
        return math.sqrt(9.81 / self.com_height)


@dataclass(frozen=True)
class G1JointGains:
    """Position-actuator gains, armature and damping per joint group (the measured recipe)."""

    kp: dict[str, float] = field(default_factory=lambda: {
        "hip": 1000.0, "knee": 1000.0, "waist": 1000.0, "ankle": 500.0, "arm": 80.0})
    kv: dict[str, float] = field(default_factory=lambda: {
        "hip": 20.0, "knee": 20.0, "waist": 20.0, "ankle": 10.0, "arm": 2.0})
    armature: dict[str, float] = field(default_factory=lambda: {
        "hip": 0.02, "knee": 0.02, "waist": 0.02, "ankle": 0.02, "arm": 0.005})
    damping: dict[str, float] = field(default_factory=lambda: {
        "hip": 0.2, "knee": 0.2, "waist": 0.2, "ankle": 0.2, "arm": 0.5})

    @staticmethod
    def group(joint: str) -> str:
        for key in ("hip", "knee", "ankle", "waist"):
            if key in joint:
                return key
        return "arm"


@dataclass(frozen=True)
class G1SoleParams:
    """One thin box per foot in the ankle roll link; its bottom is the URDF's sole plane."""

    half_size: tuple[float, float, float] = (0.09, 0.037, 0.005)
    center_x: float = 0.035      # m forward of the ankle roll axis
    plane_z: float = -0.035      # m, the sole plane below the ankle roll axis
    friction: float = 1.0


G1_WALK = G1WalkParams()
G1_GAINS = G1JointGains()
G1_SOLE = G1SoleParams()
