"""Task success judged from MuJoCo state alone, never from what the controllers intended.

During the run a RunMonitor watches every physics step for robot-obstacle contacts (each
new touching pair counts once as a collision) and for divergence (NaN or huge
accelerations, MuJoCo warnings). At the end `judge` checks the object (lifted >= 2 cm above
its initial height and touched by both finger pads) and the base (within the goal
tolerance). When several things went wrong the reason reported is the first of

    diverged > timeout > fell > collision > object_dropped > goal_missed

because a diverged or unfinished run says nothing trustworthy about the rest, and a hit
obstacle is the most serious failure of a run that did finish. For a locomotion-only
scenario (goal.tau == 0) the object is not judged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import mujoco
import numpy as np

from models.mobile_manipulator import BASE_BODY, FINGER_PADS, base_pose
from models.scene import Scenario
from models.world import OBJECT_BODY, OBJECT_GEOM, OBSTACLE_PREFIX, contact_sensor_name
from sim.contacts import contacts_between
from sim.result import ExecutionResult

LIFT_THRESHOLD = 0.02    # m above the object's initial height
MAX_QACC = 1e5           # beyond this the integration is not physics any more
FALL_TILT = 0.5          # rad of base tilt that counts as tipped over
HOLD_DIST = 1e-3         # m: a pad listed nearer than this to the object touches it
_WARNINGS = np.array([int(w) for w in (
    mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL)])


def robot_geom_mask(model: mujoco.MjModel, root: str = BASE_BODY) -> np.ndarray:
    """Geoms on bodies in the robot's subtree."""
    root_id = model.body(root).id
    in_tree = np.zeros(model.nbody, dtype=bool)
    for b in range(model.nbody):  # parents come before children in MuJoCo's body order
        in_tree[b] = b == root_id or (b > 0 and in_tree[model.body_parentid[b]])
    return in_tree[model.geom_bodyid]


def _sensor_slice(model: mujoco.MjModel, root: str, obstacle: np.ndarray) -> slice | None:
    """The sensordata slice of the contact sensors covering every obstacle for `root`, or
    None when any is missing or they are not side by side (then each step reads the
    contact list): a slice, because a view of sensordata must follow every step."""
    index = []
    for g in np.flatnonzero(obstacle):
        name = contact_sensor_name(root, model.geom(int(g)).name)
        sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if sensor < 0:
            return None
        index.append(int(model.sensor_adr[sensor]))
    if not index or index != list(range(index[0], index[0] + len(index))):
        return None
    return slice(index[0], index[0] + len(index))


def obstacle_geom_mask(model: mujoco.MjModel) -> np.ndarray:
    names = [model.geom(g).name for g in range(model.ngeom)]
    return np.array([n.startswith(OBSTACLE_PREFIX) for n in names], dtype=bool)


class _Views(NamedTuple):
    data: mujoco.MjData
    gate: memoryview | None   # the contact sensors' counts
    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray
    warnings: np.ndarray      # warning counters, by mjtWarning
    any_warning: memoryview   # the same counters


@dataclass
class RunMonitor:
    """Per-step physics watch: collisions (counted by onset) and divergence, for the
    robot whose bodies hang below `root` (the base, or the humanoid's pelvis).

    When the world carries the contact sensors of models/world.py for this root (one per
    obstacle), a step with no robot-obstacle contact costs one look at their counts; the
    contact list is read only when one of them is non-zero or a pair was touching.
    Without them every step reads the contact list.
    """

    model: mujoco.MjModel
    root: str = BASE_BODY
    collisions: int = 0
    diverged: bool = False
    divergence_reason: str = ""
    contact_pairs: set[tuple[int, int]] = field(default_factory=set)
    _touching: set[tuple[int, int]] = field(default_factory=set)

    def __post_init__(self) -> None:
        robot = robot_geom_mask(self.model, self.root)
        obstacle = obstacle_geom_mask(self.model)
        # pair table: True where a contact between the two geoms is a collision
        self._hits = np.outer(robot, obstacle) | np.outer(obstacle, robot)
        self._any_obstacle = bool(obstacle.any())
        self._gate = _sensor_slice(self.model, self.root, obstacle)
        self._views: _Views | None = None

    @property
    def touching(self) -> frozenset[tuple[int, int]]:
        """The robot-obstacle geom pairs in contact after the last step."""
        return frozenset(self._touching)

    def _bind_views(self, data: mujoco.MjData) -> _Views:
        """Views into `data` (its arrays never move); the per-step callers rebuild them
        only when handed another data."""
        gate = None if self._gate is None else memoryview(data.sensordata[self._gate])
        warnings = data.warning.number
        self._views = _Views(data, gate, data.qpos, data.qvel, data.qacc, warnings,
                             memoryview(warnings))
        return self._views

    def after_step(self, data: mujoco.MjData) -> None:
        """Count robot-obstacle contact pairs that start touching in this step."""
        if not self._any_obstacle:
            return
        if not self._touching:
            views = self._views
            if views is None or views.data is not data:
                views = self._bind_views(data)
            if views.gate is not None and not any(views.gate):
                return
        now: set[tuple[int, int]] = set()
        if data.ncon:
            geom = data.contact.geom
            hit = self._hits[geom[:, 0], geom[:, 1]]
            if hit.any():
                hit &= data.contact.dist <= 0.0
                now = {(int(min(a, b)), int(max(a, b))) for a, b in geom[hit]}
        if now or self._touching:
            new = now - self._touching
            self.collisions += len(new)
            self.contact_pairs |= new
            self._touching = now

    def check_divergence(self, data: mujoco.MjData) -> bool:
        v = self._views
        if v is None or v.data is not data:
            v = self._bind_views(data)
        # fast path, once per tick: sums of squares are finite and small only if every
        # entry is, and no warning at all means none of the bad ones
        state = v.qpos.dot(v.qpos) + v.qvel.dot(v.qvel)
        if (math.isfinite(state) and v.qacc.dot(v.qacc) <= MAX_QACC * MAX_QACC
                and not any(v.any_warning)):
            return self.diverged
        if not (np.isfinite(v.qpos).all() and np.isfinite(v.qvel).all()):
            self.diverged, self.divergence_reason = True, "non-finite state"
        elif np.abs(v.qacc).max(initial=0.0) > MAX_QACC:
            self.diverged, self.divergence_reason = True, "acceleration beyond bound"
        elif v.warnings[_WARNINGS].any():
            self.diverged, self.divergence_reason = True, "MuJoCo warning"
        return self.diverged

    def collision_names(self) -> list[tuple[str, str]]:
        return [(self.model.geom(a).name, self.model.geom(b).name) for a, b in
                sorted(self.contact_pairs)]


def object_held(model: mujoco.MjModel, data: mujoco.MjData) -> bool:
    """Both finger pads touch the object right now."""
    pads = {model.geom(p).id for p in FINGER_PADS}
    touched = contacts_between(data, (model.geom(OBJECT_GEOM).id,), pads, max_dist=HOLD_DIST)
    return {pad for _, pad in touched} == pads


def base_tilt(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Angle between the base's up axis and the world's."""
    z = data.xmat[model.body(BASE_BODY).id].reshape(3, 3)[:, 2]
    return float(np.arccos(np.clip(z[2], -1.0, 1.0)))


def judge(scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData,
          monitor: RunMonitor, object_initial: np.ndarray | None, timed_out: bool,
          wall_time_s: float) -> ExecutionResult:
    """The execution block of the result file, from the final MuJoCo state."""
    pose = base_pose(model, data)
    goal_error = float(np.hypot(pose[0] - scenario.goal.x, pose[1] - scenario.goal.y))
    fell = base_tilt(model, data) > FALL_TILT
    manipulate = scenario.goal.tau > 0.0 and scenario.object is not None
    object_final, held, lifted = None, False, False
    if object_initial is not None:
        object_final = data.xpos[model.body(OBJECT_BODY).id].copy()
        held = object_held(model, data)
        lifted = bool(object_final[2] >= object_initial[2] + LIFT_THRESHOLD)

    return verdict(scenario.goal.tolerance, data, monitor, pose, goal_error, wall_time_s,
                   timed_out=timed_out, fell=fell,
                   object_missed=manipulate and not (held and lifted), held=held,
                   object_initial=object_initial, object_final=object_final)


def verdict(goal_tolerance: float, data: mujoco.MjData, monitor: RunMonitor, pose: np.ndarray,
            goal_error: float, wall_time_s: float, *, timed_out: bool, fell: bool,
            object_missed: bool, held: bool, object_initial: np.ndarray | None,
            object_final: np.ndarray | None) -> ExecutionResult:
    """Both robots' result block, with the first failure in the documented order
    diverged > timeout > fell > collision > object_dropped > goal_missed."""
    checks = (
        ("diverged", monitor.diverged),
        ("timeout", timed_out),
        ("fell", fell),
        ("collision", monitor.collisions > 0),
        ("object_dropped", object_missed),
        ("goal_missed", not goal_error <= goal_tolerance),
    )
    failure = next((name for name, bad in checks if bad), None)
    return ExecutionResult(
        success=failure is None, failure=failure, sim_time_s=float(data.time),
        wall_time_s=float(wall_time_s), final_base=[float(p) for p in pose],
        goal_error_m=goal_error if np.isfinite(goal_error) else float("nan"),
        object_initial=None if object_initial is None else [float(v) for v in object_initial],
        object_final=None if object_final is None else [float(v) for v in object_final],
        object_held=bool(held), fell=bool(fell), collisions=int(monitor.collisions))
