"""Where the tool should go: grasps of upright objects, places, and bin drops.

Conventions of the tool frame (tablebot's ``gripper_tcp``, and what any
parallel gripper used here must follow): the origin is between the finger
pads, **z is the approach axis** (out of the palm), **y is the closing
direction** of the fingers. Every pose is in the robot's root frame.

- :func:`cylinder_grasps`: top grasps (z down; the fingers may close in
  any direction, so the goal is an :class:`~planning.arm.ik.AxisGoal` with
  free spin) and side grasps (z horizontal towards the axis, fingers
  closing horizontally) from the directions that face the robot.
- :func:`box_grasps`: top grasps across whichever horizontal side fits
  between the fingers (two opposite yaws each), side grasps on the faces
  the robot can see.
- Each :class:`Grasp` carries its pre-grasp (backed off along the approach
  axis: plan there, then approach in a straight line) and its retreat
  (straight up after closing).
- :func:`place_poses`: where the tool must be to set a held object down at
  a memorised pose; a cylinder's yaw is free, so several yaws are offered.
- :func:`drop_poses`: above a bin, the held object's lowest point a
  clearance above the rim.

Nothing here runs IK: these are candidates, ordered by preference (top
grasps first), which the skill tries in turn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planning.arm.ik import AxisGoal, PoseGoal
from planning.arm.obstacles import Box, Cylinder, Shape
from planning.failure import PlanningError
from planning.geometry import Pose, frame_with_z

DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class GripperSpec:
    """What the candidates need to know of the gripper."""

    max_opening: float = 0.09      # m between the fingers, fully open
    clearance: float = 0.01        # m of opening to spare around the object
    finger_half_width: float = 0.01  # m, half the finger's extent across the closing direction
    depth: float = 0.025           # m the pads go below an object's top in a top grasp
    # Side grasps hold the tool's x vertical; which way first (tablebot: +1,
    # up, keeps the vacuum nozzle, which sticks out along x, off the table).
    side_x: tuple[float, ...] = (1.0, -1.0)


@dataclass(frozen=True)
class Grasp:
    """One way to take an object: the tool goal at the grasp and before and after it."""

    object_name: str
    kind: str                     # "top" or "side"
    goal: PoseGoal | AxisGoal     # the tool at the grasp
    pre_grasp: PoseGoal | AxisGoal
    approach: np.ndarray          # unit vector, the straight move from pre-grasp to grasp
    retreat: np.ndarray           # the straight move after closing (a vector, m)
    width: float                  # the object's width between the fingers

    @property
    def position(self) -> np.ndarray:
        return self.goal.pose.position if isinstance(self.goal, PoseGoal) else self.goal.position


def _shift(goal, offset):
    if isinstance(goal, PoseGoal):
        return PoseGoal(goal.pose.translated(offset))
    return AxisGoal(goal.position + offset, goal.direction, goal.tool_axis)


def _directions(centre_xy, robot_xy, count: int, spread: float) -> list[np.ndarray]:
    """Horizontal approach directions, centred on the one from the robot to the object."""
    d = np.asarray(centre_xy, float) - np.asarray(robot_xy, float)
    base = np.arctan2(d[1], d[0])
    angles = base + np.linspace(-spread, spread, count) if count > 1 else [base]
    order = np.argsort(np.abs(np.asarray(angles) - base), kind="stable")  # straight-on first
    return [np.array([np.cos(angles[i]), np.sin(angles[i]), 0.0]) for i in order]


def _make(name, kind, goal, approach, pre_distance, lift, width) -> Grasp:
    return Grasp(name, kind, goal, _shift(goal, -pre_distance * approach), approach,
                 np.array([0.0, 0.0, lift]), width)


def cylinder_grasps(obj: Cylinder, *, robot_xy=(0.0, 0.0), surface_z: float | None = None,
                    gripper: GripperSpec = GripperSpec(), sides: int = 5, spread: float = np.radians(60),
                    spins: int = 4, pre_distance: float = 0.08, lift: float = 0.08,
                    handle=None, handle_side: float = np.radians(45)) -> list[Grasp]:
    """Top and side grasps of an upright cylinder (its pose's z must point up).

    The first top grasp leaves the fingers' heading to the IK (free spin),
    which picks it at the pre-grasp, blind to a neighbour the fingers meet
    on the way down; ``spins`` more top grasps follow with the fingers
    closing along fixed headings (every 180/spins degrees) for the skill to
    try when that happens.

    ``handle``: the horizontal direction a mug's handle points (root frame),
    when known. A finger that closes on the handle grips the mug too wide to
    open past it again (the simulated red mug came out 8.7 cm wide in a 9 cm
    gripper and was carried off). So the top grasps close across the handle's
    line only, and side grasps come from the body's side away from the
    handle, within ``handle_side`` of its direction.
    """
    if abs(obj.pose.rotation[2, 2]) < 0.98:
        raise PlanningError(f"{obj.name}: cylinder_grasps needs an upright cylinder (axis within 11 deg of z)")
    width = 2 * obj.radius
    if width + gripper.clearance > gripper.max_opening:
        return []
    c = obj.pose.position
    top = c[2] + obj.length / 2
    bottom = c[2] - obj.length / 2 if surface_z is None else surface_z
    out = []
    depth = min(gripper.depth, obj.length / 2)
    grip = np.array([c[0], c[1], top - depth])
    if handle is None:
        out.append(_make(obj.name, "top", AxisGoal(grip, DOWN), DOWN, pre_distance, lift, width))
        closing = [np.pi * k / spins for k in range(spins)]
    else:
        h = np.arctan2(handle[1], handle[0])
        closing = [h + np.pi / 2, h - np.pi / 2]           # the same line, the wrist either way round
    for a in closing:
        y = np.array([np.cos(a), np.sin(a), 0.0])          # the closing direction
        rot = frame_with_z(DOWN, x_hint=np.cross(y, DOWN))
        out.append(_make(obj.name, "top", PoseGoal(Pose.from_rotation(grip, rot)), DOWN, pre_distance, lift, width))
    z = max(c[2], bottom + gripper.finger_half_width + 0.01)
    z = min(z, top - gripper.finger_half_width)
    for d in _directions(c[:2], robot_xy, sides, spread):
        if handle is not None and np.dot(d[:2], handle[:2]) < np.cos(handle_side) * np.linalg.norm(handle[:2]):
            continue                                       # the palm or a finger would meet the handle
        for up in gripper.side_x:  # x vertical: the fingers close horizontally
            rot = frame_with_z(d, x_hint=[0.0, 0.0, up])
            out.append(_make(obj.name, "side", PoseGoal(Pose.from_rotation([c[0], c[1], z], rot)), d,
                             pre_distance, lift, width))
    return out


def box_grasps(obj: Box, *, robot_xy=(0.0, 0.0), surface_z: float | None = None,
               gripper: GripperSpec = GripperSpec(), pre_distance: float = 0.08,
               lift: float = 0.08) -> list[Grasp]:
    """Top grasps across a side that fits, then side grasps on faces towards the robot."""
    r = obj.pose.rotation
    if abs(r[2, 2]) < 0.98:
        raise PlanningError(f"{obj.name}: box_grasps needs an upright box (its z within 11 deg of vertical)")
    c = obj.pose.position
    sx, sy, sz = obj.size
    top = c[2] + sz / 2
    bottom = c[2] - sz / 2 if surface_z is None else surface_z
    ex, ey = r[:, 0] * np.array([1, 1, 0]), r[:, 1] * np.array([1, 1, 0])
    ex, ey = ex / np.linalg.norm(ex), ey / np.linalg.norm(ey)
    fits = lambda w: w + gripper.clearance <= gripper.max_opening  # noqa: E731
    depth = min(gripper.depth, sz / 2)
    out = []
    for width, close in sorted([(sx, ex), (sy, ey)], key=lambda wc: wc[0]):
        if not fits(width):
            continue
        for sign in (1.0, -1.0):
            # z down, y (closing) along the box side the fingers span.
            y = sign * close
            rot = np.column_stack([np.cross(y, DOWN), y, DOWN])
            goal = PoseGoal(Pose.from_rotation([c[0], c[1], top - depth], rot))
            out.append(_make(obj.name, "top", goal, DOWN, pre_distance, lift, width))
    z = min(max(c[2], bottom + gripper.finger_half_width + 0.01), top - gripper.finger_half_width)
    to_box = np.r_[c[:2] - np.asarray(robot_xy, float), 0.0]
    faces = [(ex, sy, sx), (-ex, sy, sx), (ey, sx, sy), (-ey, sx, sy)]  # (approach, width across, depth)
    faces.sort(key=lambda f: -float(np.dot(f[0], to_box)))
    for approach, width, _ in faces:
        if np.dot(approach, to_box) <= 0 or not fits(width):
            continue  # a face turned away from the robot, or too wide
        for up in gripper.side_x:
            rot = frame_with_z(approach, x_hint=[0.0, 0.0, up])
            out.append(_make(obj.name, "side", PoseGoal(Pose.from_rotation([c[0], c[1], z], rot)), approach,
                             pre_distance, lift, width))
    return out


def grasps_for(obj: Shape, **kw) -> list[Grasp]:
    if isinstance(obj, Cylinder):
        return cylinder_grasps(obj, **kw)
    if isinstance(obj, Box):
        return box_grasps(obj, **kw)
    raise PlanningError(f"{obj.name}: no grasp generator for a {type(obj).__name__}; use a box or cylinder")


@dataclass(frozen=True)
class Place:
    """Setting an object down: the tool goal, the pose above it, the move away after release."""

    goal: PoseGoal
    pre_place: PoseGoal
    retreat: np.ndarray


def place_poses(tool_T_object: Pose, target: Pose, *, symmetric: bool = False, yaws: int = 8,
                lift: float = 0.08, release: float = 0.06) -> list[Place]:
    """Tool poses that put the held object at ``target`` (its centre pose on the surface).

    ``tool_T_object`` is the object's pose in the tool frame (from the grasp).
    ``symmetric``: the object looks the same at any yaw (a cylinder), so
    ``yaws`` turns of the target are offered, the memorised yaw first. The
    retreat backs the tool off along its approach axis by ``release``.
    """
    turns = [0.0] + [s * k * 2 * np.pi / yaws for k in range(1, yaws // 2 + 1) for s in (1, -1)] if symmetric else [0.0]
    out, seen = [], []
    for yaw in turns:
        spun = Pose(target.position, target.quaternion) @ Pose.from_xyz_rpy([0, 0, 0], [0, 0, yaw])
        tool = spun @ tool_T_object.inverse()
        if any(tool.distance(s)[1] < 1e-3 for s in seen):
            continue
        seen.append(tool)
        approach_axis = tool.rotation[:, 2]
        out.append(Place(PoseGoal(tool), PoseGoal(tool.translated([0, 0, lift])), -release * approach_axis))
    return out


def _low_point(shape: Shape, rot: np.ndarray) -> float:
    """How far a shape with world rotation ``rot`` reaches below its centre."""
    if isinstance(shape, Box):
        return float(np.sum(np.abs(rot[2]) * shape.half_extents))
    if isinstance(shape, Cylinder):
        c = abs(rot[2, 2])
        return float(c * shape.length / 2 + np.sqrt(max(0.0, 1 - c * c)) * shape.radius)
    return float(shape.radius)


def drop_poses(tool_T_object: Pose, shape: Shape, rim_centre, *, clearance: float = 0.05,
               yaws: int = 4) -> list[PoseGoal]:
    """Tool goals above a bin whose opening is centred at ``rim_centre`` (x, y, rim height).

    First with the object upright as it stood on the table, then with the
    tool pointing straight down, each at ``yaws`` headings. Either way the
    object's centre is over the opening and its lowest point ``clearance``
    above the rim.
    """
    rim = np.asarray(rim_centre, float)
    r_to, p_to = tool_T_object.rotation, tool_T_object.position
    spins = [Pose.from_xyz_rpy([0, 0, 0], [0, 0, 2 * np.pi * k / yaws]).rotation for k in range(yaws)]
    orientations = [spin @ r_to.T for spin in spins] + [spin @ frame_with_z(DOWN) for spin in spins]
    out = []
    for tool_rot in orientations:
        offset = tool_rot @ p_to  # object centre relative to the tool, in the world
        low = _low_point(shape, tool_rot @ r_to)
        position = np.r_[rim[:2] - offset[:2], rim[2] + clearance + low - offset[2]]
        out.append(PoseGoal(Pose.from_rotation(position, tool_rot)))
    return out
