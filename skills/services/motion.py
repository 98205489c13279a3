"""The arm: a planning model of the robot in its surroundings, plans, and their execution.

The model is :class:`planning.arm.RobotModel` on the robot's URDF with the
arm joints planned and the head and the gripper locked at their measured
positions (re-read before every plan, so a turned head or a closed gripper
is where the planner thinks it is). Its world is in the **base frame** and
is rebuilt from what skills hand over (:meth:`Motion.set_scene`): the
table top from the blackboard's ``TableEstimate``, the objects standing on
it from ``list[SceneObject]`` (cylinders or boxes, named ``obj:<id>``) and
the taught bins from the knowledge store (open boxes, so things can go
into them), all moved from the map frame into the base frame through the
localised base pose. Objects this service has moved since the list was
made (placed elsewhere, thrown away) are where it put them, remembered
per list: a tree that works from one observation's list, looks again in
between (another list) and comes back to the first still finds the rubbish
it threw away gone, not standing where it was first seen.

Motions are planned (IK, RRT-Connect, Cartesian segments for straight
approaches), timed by TOPP-RA within the servo map's velocity and
acceleration limits (``hardware/robots/<robot>/servos.yaml``, derated by
``SPEED``), and executed with ``arm.follow(Trajectory)``; a cancelled
token stops the arm with ``arm.stop()`` (the node's smooth stop on the
path) and raises ``Cancelled`` once it has stopped. An object in the
gripper is attached to the tool while carried.

``build(services, config)``; config ``seed`` seeds OMPL, ``timing: repeatable``
(the lockstep simulation's default) counts plan budgets in work, not wall seconds.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from executive.worker import Cancelled
from hardware.interfaces import Trajectory
from planning.arm import (IK, ArmPlanner, AxisGoal, Box, CartesianPath, Cylinder, PoseGoal, RobotModel,
                          cartesian_path, open_bin, table_top, upright_box)
from planning.failure import Reason, Result
from planning.geometry import Pose
from planning.timing import JointLimits, time_path
from skills.services.body import body
from skills.types import Pose2D, SceneObject, TableEstimate

LIMIT_MARGIN = 0.02         # rad: plans stay this far inside the joint limits the hardware node enforces
SPEED = 0.8                 # fraction of the servo map's velocity and acceleration limits used
TOOL = "gripper_tcp"
NOZZLE = "vacuum_nozzle"
POLL = 0.02                 # s between two looks at a running motion
PLACED_LISTS = 16           # object lists whose moves set_scene remembers (a round uses a few per view)
HEAD = ("head_pan_joint", "head_tilt_joint")
FINGER = "gripper_finger_joint"


class MotionError(RuntimeError):
    """A motion could not be planned or did not complete; the message says why and what to do.

    ``final``: the same job tried again would fail the same way (no pose
    reaches it, the object is too wide, a close look says it is known), so
    the skill fails for good and an enclosing retry does not spend its
    attempts on it.
    """

    def __init__(self, message: str, *, final: bool = False):
        super().__init__(message)
        self.final = final


def se2(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, z], [0, 0, 0, 1.0]])


def yaw_of(m: np.ndarray) -> float:
    return float(np.arctan2(m[1, 0], m[0, 0]))


def object_name(obj: SceneObject) -> str:
    return f"obj:{obj.id}"


def object_shape(obj: SceneObject, base_T_table: np.ndarray, pose=None, name: str | None = None):
    """The planner's shape of ``obj`` standing on the table (at ``pose`` = table x, y, yaw, default its own)."""
    x, y, yaw = pose if pose is not None else (*obj.position, obj.yaw)
    m = base_T_table @ se2(x, y, yaw)
    length, width, height = (float(v) for v in obj.size)
    name = name or object_name(obj)
    x, y, z = (float(v) for v in m[:3, 3])
    if obj.shape == "cylinder":
        return Cylinder.upright(name, x, y, z, max(length, width) / 2, height)
    return upright_box(name, x, y, z, (length, width, height), yaw_of(m))


@dataclass
class Placed:
    """Where this service has put an object since the object list was made (None: gone, e.g. binned)."""

    pose: tuple[float, float, float] | None


def ended(motion, within: float) -> bool:
    """Whether ``motion`` ended within the next ``within`` s; it returns the instant it did (a sleep
    would overshoot the end by a random part of a poll, and the run would not repeat)."""
    try:
        motion.wait(within)
        return True
    except TimeoutError:
        return False


class Motion:
    """The arm service; see the module docstring."""

    def __init__(self, arm, gripper, head, clock, localisation, knowledge, *, seed: int | None = None,
                 margin: float = 0.01, repeatable: bool = False):
        self.arm, self.gripper, self.head, self.clock = arm, gripper, head, clock
        self.localisation = localisation
        self._knowledge = knowledge
        b = body()
        self.body = b
        names = tuple(arm.joint_names)
        if names != b.arm:
            raise MotionError(f"the arm device's joints {names} are not the servo map's arm group {b.arm}")
        self.model = RobotModel(b.urdf, b.arm, locked=self._measured_locked(), margin=margin,
                                limit_margin=LIMIT_MARGIN)
        self.planner = ArmPlanner(self.model, seed=seed, repeatable=repeatable)
        self.ik = IK(self.model, TOOL)
        self.nozzle_ik = IK(self.model, NOZZLE)
        self.limits = JointLimits(SPEED * b.velocity, SPEED * b.acceleration)
        self.named = {"stow": b.stow(), "home": self.model.home()}
        self.lock = threading.RLock()
        self.table: TableEstimate | None = None
        self._objects: dict[str, SceneObject] = {}
        self._signature: tuple | None = None
        self._placed_by_list: dict[tuple, dict[str, Placed]] = {}
        self.placed: dict[str, Placed] = {}           # the current list's (set_scene)
        self.held: str | None = None
        self.tare = None                  # skills.services.weighing.Reading: the empty hand's, at stow
        self._scene_pose: Pose2D | None = None

    # ------------------------------------------------------------------ state
    def q(self) -> np.ndarray:
        """The arm's measured joint positions."""
        return np.asarray(self.arm.state().position, float)

    def _measured_locked(self) -> dict[str, float]:
        head = self.head.state()
        locked = {n: float(v) for n, v in zip(head.names, head.position) if n in HEAD}
        locked[FINGER] = float(np.clip(self.gripper.width() / 2, 0.0, self.body.gripper_max_width / 2))
        return locked

    def refresh(self) -> None:
        """Rebuild the world if the base moved since it was built (obstacles are in the base frame)."""
        p = self.localisation.pose()
        if self._scene_pose is None or np.hypot(p.x - self._scene_pose.x, p.y - self._scene_pose.y) > 1e-3 \
                or abs(p.yaw - self._scene_pose.yaw) > 1e-3:
            self.set_scene(self.table, list(self._objects.values()))
        else:
            self.sync()

    def sync(self) -> None:
        """Lock the head and the fingers where they are measured (rebuilds the model if they moved)."""
        locked = self._measured_locked()
        now = self.model.locked
        if any(abs(now.get(k, 0.0) - v) > 1e-3 for k, v in locked.items()):
            self.model.set_locked(locked)

    def base_T_map(self) -> np.ndarray:
        p = self.localisation.pose()
        return np.linalg.inv(se2(p.x, p.y, p.yaw))

    def base_T_table(self) -> np.ndarray:
        if self.table is None:
            raise MotionError("no table in the motion's world: a skill must hand over the table estimate first")
        return self.base_T_map() @ self.table.pose

    # ------------------------------------------------------------------ world
    def set_scene(self, table: TableEstimate | None, objects: list[SceneObject] | None = None) -> None:
        """Rebuild the planning world from the table, the objects on it and the taught bins."""
        with self.lock:
            objects = list(objects or [])
            signature = tuple((o.id, round(o.position[0], 4), round(o.position[1], 4)) for o in objects)
            if signature != self._signature:
                # a new list knows where things are now; one seen before keeps what was done since
                self.placed = self._placed_by_list.pop(signature, {})
                self._placed_by_list[signature] = self.placed
                while len(self._placed_by_list) > PLACED_LISTS:
                    self._placed_by_list.pop(next(iter(self._placed_by_list)))
                self._signature = signature
            self.table = table
            self._objects = {o.id: o for o in objects}
            self._scene_pose = self.localisation.pose()
            for name in list(self.model.attached):
                if name != self.held:
                    self.model.detach(name, self.q())
            self.model.clear_obstacles()
            shapes = []
            if table is not None:
                m = self.base_T_map() @ table.pose
                shapes.append(table_top("table", float(m[0, 3]), float(m[1, 3]), float(m[2, 3]),
                                        float(table.size[0]), float(table.size[1]), yaw=yaw_of(m)))
                for obj in objects:
                    if object_name(obj) == self.held:
                        continue
                    placed = self.placed.get(obj.id)
                    if placed is not None and placed.pose is None:
                        continue                        # thrown away
                    shapes.append(object_shape(obj, m, None if placed is None else placed.pose))
            shapes += self._bin_shapes()
            self.model.add_obstacles(shapes)
            self.sync()

    def _bin_shapes(self) -> list[Box]:
        k = self._knowledge()
        out = []
        base_T_map = self.base_T_map()
        for name in k.names("bins/"):
            arrays, meta = k.get(name)
            x, y = np.asarray(arrays["position"], float)[:2]
            p = base_T_map @ np.array([x, y, 0.0, 1.0])
            r, h = float(meta["radius"]), float(meta["height"])
            out += open_bin(name, float(p[0]), float(p[1]), (2 * r, 2 * r, h))
        return out

    def object(self, obj_id: str) -> SceneObject:
        return self._objects[obj_id]

    # ------------------------------------------------------------------ planning
    def solve(self, goal: PoseGoal | AxisGoal, *, frame: str = TOOL, seed=None, solutions: int = 3,
              allow=()):
        ik = self.ik if frame == TOOL else self.nozzle_ik
        return ik.solve(goal, self.q() if seed is None else seed, max_solutions=solutions, allow=allow,
                        attempts=30)

    def plan(self, goals, *, start=None, time_budget: float = 1.5):
        """A joint path from ``start`` (default: where the arm is) to any of ``goals``."""
        start = self.q() if start is None else start
        return self.planner.plan(start, goals, time_budget=time_budget)

    def line(self, start, targets, *, frame: str = TOOL, allow=(), free_spin: bool = False,
             margin: float | None = None) -> CartesianPath:
        """A straight tool motion from configuration ``start`` through ``targets`` (poses or positions)."""
        return cartesian_path(self.model, start, frame, targets, allow=allow, free_spin=free_spin, margin=margin,
                              checker=self.planner.checker)

    def time(self, waypoints, checked: bool = False) -> Trajectory:
        """TOPP-RA timing; ``checked``: the waypoints are a dense line already checked with its own
        allowed contacts (a grasp approach touching the object), so the timing must not re-check them
        against the full world (it would refuse the contacts the line is allowed)."""
        bounds = self.model.hard_limits            # what the hardware node enforces, between waypoints too
        if checked:
            timed = time_path(np.asarray(waypoints, float), self.limits, joint_names=self.model.joint_names,
                              bounds=bounds)
        else:
            timed = self.planner.time(np.asarray(waypoints, float), self.limits, bounds=bounds)
        if not timed:
            raise MotionError(f"could not time the motion within the servo limits: {timed.message}")
        t = timed.trajectory
        return Trajectory(tuple(t.joint_names), np.asarray(t.t), np.asarray(t.q), np.asarray(t.qd))

    # ------------------------------------------------------------------ execution
    def execute(self, waypoints, token, what: str = "arm motion", checked: bool = False) -> None:
        """Time and run ``waypoints``; on cancellation stop smoothly and raise ``Cancelled``.

        ``checked``: see :meth:`time` (pass it for Cartesian lines).
        """
        waypoints = np.atleast_2d(np.asarray(waypoints, float))
        if len(waypoints) < 2 or np.max(np.abs(waypoints - waypoints[0])) < 1e-4:
            return
        traj = self.time(waypoints, checked)
        if token is not None and token.cancelled:
            raise Cancelled()
        motion = self.arm.follow(traj)
        while not ended(motion, POLL):
            if token is not None and token.cancelled:
                self.arm.stop("halted")
                motion.wait()              # the smooth stop on the path
                raise Cancelled()
        if motion.state != "succeeded":
            raise MotionError(f"{what} {motion.state}: {motion.reason or 'no reason given'}")

    def move_to(self, goals, token, what: str = "arm motion", time_budget: float = 1.5) -> None:
        """Plan from here to any of ``goals`` (configurations) and go."""
        path = self.plan(goals, time_budget=time_budget)
        if not path:
            raise MotionError(f"no way to {what}: {path.message}")
        self.execute(path.waypoints, token, what)

    def move_named(self, name: str, token) -> None:
        if name not in self.named:
            raise MotionError(f"no arm pose named {name!r} (known: {', '.join(sorted(self.named))})")
        if np.max(np.abs(self.q() - self.named[name])) < 1e-3:
            return
        self.move_to(self.named[name], token, f"the {name} pose")

    def wait(self, motion, token, timeout: float = 10.0) -> str:
        """Wait for a gripper (or any) motion in robot time; raises Cancelled if the token is."""
        deadline = self.clock.now() + timeout
        while not ended(motion, POLL):
            if token is not None and token.cancelled:
                raise Cancelled()
            if self.clock.now() > deadline:
                raise MotionError(f"motion {motion.id} did not finish within {timeout:.0f} s")
        return motion.state

    def touching(self, obj: SceneObject, within: float = 0.02) -> list[SceneObject]:
        """The scene's objects that ``obj`` (held, or about to be) or the fingers touch.

        Two tests, either will do: footprints (circles of half the longest
        side) coming within ``within`` m of each other, since perception's
        run wide and neighbours that stand touching seem to overlap; and the
        planner's own shapes in contact now (within its margin), since boxes
        turned corner to corner reach further than those circles.
        """
        with self.lock:
            reach = max(obj.size[:2]) / 2 + within
            near = {o.id for o in self._objects.values() if o.id != obj.id
                    and np.hypot(o.position[0] - obj.position[0], o.position[1] - obj.position[1])
                    < reach + max(o.size[:2]) / 2}
            others = {object_name(o): o.id for o in self._objects.values() if o.id != obj.id}
            mine = {object_name(obj), *self.model.links_fixed_to(TOOL)}
            for pair in self.model.contacts(self.q()):
                for a, b in (pair, pair[::-1]):
                    if a in mine and b in others:
                        near.add(others[b])
            return [o for o in self._objects.values() if o.id in near]

    # ------------------------------------------------------------------ held objects
    def attach(self, name: str, shape) -> None:
        with self.lock:
            if name in self.model.obstacles:
                self.model.remove_obstacle(name)
            self.model.attach(name, self.q(), TOOL, shape=shape)
            self.held = name

    def detach(self) -> None:
        with self.lock:
            if self.held is not None and self.held in self.model.attached:
                self.model.detach(self.held, self.q())
            self.held = None

    def tool_pose(self, q=None) -> Pose:
        return self.model.pose(self.q() if q is None else q, TOOL)


def failure(results: list[Result], what: str) -> str:
    """One readable reason from several failed attempts (the most informative first)."""
    order = [Reason.PATH_IN_COLLISION, Reason.TIME_BUDGET, Reason.NO_IK, Reason.GOAL_IN_COLLISION,
             Reason.UNREACHABLE, Reason.START_IN_COLLISION]
    results = [r for r in results if not r.ok]
    if not results:
        return f"no way to {what}"
    results.sort(key=lambda r: order.index(r.reason) if r.reason in order else len(order))
    return f"no way to {what}: {results[0].message}"


def pose2d(p) -> Pose2D:
    return Pose2D(float(p[0]), float(p[1]), float(p[2]))


def build(services, config) -> Motion:
    return Motion(services.arm, services.gripper, services.head, services.clock, services.localisation,
                  lambda: services.knowledge, seed=config.get("seed"), repeatable=config.get("timing") == "repeatable")
