"""The mobile manipulator's numbers, defined once.

Both the MuJoCo model (models/mobile_manipulator.py) and the planner's kinematic arm
model (built by the scenario layer from these values) read this file, so the plan and
the physics can never disagree about a link length or a limit.

Arm convention (shared with planner.primitives.arm_kinematics):
- the arm's yaw axis stands at `mount_xy` in the base frame (x forward, y left), the
  shoulder pitch axis at height `shoulder_height` above the floor on that yaw axis;
- q = [yaw, shoulder, elbow, wrist]; yaw about +z (0 = forward); shoulder, elbow and
  wrist are pitch angles in the arm's vertical plane, each relative to the previous
  link, positive raising the link (shoulder 0 = upper arm horizontal);
- the grip point sits `hand` metres beyond the wrist axis along the last link;
  the gripper pitch is shoulder + elbow + wrist (0 = horizontal approach).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BaseParams:
    """A Create 2 sized differential-drive base."""

    radius: float = 0.17
    height: float = 0.09          # top of the shell above the floor
    mass: float = 3.6
    wheel_radius: float = 0.036
    wheel_separation: float = 0.235
    wheel_max_speed: float = 14.0  # rad/s, about 0.5 m/s at the rim
    max_speed: float = 0.30        # planner limit, m/s
    max_accel: float = 0.40        # m/s^2
    max_turn_rate: float = 1.0     # rad/s
    min_turn_radius: float = 0.12  # m, the planner's Dubins radius
    wheel_torque: float = 0.6      # N m, each wheel motor's stall torque (the actuator limit)
    wheel_kv: float = 0.4          # N m s/rad, wheel velocity servo gain
    wheel_mass: float = 0.12       # kg, each wheel (part of `mass`)
    caster_radius: float = 0.012   # frictionless front and rear casters


@dataclass(frozen=True)
class ArmParams:
    """An OWI-535-like arm: base yaw, shoulder, elbow, wrist pitch and a two-finger gripper."""

    mount_xy: tuple[float, float] = (0.02, 0.0)
    mount_height: float = 0.10      # yaw joint on top of the base shell
    shoulder_height: float = 0.155  # above the floor
    upper_arm: float = 0.18
    forearm: float = 0.16
    hand: float = 0.10              # wrist axis to the grip point between the fingers
    yaw_limits: tuple[float, float] = (-2.5, 2.5)
    shoulder_limits: tuple[float, float] = (-0.6, 1.9)
    elbow_limits: tuple[float, float] = (-2.6, 0.6)
    wrist_limits: tuple[float, float] = (-1.8, 1.8)
    max_joint_speed: float = 1.5    # rad/s, every joint
    link_mass: tuple[float, float, float, float] = (0.12, 0.10, 0.08, 0.06)
    joint_torque: float = 2.0       # N m, every joint
    finger_opening: float = 0.045   # each finger's travel from closed, m
    # N, each finger: a small servo gripper's squeeze. 2 N (mu 1.2) dropped a 0.3 kg box in
    # 3 of 10 passes at 0.30 m/s and a 0.5 kg one always; 5 N holds 0.5 kg (the heaviest
    # object a scenario may ask for) 20/20 at every speed to 0.30 m/s (grasp sweep).
    finger_force: float = 5.0
    stow: tuple[float, float, float, float] = (0.0, 1.5, -2.4, 1.5)
    joint_kp: float = 30.0          # N m/rad, joint position servo (gear motor + encoder)
    joint_armature: float = 0.01    # kg m^2, reflected rotor inertia through the gearbox
    link_radius: float = 0.012      # capsule radius of upper arm and forearm
    finger_mass: float = 0.015      # kg, each finger
    finger_kp: float = 300.0        # N/m, finger position servo; saturates at finger_force

    @property
    def joint_limits(self) -> tuple[tuple[float, float], ...]:
        return (self.yaw_limits, self.shoulder_limits, self.elbow_limits, self.wrist_limits)


@dataclass(frozen=True)
class ManipulationParams:
    """How the grasp unfolds in tau (the task's completion, 0..1) and its limits."""

    duration: float = 3.0            # s for tau to go 0 -> 1 at full rate
    # m/s while manipulating: the planner may choose any speed up to it. Measured by
    # benchmarks/grasp_speed_sweep.py (2026-12-15, 20 straight passes per speed: object
    # +-2 cm off the plan, lateral 0.25-0.30 m, box 3-6 cm wide, grasp window anywhere the
    # planner's reach check accepts; success from MuJoCo state):
    #   speed m/s           0.05  0.10  0.15  0.20  0.25  0.30
    #   50 g   success     20/20 20/20 20/20 20/20 20/20 20/20
    #          grasp s      3.41  3.40  3.41  3.41  3.41  3.41  (reach start to lifted hold)
    #          rel. m/s    0.009 0.007 0.008 0.008 0.008 0.007  (hand to object at closure)
    #   0.5 kg success     20/20 20/20 20/20 20/20 20/20 20/20
    #          grasp s      3.73  3.72  3.77  3.80  3.87  3.91
    # (and 20/20 at 0.35-0.50 m/s with 50 g), so the table allows cruise speed (0.30). The
    # value stays 1 cm/s under it: with the cap equal to the locomotion's cruise speed the
    # current planner found no plan for mm_table_grasp in 3 of seeds 0-3 (0.29: 4 of 4).
    max_base_speed: float = 0.29
    # m while manipulating: the arm tracks the object in the world frame with the base's
    # measured twist fed forward, so an arc that bends a pass around the pillar in
    # mm_table_grasp costs it nothing (8/8 both modes, 2026-12-15); 0.8 m ruled them out
    min_turn_radius: float = 0.4
    # from here on the hand must be able to reach the object; before, the arm unfolds, so
    # a moving base may start the task up to v engage_tau duration beyond the reach (the
    # sweep's passes at 0.30 m/s start 0.70 m before the object)
    engage_tau: float = 0.55
    close_tau: float = 0.80          # fingers close between close_tau and 1
    lift_height: float = 0.05        # carried this far above the table after tau = 1
    reach_margin: float = 0.90       # planner uses this share of the geometric reach
    pregrasp_distance: float = 0.07  # m short of the object centre, along the approach


@dataclass(frozen=True)
class MobileManipulatorParams:
    base: BaseParams = BaseParams()
    arm: ArmParams = ArmParams()
    manipulation: ManipulationParams = ManipulationParams()

    @property
    def max_arm_reach(self) -> float:
        a = self.arm
        return a.upper_arm + a.forearm + a.hand


MOBILE_MANIPULATOR = MobileManipulatorParams()


def wheel_speeds(v: float, omega: float, base: BaseParams = MOBILE_MANIPULATOR.base):
    """Unicycle (v, omega) to (left, right) wheel angular speeds in rad/s."""
    half = base.wheel_separation / 2
    left = (v - omega * half) / base.wheel_radius
    right = (v + omega * half) / base.wheel_radius
    return left, right


