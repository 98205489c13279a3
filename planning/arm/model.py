"""The robot model: URDF kinematics through Pinocchio, collisions through coal.

One :class:`RobotModel` is one planning group of one robot in one world:

- **Reduced kinematics.** The URDF is loaded whole, then every joint outside
  the planning group (head, gripper fingers, mimic joints) is locked at a
  reference value and folded into a fixed frame (``pin.buildReducedModel``).
  Configurations ``q`` are then arrays over the group's joints only, in the
  order given. Call :meth:`set_locked` when a locked joint moves (the head
  turns, the gripper closes): it rebuilds the reduced model.
- **Collision model.** The URDF's collision geometry (meshes become their
  convex hulls, which is what the planner should avoid anyway and ~3x
  cheaper), plus world obstacles (:mod:`planning.arm.obstacles`) and objects
  held in the gripper (:meth:`attach`). Self-collision pairs skip links that
  touch by design (URDF parent and child), links rigidly fixed to each other
  after the reduction, and the SRDF's ``<disable_collisions>`` list.
  Obstacle pairs are added explicitly for every moving link: Pinocchio's
  ``addAllCollisionPairs`` would miss obstacles on the universe joint.
- **Margins.** ``margin`` pads robot-obstacle pairs (coal's security margin)
  for planning; ``self_margin`` pads self-collision pairs. Queries can ask
  for a different margin (``margin=0.0`` is the exact, unpadded model used
  for the final dense re-check).

coal is the ground truth. The planner searches with the faster sphere model
(:mod:`planning.arm.spheres`, built from this model and resynchronised
through :attr:`version`), then re-checks its answer here.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import coal
import numpy as np
import pinocchio as pin

from planning.arm.description import Semantics, UrdfTree, find_srdf, read_srdf, read_urdf
from planning.arm.obstacles import Box, Cylinder, Shape, Sphere
from planning.failure import PlanningError
from planning.geometry import Pose

Allow = Iterable[str | tuple[str, str]]


def _closest(name: str, options: Iterable[str]) -> str:
    near = difflib.get_close_matches(name, list(options), n=3)
    return f"; did you mean {', '.join(map(repr, near))}?" if near else ""


def coal_shape(shape: Shape) -> coal.CollisionGeometry:
    if isinstance(shape, Box):
        return coal.Box(*shape.size)
    if isinstance(shape, Cylinder):
        return coal.Cylinder(shape.radius, shape.length)
    if isinstance(shape, Sphere):
        return coal.Sphere(shape.radius)
    raise PlanningError(f"unsupported obstacle type {type(shape).__name__}: use Box, Cylinder or Sphere")


@dataclass(frozen=True)
class Attached:
    """An object carried by the robot: ``shape.pose`` is relative to joint ``joint``'s frame."""

    shape: Shape
    frame: str
    joint: int
    touch_links: frozenset[str]


class RobotModel:
    """A planning group of a URDF robot among obstacles; see the module docstring.

    ``joints`` names the planning group (or ``group`` names an SRDF group);
    ``locked`` gives values for joints outside it (default: the SRDF state
    named ``home`` where it has them, else zero clipped into the limits).
    ``srdf=None`` uses ``<urdf stem>.srdf`` beside the URDF if present.
    ``package_dirs`` resolve ``package://`` mesh paths (the URDF's folder and
    its parent, and ``ROS_PACKAGE_PATH``, are always searched).
    """

    def __init__(
        self,
        urdf: str | os.PathLike,
        joints: Iterable[str] | None = None,
        *,
        group: str | None = None,
        srdf: str | os.PathLike | None = None,
        package_dirs: Iterable[str | os.PathLike] = (),
        locked: dict[str, float] | None = None,
        margin: float = 0.01,
        self_margin: float = 0.0,
        limit_margin: float = 0.0,
    ):
        self.urdf = Path(urdf).resolve()
        self.tree: UrdfTree = read_urdf(self.urdf)
        srdf_path = Path(srdf).resolve() if srdf is not None else find_srdf(self.urdf)
        self.semantics: Semantics = read_srdf(srdf_path, self.tree) if srdf_path else Semantics()
        if margin < 0 or self_margin < 0:
            raise PlanningError(f"margins must be >= 0, got margin={margin}, self_margin={self_margin}")
        self.margin = float(margin)
        self.self_margin = float(self_margin)
        self.limit_margin = float(limit_margin)
        dirs = [str(self.urdf.parent), str(self.urdf.parent.parent), *map(str, package_dirs)]
        dirs += [d for d in os.environ.get("ROS_PACKAGE_PATH", "").split(":") if d]
        self._package_dirs = dirs
        try:
            self._full = pin.buildModelFromUrdf(str(self.urdf))
            self._full_geom = pin.buildGeomFromUrdf(self._full, str(self.urdf), pin.GeometryType.COLLISION,
                                                    package_dirs=dirs)
        except (RuntimeError, ValueError, OSError) as exc:
            raise PlanningError(f"malformed URDF {self.urdf}: Pinocchio could not load it ({exc}); "
                                f"check joint and link definitions and that mesh files resolve "
                                f"(searched {dirs})") from None
        self.joint_names = self._resolve_group(joints, group)
        for g in self._full_geom.geometryObjects:  # meshes -> convex hulls
            if isinstance(g.geometry, coal.BVHModelBase):
                g.geometry.buildConvexRepresentation(False)
                g.geometry = g.geometry.convex
        self._locked = self._default_locked()
        self._locked.update(self._check_locked(locked or {}))
        self._obstacles: dict[str, Shape] = {}
        self._attached: dict[str, Attached] = {}
        self.version = 0
        self._build_reduced()

    # ------------------------------------------------------------------ set-up
    def _resolve_group(self, joints, group) -> list[str]:
        if joints is not None and group is not None:
            raise PlanningError("give either joints or group, not both")
        if group is not None:
            if group not in self.semantics.groups:
                raise PlanningError(f"no planning group {group!r} in {self.semantics.path or 'any SRDF'}"
                                    f"{_closest(group, self.semantics.groups)}")
            joints = self.semantics.groups[group]
        if joints is None:
            joints = [self._full.names[i] for i in range(1, self._full.njoints)
                      if self._full.names[i] not in self.tree.mimics]
        joints = list(joints)
        known = list(self._full.names)[1:]
        for name in joints:
            if name not in known:
                raise PlanningError(f"{self.urdf.name} has no movable joint {name!r}{_closest(name, known)}")
            j = self._full.joints[self._full.getJointId(name)]
            if j.nq != 1 or j.nv != 1:
                raise PlanningError(f"joint {name!r} of {self.urdf.name} is a {j.shortname()} "
                                    f"(nq={j.nq}); plan with revolute or prismatic joints only "
                                    f"(give a continuous joint limits to make it revolute)")
        if len(set(joints)) != len(joints):
            raise PlanningError(f"planning joints listed twice: {joints}")
        return joints

    def _default_locked(self) -> dict[str, float]:
        values = {}
        for states in self.semantics.states.values():
            values.update(states.get("home", {}))
        out = {}
        for i in range(1, self._full.njoints):
            name = self._full.names[i]
            if self._full.joints[i].nq != 1 or name in self.joint_names:
                continue
            k = self._full.joints[i].idx_q
            lo, hi = self._full.lowerPositionLimit[k], self._full.upperPositionLimit[k]
            out[name] = float(np.clip(values.get(name, 0.0), lo, hi))
        return out

    def _check_locked(self, locked: dict[str, float]) -> dict[str, float]:
        known = [n for n in self._locked_names()]
        for name in locked:
            if name not in known:
                raise PlanningError(f"cannot lock {name!r}: not a non-planning joint of {self.urdf.name}"
                                    f"{_closest(name, known)}")
        return {k: float(v) for k, v in locked.items()}

    def _locked_names(self) -> list[str]:
        return [self._full.names[i] for i in range(1, self._full.njoints) if self._full.names[i] not in self.joint_names]

    def set_locked(self, values: dict[str, float]) -> None:
        """Move joints outside the planning group (head, gripper) and rebuild the reduced model."""
        self._locked.update(self._check_locked(values))
        self._build_reduced()

    @property
    def locked(self) -> dict[str, float]:
        return dict(self._locked)

    def _reference(self) -> np.ndarray:
        q = pin.neutral(self._full)
        values = dict(self._locked)
        for follower, m in self.tree.mimics.items():  # mimic joints follow their leader
            if m.joint in values:
                values[follower] = m.multiplier * values[m.joint] + m.offset
        for name, v in values.items():
            if self._full.existJointName(name):
                j = self._full.joints[self._full.getJointId(name)]
                if j.nq == 1:
                    q[j.idx_q] = v
        return q

    def _build_reduced(self) -> None:
        lock = [self._full.getJointId(n) for n in self._locked_names()]
        model, geom = pin.buildReducedModel(self._full, self._full_geom, lock, self._reference())
        # Pinocchio orders joints depth-first; ours follow the caller's order:
        # q_pinocchio[perm] = q.
        self.perm = np.array([model.joints[model.getJointId(n)].idx_q for n in self.joint_names])
        self.model, self._robot_geom = model, geom
        self.data = model.createData()
        # IK and planning keep limit_margin (rad) clear of each limit: a path timed through a
        # configuration right at a limit bulges past it between its samples.
        self.lower = model.lowerPositionLimit[self.perm] + self.limit_margin
        self.upper = model.upperPositionLimit[self.perm] - self.limit_margin
        self.hard_limits = (model.lowerPositionLimit[self.perm].copy(), model.upperPositionLimit[self.perm].copy())
        self.velocity_limits = model.velocityLimit[self.perm].copy()
        self._owner_link = [model.frames[g.parentFrame].name for g in geom.geometryObjects]
        self._self_pairs = self._compute_self_pairs()
        self._rebuild_geometry()

    def _compute_self_pairs(self) -> list[tuple[int, int]]:
        objs = self._robot_geom.geometryObjects
        adjacent = self.tree.adjacent_links()
        pairs = []
        for i in range(len(objs)):
            for j in range(i + 1, len(objs)):
                li, lj = self._owner_link[i], self._owner_link[j]
                if objs[i].parentJoint == objs[j].parentJoint:  # rigid w.r.t. each other
                    continue
                key = frozenset((li, lj))
                if li == lj or key in adjacent or key in self.semantics.disabled:
                    continue
                pairs.append((i, j))
        return pairs

    # ---------------------------------------------------------- world changes
    def _touch(self) -> None:
        self.version += 1
        self._rebuild_geometry()

    def add_obstacle(self, shape: Shape) -> None:
        """Add (or replace) a world obstacle, keyed by its name."""
        self._admit(shape)
        self._obstacles[shape.name] = shape
        self._touch()

    def add_obstacles(self, shapes: Iterable[Shape]) -> None:
        """Add several obstacles with one rebuild of the collision model."""
        for shape in shapes:
            self._admit(shape)
            self._obstacles[shape.name] = shape
        self._touch()

    def _admit(self, shape: Shape) -> None:
        coal_shape(shape)
        if shape.name in self._attached:
            raise PlanningError(f"{shape.name!r} is held by the robot; detach it before adding it to the world")
        if shape.name in self.link_names:
            raise PlanningError(f"obstacle name {shape.name!r} is a link of {self.urdf.name}; pick another name")

    def update_obstacle(self, name: str, pose: Pose) -> None:
        self._obstacles[self._known(name)] = self._obstacles[name].moved(pose)
        self._touch()

    def remove_obstacle(self, name: str) -> None:
        del self._obstacles[self._known(name)]
        self._touch()

    def clear_obstacles(self) -> None:
        self._obstacles.clear()
        self._touch()

    def _known(self, name: str) -> str:
        if name not in self._obstacles:
            raise PlanningError(f"no obstacle named {name!r}{_closest(name, self._obstacles)}")
        return name

    @property
    def obstacles(self) -> dict[str, Shape]:
        return dict(self._obstacles)

    @property
    def attached(self) -> dict[str, Attached]:
        return dict(self._attached)

    def attach(self, name: str, q, frame: str, touch_links: Iterable[str] | None = None,
               shape: Shape | None = None) -> None:
        """Carry obstacle ``name`` with ``frame`` from configuration ``q`` on (a grasp).

        The object keeps its pose relative to the frame at ``q``. It may touch
        ``touch_links`` (default: every link rigidly fixed to ``frame``, i.e.
        the gripper) but nothing else. Give ``shape`` (posed in the world at
        ``q``) to attach something that is not a world obstacle.
        """
        if shape is None:
            shape = self._obstacles.pop(self._known(name))
        elif shape.name != name:
            shape = dataclasses.replace(shape, name=name)
        fid = self.frame_id(frame)
        joint = self.model.frames[fid].parentJoint
        world_T_joint = self._joint_pose(q, joint)
        local = shape.moved(world_T_joint.inverse() @ shape.pose)
        touch = frozenset(touch_links) if touch_links is not None else frozenset(self.links_fixed_to(frame))
        self._attached[name] = Attached(local, frame, joint, touch)
        self._touch()

    def detach(self, name: str, q) -> Shape:
        """Put a held object back into the world where it is at ``q`` (a release)."""
        if name not in self._attached:
            raise PlanningError(f"nothing named {name!r} is attached{_closest(name, self._attached)}")
        a = self._attached.pop(name)
        shape = a.shape.moved(self._joint_pose(q, a.joint) @ a.shape.pose)
        self._obstacles[name] = shape
        self._touch()
        return shape

    def _rebuild_geometry(self) -> None:
        gm = self._robot_geom.copy()
        n_robot = len(gm.geometryObjects)
        for shape in self._obstacles.values():
            gm.addGeometryObject(pin.GeometryObject(shape.name, 0, 0, pin.SE3(shape.pose.matrix), coal_shape(shape)))
        for name, a in self._attached.items():
            frame = self.model.getFrameId(a.frame)
            gm.addGeometryObject(pin.GeometryObject(name, a.joint, frame, pin.SE3(a.shape.pose.matrix),
                                                    coal_shape(a.shape)))
        self._owners = self._owner_link + list(self._obstacles) + list(self._attached)
        n_obs = len(self._obstacles)
        moving = [i for i in range(n_robot) if gm.geometryObjects[i].parentJoint != 0]
        pairs = list(self._self_pairs)
        n_self = len(pairs)
        pairs += [(i, o) for o in range(n_robot, n_robot + n_obs) for i in moving]
        for k, a in enumerate(self._attached.values()):
            h = n_robot + n_obs + k
            pairs += [(o, h) for o in range(n_robot, n_robot + n_obs)]
            pairs += [(i, h) for i in range(n_robot) if self._owner_link[i] not in a.touch_links]
            pairs += [(n_robot + n_obs + k2, h) for k2 in range(k)]
        for i, j in pairs:
            gm.addCollisionPair(pin.CollisionPair(i, j))
        self.geometry = gm
        self._pair_is_self = np.arange(len(pairs)) < n_self
        self._pair_names = [(self._owners[i], self._owners[j]) for i, j in pairs]
        self._datas: dict = {}
        self._exact = None  # broadphase manager for exact queries, built on first use

    def _geometry_data(self, margin: float | None, allow: Allow) -> pin.GeometryData:
        allow_key = frozenset(a if isinstance(a, str) else frozenset(a) for a in allow)
        key = (margin, allow_key)
        gd = self._datas.get(key)
        if gd is None:
            gd = pin.GeometryData(self.geometry)
            world = self.margin if margin is None else margin
            own = self.self_margin if margin is None else min(self.self_margin, margin)
            for k, (a, b) in enumerate(self._pair_names):
                gd.collisionRequests[k].security_margin = own if self._pair_is_self[k] else world
                if a in allow_key or b in allow_key or frozenset((a, b)) in allow_key:
                    gd.deactivateCollisionPair(k)
            if len(self._datas) > 16:
                self._datas.clear()
            self._datas[key] = gd
        return gd

    # ------------------------------------------------------------- kinematics
    @property
    def nq(self) -> int:
        return len(self.joint_names)

    @property
    def link_names(self) -> set[str]:
        return set(self.tree.links)

    def _pin_q(self, q) -> np.ndarray:
        q = np.asarray(q, float)
        if q.shape != (self.nq,):
            raise PlanningError(f"configuration has shape {q.shape}, expected ({self.nq},) "
                                f"for joints {self.joint_names}")
        out = np.empty(self.nq)
        out[self.perm] = q
        return out

    def frame_id(self, frame: str) -> int:
        if not self.model.existFrame(frame):
            names = [f.name for f in self.model.frames]
            raise PlanningError(f"{self.urdf.name} has no frame {frame!r}{_closest(frame, names)}")
        return self.model.getFrameId(frame)

    def pose(self, q, frame: str) -> Pose:
        """Pose of ``frame`` in the robot's root frame at configuration ``q``."""
        fid = self.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, self._pin_q(q))
        return Pose.from_matrix(pin.updateFramePlacement(self.model, self.data, fid).homogeneous)

    def _joint_pose(self, q, joint: int) -> Pose:
        pin.forwardKinematics(self.model, self.data, self._pin_q(q))
        return Pose.from_matrix(self.data.oMi[joint].homogeneous)

    def links_fixed_to(self, frame: str) -> list[str]:
        """Links that move rigidly with ``frame`` (for a gripper frame: the gripper's links)."""
        joint = self.model.frames[self.frame_id(frame)].parentJoint
        return sorted({self.model.frames[g.parentFrame].name for g in self._robot_geom.geometryObjects
                       if g.parentJoint == joint})

    def within_limits(self, q, tol: float = 1e-9) -> bool:
        q = np.asarray(q, float)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def limit_violations(self, q, tol: float = 1e-9) -> list[str]:
        q = np.asarray(q, float)
        return [f"{n}={v:.3f} outside [{lo:.3f}, {hi:.3f}]"
                for n, v, lo, hi in zip(self.joint_names, q, self.lower, self.upper)
                if v < lo - tol or v > hi + tol]

    def home(self) -> np.ndarray:
        """The SRDF's ``home`` state for the group where given, else zero clipped into the limits."""
        values = {}
        for states in self.semantics.states.values():
            values.update(states.get("home", {}))
        return np.clip([values.get(n, 0.0) for n in self.joint_names], self.lower, self.upper)

    # -------------------------------------------------------------- collision
    def in_collision(self, q, *, margin: float | None = None, allow: Allow = ()) -> bool:
        """Whether ``q`` touches anything (self or world), padded by the model's margins.

        ``margin`` overrides the obstacle margin and caps the self margin (0.0:
        the exact model);
        ``allow`` lists names (links, obstacles) or name pairs allowed to touch.
        """
        if margin == 0.0 and not allow and self.self_margin == 0.0:
            # The exact query (the dense re-check) is the hot one: a broadphase
            # (dynamic AABB tree) halves its cost with a dozen obstacles.
            return bool(pin.computeCollisions(self.model, self.data, self._exact_manager(), self._pin_q(q), True))
        gd = self._geometry_data(margin, allow)
        return bool(pin.computeCollisions(self.model, self.data, self.geometry, gd, self._pin_q(q), True))

    def _exact_manager(self):
        if self._exact is None:
            self._exact_data = pin.GeometryData(self.geometry)
            self._exact = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(self.model, self.geometry,
                                                                               self._exact_data)
        return self._exact

    def prepare(self) -> None:
        """Build the collision data queries will need (~1 ms after a world change), ahead of planning."""
        self._exact_manager()
        self._geometry_data(None, ())

    def contacts(self, q, *, margin: float | None = None, allow: Allow = ()) -> list[tuple[str, str]]:
        """Every colliding (name, name) pair at ``q``, for messages and tests."""
        gd = self._geometry_data(margin, allow)
        pin.computeCollisions(self.model, self.data, self.geometry, gd, self._pin_q(q), False)
        return [self._pair_names[k] for k, r in enumerate(gd.collisionResults) if r.isCollision()]

    def describe_contacts(self, q, *, margin: float | None = None, allow: Allow = ()) -> str:
        pairs = self.contacts(q, margin=margin, allow=allow)
        return ", ".join(f"{a} touches {b}" for a, b in pairs[:4]) + (" ..." if len(pairs) > 4 else "")

    def geometry_names(self) -> list[str]:
        return list(self._owners)
