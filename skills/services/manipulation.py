"""What the arm does with things: grasp, place, drop into a bin, vacuum a patch, back off.

Each job is split in two: a *plan* (IK, joint path to a pre-pose, the
straight approach from it; nothing moves, a :class:`MotionError` says why
it cannot be done) and its *execution*. The candidates of
:mod:`planning.arm.grasps` are tried in order of preference and the most
informative reason is kept when none works. A slip, fingers that closed on
nothing or lost the object, is its own error (:class:`Slip`): the tree
retries.

**Reach.** From a docked base the arm covers about 0.4 m into a table,
less towards the sides, and objects next to the place may be in the way
from one side and not from another. :class:`Reach` plans from where the
base stands first, and only when that fails drives to the table sides
facing the place, best first (the arm stowed: navigation plans for the
stowed arm), planning again at each. After such a drive the robot's pose
is known to about a centimetre (laser localisation); a grasp needs better
(a cup leaves 7 mm each side between the fingers), so before every
grasp is planned (here, after a drive, after a miss) the object is
*looked at again* (:func:`look_again`: the head aimed at it, a fresh
observation, perception's ``locate``) and the grasp planned on what is
seen now. Places and vacuum passes keep the table frame: a centimetre is
within their tolerance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from planning.arm import (AxisGoal, Cylinder, Grasp, PoseGoal, Region, boustrophedon, drop_poses, grasps_for,
                          place_poses)
from planning.arm.grasps import GripperSpec
from planning.geometry import Pose, frame_with_z
from skills.services.motion import (NOZZLE, POLL, TOOL, Motion, MotionError, Placed, failure, object_name, object_shape,
                                    se2)
from skills.services.navigation import NavigationError
from skills.services.perception import PerceptionError
from skills.types import TURN, DebrisRegion, Held, SceneObject, TableEstimate

DOWN = np.array([0.0, 0.0, -1.0])
ARM_BASE = (0.06, 0.0)        # the shoulder's plan-view position in the base frame (from the URDF)
RELEASE = 0.02                # m the fingers open past the held object to let it go on a table
LET_GO = 0.004                # m the fingers must open past a grip to let go (2 mm a side)
LET_GO_WITHIN = 1.0           # s for the fingers to open past a grip, or the open has failed
PLACE_LIFT = 0.003            # m above the surface an object is let go (it settles the rest)
CLOSE_FORCE = 10.0            # N
FLAT = 0.05                   # m: objects lower than this may be touched by one set down beside them
FINGERTIP = 0.01              # m the fingertips reach beyond the tool point (URDF: finger boxes end there)
LOW_GRASP = FINGERTIP + 0.003  # m: the lowest tool point above the table in a top grasp
FLAT_GRASP = 0.03             # m: objects lower than this are taken from the top only
SIDES = 3                     # table sides tried when the arm cannot do it from where the base stands
BACKED_OFF = 0.15             # m from the table edge: the last pose tried, for places near the edge
OVERSIZE = 0.03               # m a perceived footprint may exceed what the fingers take (see planning_shape)
MERGED = 0.04                 # m: a footprint this much wider when looked at again is two objects seen as one
LOOK_WITHIN = 0.08            # m: how far from where it was seen an object may be found when looked at again
ALIKE = 0.015                 # m: a second look this close in size (and of the same shape) also gives the yaw
LIFT_CLEAR = 0.02             # m a lifted object's bottom rises above a neighbour it stood against
MAX_LIFT = 0.25               # m: the highest lift
NUDGES = (0.01, 0.015)        # m a put may stand off a place that a neighbour crowds (in place: within 3 cm)


class Slip(MotionError):
    """The gripper closed on nothing or lost the object: grasp again."""


def _label(obj: SceneObject) -> str:
    return f"{obj.label} ({obj.id})" if obj.label else f"object {obj.id}"


def _opened(motion: Motion, gripper, token, width: float | None = None) -> None:
    motion.wait(gripper.open(width), token)
    motion.sync()


def _let_go(motion: Motion, gripper, token, held: float, opening: float | None = None) -> None:
    """Open (to ``opening``, default fully) and wait until the fingers stand ``LET_GO`` past the
    ``held`` width: an open counts as done 2 mm short of its goal, where a grip near the full opening
    still touches the object, and a move started then would carry it off."""
    _opened(motion, gripper, token, opening)
    goal = motion.body.gripper_max_width if opening is None else opening
    clear = min(held + LET_GO, goal - 0.0005)
    deadline = motion.clock.now() + LET_GO_WITHIN
    while gripper.width() < clear and motion.clock.now() < deadline:
        token.raise_if_cancelled()
        motion.clock.sleep(POLL)
    motion.sync()
    width = gripper.width()
    if width < clear:
        # whatever it gripped is still between the fingers: moving on would carry it off or fling it
        raise MotionError(f"the gripper did not open past its grip: {width * 100:.1f} cm between the fingers "
                          f"{LET_GO_WITHIN:.0f} s after the open, {held * 100:.1f} cm gripped; the object may "
                          f"still be in the hand, so the arm stays where it is: check the fingers (something "
                          f"caught, a servo fault: `tablebot hw diagnostics`) and free them", final=True)


# ------------------------------------------------------------------ grasp
@dataclass
class GraspPlan:
    obj: SceneObject
    shape: Any
    grasp: Grasp
    path: Any
    approach: Any
    base_T_object: np.ndarray


def candidates(motion: Motion, obj: SceneObject, shape, surface: float) -> list[Grasp]:
    """Grasps of ``obj`` best first; for flat things, top grasps raised so the fingertips clear the table.

    The candidates put the tool point 2.5 cm below an object's top (or half
    its height down); the fingertips reach ``FINGERTIP`` beyond it, so a
    4 mm cardboard piece would have them in the table. Raised to
    ``LOW_GRASP`` above the surface, the pads still cover the lowest
    millimetres of the object. Side grasps of flat things are dropped.
    """
    out = []
    handle = {}
    if obj.symmetry == TURN and isinstance(shape, Cylinder):     # a mug whose handle has been seen
        handle["handle"] = motion.base_T_table()[:3, :3] @ np.array([np.cos(obj.yaw), np.sin(obj.yaw), 0.0])
    for g in grasps_for(shape, robot_xy=ARM_BASE, surface_z=surface,
                        gripper=GripperSpec(max_opening=motion.body.gripper_max_width), **handle):
        if obj.size[2] < FLAT_GRASP and g.kind == "side":
            continue
        low = surface + LOW_GRASP - g.position[2]
        if g.kind == "top" and low > 0:
            g = replace(g, goal=_raised(g.goal, low), pre_grasp=_raised(g.pre_grasp, low))
        out.append(g)
    return out


def _raised(goal, dz: float):
    if isinstance(goal, PoseGoal):
        return PoseGoal(goal.pose.translated([0.0, 0.0, dz]))
    return AxisGoal(goal.position + [0.0, 0.0, dz], goal.direction, goal.tool_axis)


def _narrowest(obj: SceneObject) -> float:
    return float(min(obj.size[:2]) if obj.shape == "box" else max(obj.size[:2]))


def graspable(motion: Motion, obj: SceneObject) -> None:
    """MotionError when no grasp of ``obj`` can exist at all (too wide for the fingers, even allowing
    for perception's wide footprints: see :func:`planning_shape`)."""
    narrow = _narrowest(obj)
    if narrow + GripperSpec().clearance > motion.body.gripper_max_width + OVERSIZE:
        raise MotionError(f"{_label(obj)} is {narrow * 100:.0f} cm across at its narrowest: too wide for the "
                          f"gripper's {motion.body.gripper_max_width * 100:.0f} cm opening", final=True)


def planning_shape(motion: Motion, obj: SceneObject, base_T_table: np.ndarray):
    """The shape to plan a grasp of ``obj`` with.

    Perceived footprints run wide: flying pixels at an object's silhouette
    and partial views put a 7.6 cm cup at 9.7 cm (measured). One that is
    too wide for the fingers by at most ``OVERSIZE`` is planned as wide as
    the fingers take (the closing fingers find the real width); a wider
    one is refused by :func:`graspable`.
    """
    room = motion.body.gripper_max_width - GripperSpec().clearance
    excess = _narrowest(obj) - room
    if excess > 0:
        length, width, height = obj.size
        if obj.shape == "box":
            narrow = min(length, width) - excess
            size = (narrow, width, height) if length <= width else (length, narrow, height)
        else:
            size = (room, room, height)
        obj = replace(obj, size=size)
    return object_shape(obj, base_T_table)


def plan_grasp(motion: Motion, obj: SceneObject, token) -> GraspPlan:
    """The first grasp of ``obj`` whose pre-grasp the arm can plan to and whose approach is clear."""
    m = motion
    graspable(m, obj)
    base_T_table = m.base_T_table()
    shape = planning_shape(m, obj, base_T_table)
    surface = float(base_T_table[2, 3])
    fingers = m.model.links_fixed_to(TOOL)
    touch = [(shape.name, f) for f in fingers]
    results = []
    for g in candidates(m, obj, shape, surface):
        token.raise_if_cancelled()
        pre = m.solve(g.pre_grasp)
        if not pre:
            results.append(pre)
            continue
        path = m.plan(pre.solutions)
        if not path:
            results.append(path)
            continue
        low = g.position[2] - surface < LOW_GRASP + 0.01       # fingertips within the margin of the table
        allow = touch + ([("table", f) for f in fingers] if low else [])
        approach = m.line(path.waypoints[-1], g.position, allow=allow)
        if not approach:
            results.append(approach)
            continue
        base_T_object = base_T_table @ se2(obj.position[0], obj.position[1], obj.yaw, obj.size[2] / 2)
        return GraspPlan(obj, shape, g, path, approach, base_T_object)
    raise MotionError(failure(results, f"grasp {_label(obj)}"))


def grasp(motion: Motion, gripper, plan: GraspPlan, token, *, force: float = CLOSE_FORCE,
          event=lambda *a, **k: None) -> Held:
    """Carry out a grasp plan: approach, close, check, lift; ``Slip`` if the fingers hold nothing."""
    m = motion
    obj, shape, g = plan.obj, plan.shape, plan.grasp
    _opened(m, gripper, token)
    m.execute(plan.path.waypoints, token, "the move to the pre-grasp")
    m.execute(plan.approach.waypoints, token, "the approach", checked=True)
    m.wait(gripper.close(force), token)
    if not gripper.holding():
        _opened(m, gripper, token)
        m.execute(plan.approach.waypoints[::-1], token, "the back-off", checked=True)
        raise Slip(f"the gripper closed on nothing at {_label(obj)} (a slip, or the object is not where it was "
                   f"seen): observe again and retry")
    width = float(gripper.width())
    if width + LET_GO >= m.body.gripper_max_width:
        # closed on more than the object's body (a mug's handle, a neighbour) or on too wide a thing:
        # opening fully might not clear it at the place or the bin; let go here, where it stood
        _let_go(m, gripper, token, width)
        m.execute(plan.approach.waypoints[::-1], token, "the back-off", checked=True)
        raise Slip(f"the gripper closed {width * 100:.1f} cm wide on {_label(obj)}, within "
                   f"{LET_GO * 1000:.0f} mm of its full {m.body.gripper_max_width * 100:.1f} cm: it could not be "
                   f"sure to let go of it again (a handle or a neighbour between the fingers, or too wide "
                   f"an object), so it let go now; look again and grasp it another way")
    m.sync()
    tool = m.tool_pose()
    # the object's own frame (its yaw too: a cylinder's shape has none, a mug's handle has one)
    tool_T_object = tool.inverse().matrix @ plan.base_T_object
    m.attach(shape.name, shape)
    event(f"holding {_label(obj)}", grasp=g.kind, width=round(width, 4))
    # the lift starts where the object touches the table (and, for a low grasp, the fingertips do)
    # and perhaps a neighbour, fingers and all (perceived footprints run wide: touching ones seem
    # to overlap); it rises clear of such a neighbour's top, or the next plan would start inside it
    fingers = m.model.links_fixed_to(TOOL)
    touching = m.touching(obj)
    allow = ([(shape.name, "table")] + [("table", f) for f in fingers]
             + [(a, object_name(n)) for n in touching for a in (shape.name, *fingers)])
    rise = min(max([g.retreat[2]] + [n.size[2] + LIFT_CLEAR for n in touching]), MAX_LIFT)
    lift = m.line(m.q(), tool.position + np.array([g.retreat[0], g.retreat[1], rise]), allow=allow)
    if not lift:                         # the planned retreat is blocked: straight up, a little less far
        lift = m.line(m.q(), tool.position + np.array([0.0, 0.0, 0.06]), allow=allow)
    if not lift:
        # held but not liftable: still touching the table, no plan could start from here,
        # so let go and back off rather than stand stuck holding it
        m.detach()
        _opened(m, gripper, token)
        m.execute(plan.approach.waypoints[::-1], token, "the back-off", checked=True)
        raise MotionError(f"{_label(obj)} was grasped but cannot be lifted ({lift.message}): let go of it")
    m.execute(lift.waypoints, token, "the lift", checked=True)
    if not gripper.holding():
        m.detach()
        raise Slip(f"{_label(obj)} slipped out of the gripper while lifting: observe again and retry")
    return Held(obj, tool_T_object, g.kind, width)


# ------------------------------------------------------------------ place
@dataclass
class PlacePlan:
    target: tuple[float, float, float]
    place: Any
    path: Any
    down: Any


def _height(shape) -> float:
    return float(shape.length) if isinstance(shape, Cylinder) else float(shape.size[2])


def plan_place(motion: Motion, held: Held, target: tuple[float, float, float], token) -> PlacePlan:
    """Tool poses that set the held object down at table pose ``target`` (x, y, yaw), and the way there."""
    m = motion
    obj = held.object
    base_T_table = m.base_T_table()
    tool_T_object = Pose.from_matrix(held.tool_T_object)
    # turns that leave it looking the same, the memorised yaw's first: a box's half turn, a square one's
    # quarter (the fingers on the other faces: a neighbour may crowd one pair), a can's any (place_poses)
    symmetry = obj.symmetry
    turns = [0.0] if symmetry in (0.0, TURN) else \
        sorted((k * symmetry for k in range(round(TURN / symmetry))), key=lambda t: (t % np.pi > 1e-9, t))
    # Flat things (plates, coasters) may be under the rim of what is set down beside them: the
    # simulation lets them overlap, as a real plate's rim slides under a cup's foot.
    flat = [(m.held, name) for name, shape in m.model.obstacles.items()
            if name.startswith("obj:") and _height(shape) < FLAT]
    # a flat thing is held with the fingertips just above its bottom: they come close to the table too
    low = float(held.tool_T_object[2, 3]) + obj.size[2] / 2 < LOW_GRASP + 0.01
    fingers = [("table", f) for f in m.model.links_fixed_to(TOOL)] if low else []
    results = []
    for turn in turns:
        centre = Pose.from_matrix(base_T_table @ se2(target[0], target[1], target[2] + turn,
                                                     obj.size[2] / 2 + PLACE_LIFT))
        for p in place_poses(tool_T_object, centre, symmetric=symmetry == 0.0):
            token.raise_if_cancelled()
            pre = m.solve(p.pre_place)
            if not pre:
                results.append(pre)
                continue
            path = m.plan(pre.solutions)
            if not path:
                results.append(path)
                continue
            down = m.line(path.waypoints[-1], p.goal.pose, allow=[(m.held, "table")] + flat + fingers)
            if not down:
                results.append(down)
                continue
            return PlacePlan(tuple(float(v) for v in target), p, path, down)
    raise MotionError(failure(results, f"put {_label(obj)} at ({target[0]:.2f}, {target[1]:.2f}) on the table"))


def place(motion: Motion, gripper, held: Held, plan: PlacePlan, token) -> None:
    """Carry out a place plan: down, let go, back the tool off along its approach axis."""
    m = motion
    m.execute(plan.path.waypoints, token, "the move above the place")
    m.execute(plan.down.waypoints, token, "the set-down", checked=True)
    name = m.held
    _let_go(m, gripper, token, held.width, min(held.width + RELEASE, m.body.gripper_max_width))
    m.detach()
    m.placed[held.object.id] = Placed(plan.target)
    back = m.line(m.q(), m.tool_pose().position + plan.place.retreat,
                  allow=[(name, f) for f in m.model.links_fixed_to(TOOL)])
    if back:
        m.execute(back.waypoints, token, "the back-off", checked=True)


# ------------------------------------------------------------------ bins
def drop(motion: Motion, gripper, held: Held, rim: np.ndarray, token, *, clearance: float = 0.05) -> None:
    """Let the held object go, at rest, above a bin whose opening is centred at ``rim`` (base frame x, y, z)."""
    m = motion
    shape = m.model.attached[m.held].shape
    tool_T_object = Pose.from_matrix(held.tool_T_object)
    results = []
    for goal in drop_poses(tool_T_object, shape, rim, clearance=clearance):
        token.raise_if_cancelled()
        sol = m.solve(goal)
        if not sol:
            results.append(sol)
            continue
        path = m.plan(sol.solutions)
        if path:
            break
        results.append(path)
    else:
        raise MotionError(failure(results, f"hold {_label(held.object)} over the bin"))
    m.execute(path.waypoints, token, "the move over the bin")
    name = m.held
    _let_go(m, gripper, token, held.width)
    m.detach()
    m.model.remove_obstacle(name)          # it is in the bin now, below the rim
    m.placed[held.object.id] = Placed(None)


# ------------------------------------------------------------------ vacuum
@dataclass
class VacuumPlan:
    region: DebrisRegion
    length: float
    path: Any
    sweep: Any


def plan_vacuum(motion: Motion, region: DebrisRegion, token, *, lane_spacing: float = 0.025,
                working_height: float = 0.01, pad: float = 0.015) -> VacuumPlan:
    """A boustrophedon pass over ``region`` (grown by ``pad``) with the nozzle down, and the way to its start."""
    m = motion
    base_T_table = m.base_T_table()
    x0, y0, x1, y1 = region.box
    centre = base_T_table @ np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0, 1.0])
    yaw = float(np.arctan2(base_T_table[1, 0], base_T_table[0, 0]))
    sweep = boustrophedon(Region((float(centre[0]), float(centre[1])), (x1 - x0 + 2 * pad, y1 - y0 + 2 * pad),
                                 float(base_T_table[2, 3]), yaw), lane_spacing=lane_spacing,
                          working_height=working_height)
    results = []
    for goal in _nozzle_entries(sweep.entry):
        token.raise_if_cancelled()
        entry = m.solve(goal, frame=NOZZLE)
        if not entry:                    # out of reach, or every solution collides: another heading may not
            results.append(entry)
            continue
        for q in entry.solutions:
            path = m.plan([q])
            if not path:
                results.append(path)
                continue
            line = m.line(path.waypoints[-1], list(sweep.points) + [sweep.exit], frame=NOZZLE, free_spin=True,
                          margin=0.004, allow=["table"])
            if line:
                return VacuumPlan(region, sweep.length, path, line)
            results.append(line)
    raise MotionError(failure(results, f"vacuum debris {region.id}"))


def _nozzle_entries(point, headings: int = 4) -> list:
    """The nozzle down over ``point``: heading left to the IK first, then ``headings`` fixed ones.

    The IK picks a free heading near where the arm is, which may put the
    wrist (beside the nozzle) against a tall object next to the debris;
    a fixed heading a quarter or half turn round puts it elsewhere.
    """
    goals: list = [AxisGoal(point, DOWN)]
    for k in range(headings):
        a = 2 * np.pi * k / headings
        x = np.array([np.cos(a), np.sin(a), 0.0])
        goals.append(PoseGoal(Pose.from_rotation(point, frame_with_z(DOWN, x_hint=x))))
    return goals


def vacuum(motion: Motion, vac, plan: VacuumPlan, token) -> float:
    """Carry out a vacuum plan, suction on only while passing; returns the pass length (m)."""
    m = motion
    m.execute(plan.path.waypoints, token, "the move over the debris")
    vac.set_suction(True)
    try:
        m.execute(plan.sweep.waypoints, token, "the vacuum pass", checked=True)
    finally:
        vac.set_suction(False)
    return plan.length


# ------------------------------------------------------------------ backing off
def retreat(motion: Motion, token, *, back: float = 0.08, pose: str = "stow") -> None:
    """Back the tool off along its approach axis (or straight up), then go to the named safe pose.

    An arm left touching an object or the table (a finger opened beside a
    can after an empty grasp; fingertips set down on the top beside a low
    object) starts every plan in collision; the back-off may leave such a
    contact, or no later motion could start (a run whose fingers touched
    both a set-down cup and the table failed every skill after).
    """
    m = motion
    tool = m.tool_pose()
    touching = [pair for pair in m.model.contacts(m.q())
                if any(n.startswith("obj:") or n == "table" for n in pair)]
    for direction in (-tool.rotation[:, 2], np.array([0.0, 0.0, 1.0])):
        line = m.line(m.q(), tool.position + back * direction, allow=touching)
        if line:
            m.execute(line.waypoints, token, "the back-off", checked=True)
            break
    m.move_named(pose, token)


# ------------------------------------------------------------------ reach
def _close_look(motion: Motion, perception, obj: SceneObject, table: TableEstimate, token):
    """An observation with the head aimed at ``obj`` (table frame) from where the base stands."""
    point = table.pose @ np.array([obj.position[0], obj.position[1], obj.size[2] / 2, 1.0])
    pan, tilt, _ = perception.aim(point[:3])
    motion.wait(perception.look(pan, tilt), token)
    return perception.capture()


def seen_close(motion: Motion, perception, obj: SceneObject, table: TableEstimate, token) -> SceneObject | None:
    """What a fresh observation with the head aimed at ``obj`` sees within ``LOOK_WITHIN`` of it, as seen."""
    return perception.locate(_close_look(motion, perception, obj, table, token), obj, table.name,
                             within=LOOK_WITHIN)


def look_again(motion: Motion, perception, obj: SceneObject, table: TableEstimate, token) -> SceneObject:
    """``obj`` where a fresh observation sees it now (head aimed at it); MotionError if it is not found.

    The place always comes from the new look; the yaw only when the new
    footprint is of the same shape and size (within ``ALIKE``), since a
    close, partial view misjudges both, or when it shows a mug's handle
    (then only: a mug's yaw without one is noise); size and shape stay as
    first seen.

    Seen close, perception put a can within 1 mm and a jar within 5 mm of
    the truth (measured); an object seen merged with a neighbour (a much
    wider footprint) keeps what was known of it.
    """
    found = seen_close(motion, perception, obj, table, token)
    if found is None:
        raise MotionError(f"{_label(obj)} is not where it was seen (nothing within {LOOK_WITHIN * 100:.0f} cm "
                          f"when looked at again): observe the table again")
    if max(found.size[:2]) > max(obj.size[:2]) + MERGED:
        # seen together with a neighbour (one blob): the view says nothing better about where it is
        return obj
    if found.symmetry == TURN:
        # its handle seen: the yaw over a whole turn, however partial the footprint
        return replace(obj, position=found.position, yaw=found.yaw, yaw_period=TURN, detail=found.detail)
    if obj.symmetry == TURN:
        # a mug whose handle this look does not show: its yaw stays the one a handle gave
        return replace(obj, position=found.position, detail=found.detail)
    alike = found.shape == obj.shape and np.max(np.abs(np.subtract(found.size, obj.size))) <= ALIKE
    if not alike:
        # a close, partial view can take a cube for a wider box or a cylinder: only its place is news
        return replace(obj, position=found.position, detail=found.detail)
    return replace(obj, position=found.position, yaw=found.yaw, detail=found.detail)


def known_from_close(motion: Motion, perception, obj: SceneObject, table: TableEstimate, token, *,
                     min_confidence: float) -> SceneObject | None:
    """``obj`` as a close look recognises it, when that is as a known object at least ``min_confidence`` sure.

    Throwing a known object away cannot be undone, and a distant view may
    take one for rubbish, so before a discard the head looks at it and the
    view is recognised again. None: it is rubbish, or nothing was ever learned.
    """
    seen = identified_close(motion, perception, obj, table, token)
    if seen is not None and seen.label is not None and seen.confidence >= min_confidence:
        return seen
    return None


def identified_close(motion: Motion, perception, obj: SceneObject, table: TableEstimate, token) -> SceneObject | None:
    """``obj`` found within ``LOOK_WITHIN`` by a fresh look with the head aimed at it, and recognised there
    (its label None if that look takes it for rubbish); None if not found or nothing was ever learned."""
    try:
        return perception.identify(_close_look(motion, perception, obj, table, token), obj, table.name,
                                   within=LOOK_WITHIN)
    except PerceptionError:             # nothing was ever learned: nothing to recognise it as
        return None


class Reach:
    """Plan a job from where the base stands, else from the table sides facing its place; see the module doc."""

    def __init__(self, motion: Motion, navigation, table: TableEstimate, objects, token, *,
                 progress: Callable[[float, str], None] | None = None, event=lambda *a, **k: None):
        self.m, self.nav, self.table, self.objects, self.token = motion, navigation, table, objects, token
        self.progress, self.event = progress, event

    def plan(self, point, what: str, attempt: Callable[[], Any]):
        """``attempt()`` here, then at up to ``SIDES`` table sides facing table-frame ``point``, then
        at the best of them ``BACKED_OFF`` from the edge."""
        try:
            return attempt()
        except MotionError as error:
            if error.final:                  # not a matter of where the base stands
                raise
            reasons = [f"from here: {error}"]
        target = self.table.to_map(point)
        here = self.nav.here()
        goals = [g for g in self.nav.table_goals(self.table.pose, self.table.size, toward=target,
                                                 name=self.table.name)
                 if np.hypot(*(g.pose[:2] - here[:2])) > 0.05 or abs(g.pose[2] - here[2]) > 0.1][:SIDES]
        # a place right at the edge the base docks at lies under the arm's shoulder: stand further back
        back = self.nav.table_goals(self.table.pose, self.table.size, toward=target, name=self.table.name,
                                    standoff=BACKED_OFF)[:1]
        goals += [replace(g, name=f"{g.name}, {BACKED_OFF * 100:.0f} cm back") for g in back]
        for goal in goals:
            self.m.move_named("stow", self.token)
            try:
                self.nav.go([goal], self.token, self.progress)
            except NavigationError as error:
                reasons.append(f"{goal.name}: {error}")
                continue
            self.m.set_scene(self.table, self.objects)
            self.event(f"moved to {goal.name} to {what}")
            try:
                return attempt()
            except MotionError as error:
                if error.final:
                    raise
                reasons.append(f"from {goal.name}: {error}")
        raise MotionError(f"cannot {what} from anywhere tried: " + "; ".join(reasons), final=True)


def fetch(motion: Motion, navigation, perception, gripper, obj: SceneObject, table: TableEstimate, objects,
          token, *, force: float = CLOSE_FORCE, progress=None, event=lambda *a, **k: None) -> Held:
    """Grasp ``obj``, driving round the table if needed; looked at again before each try.

    The pose ``obj`` carries may be old (seen before other objects were
    cleared and the base drove round: odometry slips by centimetres, and a
    9 cm gripper round a 7 cm can forgives one), so the head looks at it
    before the grasp is planned, again after a drive, and again after a
    grasp that closed on nothing, which is tried once more at once.
    """
    m = motion
    graspable(m, obj)                      # before driving anywhere for it
    seen = {"obj": obj}

    def refresh() -> None:
        if perception is None:
            return
        try:
            seen["obj"] = look_again(m, perception, seen["obj"], table, token)
        except MotionError as error:         # hidden from here (a neighbour in front): go by the last sighting
            event(f"{error}; going by where it was seen last")

    reach = Reach(m, navigation, table, objects, token, progress=progress, event=event)

    def attempt() -> GraspPlan:
        refresh()
        return plan_grasp(m, seen["obj"], token)

    plan = reach.plan(obj.position, f"grasp {_label(obj)}", attempt)
    try:
        return grasp(m, gripper, plan, token, force=force, event=event)
    except Slip as slip:
        if perception is None:
            raise
        event(f"{slip}: looking again")
    retreat(m, token)                      # the arm out of the camera's view (and off anything it touches)
    return grasp(m, gripper, attempt(), token, force=force, event=event)


def put(motion: Motion, navigation, gripper, held: Held, target, table: TableEstimate, objects, token, *,
        progress=None, event=lambda *a, **k: None) -> tuple[float, float, float]:
    """Place the held object at table pose ``target``, driving round the table if needed; where it was put.

    When a neighbour stands into the place (a box turned a little at its own
    place reaches into the next one's), the put may go up to ``NUDGES`` away
    from it: still in place, where the exact place was refused from every side.
    """
    m = motion
    targets = nudged(target, held.object, objects)

    def attempt() -> PlacePlan:
        refused = None
        for t in targets:
            try:
                return plan_place(m, held, t, token)
            except MotionError as error:
                refused = refused or error          # the exact place's reason is the one to tell
        raise refused

    plan = Reach(m, navigation, table, objects, token, progress=progress, event=event).plan(
        target[:2], f"put {_label(held.object)} down", attempt)
    place(m, gripper, held, plan, token)
    off = float(np.hypot(plan.target[0] - target[0], plan.target[1] - target[1]))
    if off > 0.0:
        event(f"{_label(held.object)} put {off * 100:.1f} cm off the place asked for: a neighbour reaches into it")
    return plan.target


def nudged(target, held: SceneObject, objects) -> list[tuple[float, float, float]]:
    """``target``, then (if neighbours' footprints reach into the held object's there) the same pose
    moved ``NUDGES`` straight away from them. Footprints are circles (``SceneObject.reach``)."""
    at = np.asarray(target[:2], float)
    away = np.zeros(2)
    for o in objects:
        gap = at - np.asarray(o.position, float)
        apart = float(np.hypot(*gap))
        if o.id != held.id and 1e-6 < apart < o.reach + held.reach:
            away += gap / apart
    if np.hypot(*away) < 1e-6:
        return [tuple(target)]
    away /= np.hypot(*away)
    return [tuple(target)] + [(float(at[0] + d * away[0]), float(at[1] + d * away[1]), float(target[2]))
                              for d in NUDGES]


def put_first(motion: Motion, navigation, gripper, held: Held, targets, table: TableEstimate, objects, token,
              **kw) -> tuple[float, float, float]:
    """:func:`put` at the first of ``targets`` that works; where (that one, or a nudge off it). MotionError
    naming each one's reason."""
    tried = []
    for target in targets:
        try:
            return put(motion, navigation, gripper, held, target, table, objects, token, **kw)
        except MotionError as error:
            tried.append(f"at ({target[0]:+.2f}, {target[1]:+.2f}): {error}")
    raise MotionError("; ".join(tried) or "no place to try")


def set_down(motion: Motion, navigation, gripper, held: Held, first, table: TableEstimate, objects, token,
             **kw) -> tuple[float, float, float]:
    """:func:`put_first` at ``first`` (table poses), then on the free spots nearest the first of them.

    For an object that could not go where it was meant to: a robot that
    carries it on round the table drops it somewhere (a soap box ended on
    the floor), so failing everywhere is final and says to take it.
    """
    spots = [tuple(p) for p in first] + free_spots(table, objects, held.object, first[0][:2])
    try:
        return put_first(motion, navigation, gripper, held, spots, table, objects, token, **kw)
    except MotionError as error:
        raise MotionError(f"still holding {_label(held.object)}: it could be put down nowhere on the table "
                          f"({error}); take it from the gripper", final=True) from error


def free_spots(table: TableEstimate, objects, held: SceneObject, near, *, count: int = 3,
               edge: float = 0.04, gap: float = 0.02, step: float = 0.025) -> list[tuple[float, float, float]]:
    """Up to ``count`` table poses (x, y, yaw) where ``held`` fits with ``gap`` round it, nearest ``near``.

    For setting down an object that can go neither to its place nor back
    where it came from: anywhere free on the table beats a robot that ends
    its work holding something. Footprints are taken as circles
    (``SceneObject.reach``), ``edge`` metres inside the table's edges.
    """
    r = held.reach
    hx, hy = table.size[0] / 2 - edge - r, table.size[1] / 2 - edge - r
    if hx < 0 or hy < 0:
        return []
    xs, ys = np.meshgrid(np.arange(-hx, hx + 1e-9, step), np.arange(-hy, hy + 1e-9, step))
    spots = np.column_stack([xs.ravel(), ys.ravel()])
    for o in objects:
        if o.id != held.id:
            spots = spots[np.hypot(*(spots - o.position).T) >= r + o.reach + gap]
    order = np.argsort(np.hypot(*(spots - np.asarray(near, float)).T))
    return [(float(x), float(y), float(held.yaw)) for x, y in spots[order[:count]]]
