"""The G1's side of online replanning (sim/replanning.py): its measured state, the object
held or not, a grasp started over, a balanced stop and a plan switch.

A walking robot cannot brake on the spot: `hold` ends the gait at its next double
support (the swing foot lands, the other squares up beside it, controllers/walking's
`stop`), and the replanner plans only once the walk `stopped`, the G1 standing on both
feet; while it plans the G1 stands there for the planner's wall time. The new plan
starts at the measured pelvis pose and is walked from where the feet stand
(walker.switch_plan). A replanned plan the walker cannot follow (check_walkable) counts
as no plan.

What the G1 watches differs from the mobile manipulator's: its hand re-targets the
measured object every tick, so a moved object invalidates the plan only when the rest of
the plan's descent window (engage_tau to close_tau) never brings the shoulder within the
arm's `descend_reach` of it (`plan_reaches`; the arm does not go down beyond it). On
humanoid_remove_object, once the robot walks, a stop costs two steps and the planning
time, while the old pass still takes most boxes its shoulder comes within reach of.
Before it has taken a step (the campaign's moves at t = 0, stale perception) any move
beyond the threshold is replanned: a pass made for the old box at the edge of the arm's
reach knocked boxes moved 7-8 cm deeper off the table, and the planner, whose reach
grids are solved at the hand's grip height (sim/robots/humanoid.py), takes them.
The other numbers (`HUMANOID_REPLAN`): a stop takes up to two steps and an end double
support; and the arm gives a grasp up soon after the plan's window ends, so a missed
grasp is seen then, not seconds later when the robot has walked on.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from models.g1_params import G1_WALK
from models.scene import Scenario
from models.world import OBJECT_BODY, OBJECT_GEOM
from planner.plan import Plan
from sim.humanoid_metrics import object_held, pelvis_pose
from sim.replanning import PlanFunction, Replanned, Replanner, ReplanSettings

if TYPE_CHECKING:
    from controllers.humanoid import HumanoidController

CLEARANCE = 0.03  # m around the footprint when checking the rest of a plan (the planner's)
FLOATING_BASE = "floating_base"

HUMANOID_REPLAN = ReplanSettings(
    object_threshold=0.03,   # m: the hand's own re-targeting absorbs less
    tracking_bound=0.30,     # m: a nominal walk lags its plan by up to 0.14 m at the start
    grasp_check_delay=0.6,
    grasp_overdue=0.8,       # s after the plan's tau = 1 (the arm gives up at 1.5 s)
    max_brake_time=4.0,      # s: the rest of a step, one more, an end double support
    max_replans=3,
)


class HumanoidReplanTarget:
    """sim/replanning.ReplanTarget for HumanoidController."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData,
                 controller: HumanoidController):
        self.model, self.data, self.controller = model, data, controller
        self.footprint_radius = G1_WALK.footprint_radius + CLEARANCE
        obj = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        self._obj = obj if obj >= 0 else None
        self._dof = int(model.jnt_dofadr[model.joint(FLOATING_BASE).id])
        from models.g1_arm import G1_MANIPULATION

        self._engage_tau = G1_MANIPULATION.engage_tau
        self._object_geom = (model.geom(OBJECT_GEOM).id if self._obj is not None else None)
        root = model.body_rootid[model.body("pelvis").id]
        robot_bodies = np.flatnonzero(model.body_rootid == root)
        self._robot_geoms = set(np.flatnonzero(np.isin(model.geom_bodyid, robot_bodies)).tolist())
        self._touched = False  # the robot has touched the object since the grasp began
        # shoulders in the pelvis' floor frame (their height from the floor) as it stands
        pelvis = model.body("pelvis").id
        R = data.xmat[pelvis].reshape(3, 3)
        self._shoulder = {}
        for side in ("left", "right"):
            p = data.xpos[model.body(f"{side}_shoulder_pitch_link").id]
            local = R.T @ (p - data.xpos[pelvis])
            self._shoulder[side] = np.array([local[0], local[1], p[2]])
        arm = controller.arm
        self._reach = None if arm is None else arm.s.descend_reach
        self._touch_above = None if arm is None else (
            float(model.geom_size[model.geom(OBJECT_GEOM).id][2]) + arm.s.hand_depth)

    def base_state(self) -> tuple[float, float, float, float]:
        """Measured pelvis (x, y, yaw) and its speed along the heading."""
        x, y, theta = (float(v) for v in pelvis_pose(self.model, self.data))
        vx, vy = self.data.qvel[self._dof:self._dof + 2]
        return x, y, theta, float(vx * math.cos(theta) + vy * math.sin(theta))

    def plan_time(self, t: float) -> float:
        return self.controller.plan_time(t)

    def reference_xy(self, t: float) -> tuple[float, float]:
        ref = self.controller.plan.at(self.plan_time(t))
        return ref.x, ref.y

    def planned_tau(self, t: float) -> float:
        return float(self.controller.plan.at(self.plan_time(t)).tau)

    def achieved_tau(self) -> float:
        arm = self.controller.arm
        return 0.0 if arm is None else float(arm.tau)

    def reaching(self) -> bool:
        """Descending onto the object, or the robot has touched it already (then any move
        of it is the hand's doing, not a stale perception)."""
        if not self._touched and self._obj is not None:
            self._touched = self._touching_object()
        return self._touched or self.achieved_tau() >= self._engage_tau

    def _touching_object(self) -> bool:
        contact, robot, obj = self.data.contact, self._robot_geoms, self._object_geom
        for i in range(self.data.ncon):
            g1, g2 = int(contact.geom[i, 0]), int(contact.geom[i, 1])
            if (g1 == obj and g2 in robot) or (g2 == obj and g1 in robot):
                return True
        return False

    def plan_reaches(self, obj: np.ndarray, t: float) -> bool:
        """Some pose of the rest of the plan's descent window (engage_tau to close_tau)
        puts the shoulder on the object's side within descend_reach of the point the
        hand touches the object at; never while the robot still stands at the plan's
        start, where a replan costs only the planning time and gives a pass made for
        where the object is (see the module docstring)."""
        if self._reach is None or self._at_start(t):
            return False
        from models.g1_arm import G1_MANIPULATION as m

        plan = self.controller.plan
        window = ((plan.tau >= m.engage_tau) & (plan.tau <= m.close_tau)
                  & (plan.t >= self.plan_time(t) - 1e-9))
        if not window.any():
            return False
        x, y, th = plan.x[window], plan.y[window], plan.theta[window]
        lateral = -math.sin(th[0]) * (obj[0] - x[0]) + math.cos(th[0]) * (obj[1] - y[0])
        sx, sy, sz = self._shoulder["left" if lateral >= 0.0 else "right"]
        dx = obj[0] - (x + np.cos(th) * sx - np.sin(th) * sy)
        dy = obj[1] - (y + np.sin(th) * sx + np.cos(th) * sy)
        dz = obj[2] + self._touch_above - sz
        return bool(np.sqrt(dx ** 2 + dy ** 2 + dz ** 2).min() <= self._reach)

    def _at_start(self, t: float) -> bool:
        return self.plan_time(t) <= float(self.controller.plan.t[0]) + 1e-9

    def object_position(self) -> np.ndarray | None:
        return None if self._obj is None else self.data.xpos[self._obj].copy()

    def holding(self) -> bool:
        return self._obj is not None and object_held(self.data, self.controller.grasp)

    def restart_grasp(self) -> None:
        self._touched = False
        self.controller.restart_grasp(float(self.data.time))

    def stopped(self, t: float) -> bool:
        """The walk has come to its stop: both feet down, the references at rest."""
        return self.controller.walker.standing(t)

    def switch_plan(self, plan: Plan, t_start: float) -> None:
        self.controller.switch_plan(plan, t_start)

    def hold(self, t: float) -> None:
        self.controller.hold(t)


def walkable(plan_function: PlanFunction) -> PlanFunction:
    """`plan_function` whose plans the walker cannot follow are no plan."""
    from controllers.zmp_walker import PlanNotWalkable, check_walkable

    def replan(scenario: Scenario, index: int) -> Replanned:
        replanned = plan_function(scenario, index)
        if replanned.plan.found:
            try:
                check_walkable(replanned.plan, G1_WALK)
            except PlanNotWalkable as error:
                return Replanned(Plan.not_found(), replanned.tree_states,
                                 replanned.tree_parents, refused=f"not walkable: {error}")
        return replanned

    return replan


def humanoid_replanner(model: mujoco.MjModel, data: mujoco.MjData, scenario: Scenario,
                       plan: Plan, controller: HumanoidController, plan_function: PlanFunction,
                       recorder: object | None = None,
                       settings: ReplanSettings | None = None) -> Replanner:
    target = HumanoidReplanTarget(model, data, controller)
    return Replanner(controller, target, scenario, plan, walkable(plan_function),
                     settings or HUMANOID_REPLAN, recorder)
