"""``restore_object``: put a known object back where it belongs.

Its memorised pose is the ``target`` on its ``SceneObject`` (table
frame). An object already there (``in_place`` from perception, else
within ``position_tolerance`` and ``yaw_tolerance``; a round object's yaw
does not count, a box's modulo half a turn, a square box's a quarter, a mug's
(its handle seen) over a whole turn) is left alone and the
skill succeeds; so is one at its place but turned, if a second, close
look sees it within the tolerance after all. A mug whose memorised yaw came
from its handle, when no view so far showed the handle, is first looked at
from close and then from up to ``handle_sides`` other table sides until its
handle shows (else it is turned by a guess, and an event says so). One
recognised less surely than ``identify_below`` is first recognised again
from close: a look-alike that a distant view took for another known object
goes to its own place (or stays, if it is there); one the close look names
as itself takes that look's confidence, so that once put at its place the
place is remembered as a sure sighting would be. Otherwise: grasp it (driving to the side facing it when
needed), carry it (driving to the side facing its place when needed), put
it down there (up to 1.5 cm off it, away from a neighbour that reaches into the place: still in
place), back off and stow the arm. When it cannot be put at its
place (the place is taken, out of reach from every side) it is put back
where it was taken from, or failing that on the nearest free spot of the
table (never kept in the gripper), and the skill fails saying why.
``object`` gets the object where it was left: at its place, or where it
was set down instead (a tree may try again once the others have moved);
so does its entry in ``objects``, which the skills after it plan round.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from executive import Status
from perception.tidy import yaw_error
from skills._worker import WorkerSkill
from skills.services.manipulation import (CLOSE_FORCE, NUDGES, fetch, identified_close, known_from_close, put, retreat,
                                          seen_close, set_down)
from skills.services.motion import MotionError
from skills.services.twins import contender_of, not_labelled, said_of, settle_twin
from skills.types import TURN, SceneObject, TableEstimate


def in_place(obj: SceneObject, position_tolerance: float, yaw_tolerance: float) -> bool:
    """Is ``obj`` at its memorised pose within the tolerances (m, rad)?"""
    if obj.in_place is not None:
        return obj.in_place
    if not _at_place(obj, position_tolerance):
        return False
    return yaw_error(obj.yaw, obj.target[2], obj.symmetry) <= yaw_tolerance       # a round one's yaw: none


def _at_place(obj: SceneObject, position_tolerance: float) -> bool:
    """Is ``obj`` within ``position_tolerance`` of its memorised place (whatever its yaw)?"""
    x, y, _ = obj.target
    return math.hypot(obj.position[0] - x, obj.position[1] - y) <= position_tolerance


def _seen_in_place(seen: SceneObject | None, obj: SceneObject, yaw_tolerance: float) -> bool:
    """Does a second look ``seen`` see ``obj`` turned within the tolerance of its memorised yaw?

    Only a look that sees a heading counts, compared modulo the smaller of
    the two views' symmetries: the object is turned only when both looks say
    so (a close look can see a cube's footprint oblong, a half turn's symmetry).
    """
    if seen is None or seen.symmetry == 0:
        return False
    period = min(p for p in (seen.symmetry, obj.symmetry) if p > 0)
    return yaw_error(seen.yaw, obj.target[2], period) <= yaw_tolerance


class RestoreObject(WorkerSkill):
    """Put a known object back at its memorised table pose (grasp, carry, place, retreat); leave it if it is there."""

    class Params(WorkerSkill.Params):
        position_tolerance: float = 0.02
        """Metres from its memorised position within which an object counts as in place."""
        yaw_tolerance: float = 10.0
        """Degrees from its memorised yaw within which an object counts as in place."""
        force: float = CLOSE_FORCE
        """Squeeze force of the gripper, newtons."""
        handle_sides: int = 2
        """Other table sides a mug whose handle no view showed is looked at from before it is turned."""
        identify_below: float = 0.3
        """An object recognised less surely than this is recognised again from close before anything
        else; a close look at least this sure, and surer, that names another known object sends it to
        that one's place (look-alikes: two cans whose labels a distant view swaps). 0: never."""
        twin_margin: float = 0.25
        """When an object taken for rubbish was, on its own, recognised as this one too, both are looked
        at from close, and that one is carried instead if it looks more like the label by this
        likelihood (0-1); 1.0: never look."""

    inputs = {"object": SceneObject, "table": TableEstimate, "objects": list[SceneObject]}
    outputs = {"object": SceneObject, "objects": list[SceneObject]}
    services = ("arm", "gripper", "head", "camera", "base", "clock", "motion", "navigation", "localisation",
                "perception", "knowledge")
    halt_timeout = 5.0

    def start(self) -> None:
        self.obj, self.table, self.objects = self.read("object"), self.read("table"), self.read("objects")
        self.given = self.obj                          # self.obj becomes another known one if a close look says so
        self.left: SceneObject | None = None          # where the object was set down, if not at its place
        self.put_at: tuple[float, float, float] | None = None   # where it was put at its place (nudged, maybe)
        self.unnamed: SceneObject | None = None       # the object given, when a rival turned out to be it
        super().start()

    def work(self, token) -> str:
        obj = self.obj
        name = obj.label or obj.id
        if obj.target is None:
            raise MotionError(f"{name} has no memorised pose: it is not a known object of this table "
                              f"(recognise it first, or learn the table)")
        tolerance = math.radians(self.params.yaw_tolerance)
        if in_place(obj, self.params.position_tolerance, tolerance):
            self.event(f"{name} is in its place already")
            return "in place"
        m, nav, gripper = self.service("motion"), self.service("navigation"), self.service("gripper")
        common = dict(progress=self.progress, event=self.event)
        with m.lock:
            m.set_scene(self.table, self.objects)
            rival = contender_of(obj, self.objects) if self.params.twin_margin < 1.0 else None
            if rival is not None:
                obj = self.obj = self._settled(m, obj, rival, token)
                if in_place(obj, self.params.position_tolerance, tolerance):
                    self.event(f"{name} is in its place already")
                    return "in place"
            if obj.confidence < self.params.identify_below:
                obj = self.obj = self._identified(m, obj, token)
                name = obj.label
                if in_place(obj, self.params.position_tolerance, tolerance):
                    self.event(f"{name} is in its place already")
                    return "in place"
            handle_seen = False        # from close, by the handle search: no second look needed
            if obj.target_period == TURN and obj.symmetry != TURN:
                obj = self._seek_handle(m, nav, obj, token)
                handle_seen = obj.symmetry == TURN
                if handle_seen and in_place(dataclasses.replace(obj, in_place=None),
                                            self.params.position_tolerance, tolerance):
                    self.event(f"{name} is in its place already (its handle shows it turned by less than "
                               f"{self.params.yaw_tolerance:.0f} deg)")
                    return "in place"
            if not handle_seen and _at_place(obj, self.params.position_tolerance):   # out by its yaw alone
                # One view's yaw can be far off (a mug's footprint, a carton's top): turning an object
                # that stood right on that word alone makes it wrong; a second, close look must agree.
                seen = seen_close(m, self.service("perception"), obj, self.table, token)
                if _seen_in_place(seen, obj, tolerance):
                    self.event(f"{name} is in its place already (a close look sees it turned by less than "
                               f"{self.params.yaw_tolerance:.0f} deg)")
                    return "in place"
                self.event(f"{name} stands at its place but turned; a close look "
                           + ("does not see its heading" if seen is None or seen.symmetry == 0 else
                              f"sees it {math.degrees(yaw_error(seen.yaw, obj.target[2], seen.symmetry)):.0f} "
                              f"deg off too (modulo {math.degrees(seen.symmetry):.0f})"))
            held = fetch(m, nav, self.service("perception"), gripper, obj, self.table, self.objects, token,
                         force=self.params.force, **common)
            try:
                self.put_at = put(m, nav, gripper, held, obj.target, self.table, self.objects, token, **common)
            except MotionError as error:
                self.event(f"cannot put {name} at its place ({error}); putting it back")
                where = self._set_down(m, nav, gripper, held, token, common)
                retreat(m, token)
                raise MotionError(f"{name} could not be put at its place and was put {where}: {error}",
                                  final=error.final)
            retreat(m, token)
        self.service("perception").put_in_place(self.table.name, obj, self.service("clock").now())
        self.event(f"{name} restored", at=[round(float(v), 3) for v in self.put_at])
        return "restored"

    def _identified(self, m, obj: SceneObject, token) -> SceneObject:
        """``obj`` as another known object, when a close look recognises it as that one surely and
        more surely than the view that named it; as itself, as surely as the close look says, when
        that confirms its name (so that, put at its place, it is remembered there); else ``obj``."""
        seen = known_from_close(m, self.service("perception"), obj, self.table, token,
                                min_confidence=self.params.identify_below)
        if seen is None or seen.target is None or seen.confidence <= obj.confidence:
            return obj
        if seen.label == obj.label:
            self.event(f"{obj.label} ({obj.id}) is {obj.label} from close up too (confidence {seen.confidence:.2f}, "
                       f"against {obj.confidence:.2f})")
            return dataclasses.replace(obj, likelihood=seen.likelihood, confidence=seen.confidence)
        self.event(f"{obj.label} ({obj.id}) is {seen.label} from close up (confidence {seen.confidence:.2f}, "
                   f"against {obj.confidence:.2f}): it goes to {seen.label}'s place", was=obj.label,
                   now=seen.label)
        return dataclasses.replace(obj, position=seen.position, label=seen.label, likelihood=seen.likelihood,
                                   confidence=seen.confidence, target=seen.target,
                                   target_period=seen.target_period, in_place=seen.in_place)

    def _settled(self, m, obj: SceneObject, rival: SceneObject, token) -> SceneObject:
        """``obj``, or the ``rival`` for its name (:func:`~skills.services.twins.contender_of`) as its close
        look sees it, when the close looks at both say the rival is it (:func:`settle_twin`)."""
        perception = self.service("perception")
        theirs = identified_close(m, perception, rival, self.table, token)
        if theirs is None or theirs.label != obj.label:
            return obj
        mine = identified_close(m, perception, obj, self.table, token)
        if settle_twin(theirs, mine, self.params.twin_margin, self.params.identify_below) != "this":
            return obj
        self.unnamed = not_labelled(dataclasses.replace(mine, id=obj.id), obj.label)
        self.event(f"{obj.label} ({obj.id}) looks less like {obj.label} from close up than {rival.id}, taken for "
                   f"rubbish ({said_of(mine, obj.label)} against {theirs.likelihood:.2f}): {rival.id} is "
                   f"{obj.label}, and goes to its place", was=obj.id, now=rival.id)
        return dataclasses.replace(theirs, id=rival.id)

    def _seek_handle(self, m, nav, obj: SceneObject, token) -> SceneObject:
        """``obj`` with the heading its handle gives, looked for from here, then from other table sides.

        Its memorised yaw came from its handle, and no view so far showed the
        handle (behind the body, or in the cone straight behind it where the
        TOF's mixed pixels make it useless): turning it by its round top's yaw
        would be a guess. Returns ``obj`` as it was when no side shows it.
        """
        perception, name = self.service("perception"), obj.label or obj.id
        where = self.table.to_map(obj.position)
        here = nav.here()
        try:
            goals = nav.table_goals(self.table.pose, self.table.size, toward=where, name=self.table.name)
        except MotionError:
            goals = []
        others = [g for g in goals if np.hypot(*(g.pose[:2] - here[:2])) > 0.3][:self.params.handle_sides]
        for goal in [None, *others]:
            if goal is not None:
                m.move_named("stow", token)
                nav.go([goal], token, self.progress)
            seen = seen_close(m, perception, obj, self.table, token)
            if seen is not None and seen.symmetry == TURN:
                self.event(f"{name}'s handle seen from " + ("here" if goal is None else goal.name),
                           yaw=round(math.degrees(seen.yaw), 1))
                return dataclasses.replace(obj, position=seen.position, yaw=seen.yaw, yaw_period=TURN)
        self.event(f"{name}'s handle shows from none of {1 + len(others)} sides: its heading is a guess")
        return obj

    def _set_down(self, m, nav, gripper, held, token, common) -> str:
        """Put a held object back where it was taken from, else on the nearest free spot (:func:`set_down`)."""
        seen = held.object
        back = (*seen.position, seen.yaw)
        where = set_down(m, nav, gripper, held, [back], self.table, self.objects, token, **common)
        self.left = dataclasses.replace(self.obj, position=(float(where[0]), float(where[1])), yaw=float(where[2]),
                                        in_place=False)
        if math.hypot(where[0] - back[0], where[1] - back[1]) <= max(NUDGES) + 1e-9:
            return "back where it was"
        self.event(f"{seen.label or seen.id} could not be put back; set down on a free spot", at=list(where))
        return f"down at ({where[0]:+.2f}, {where[1]:+.2f}), a free spot"

    def failed(self, error: Exception) -> None:
        if self.left is not None or self.unnamed is not None:
            self._moved(self.left)

    def done(self, result) -> Status:
        if result == "restored":
            x, y, yaw = self.put_at
            self._moved(dataclasses.replace(self.obj, position=(x, y), yaw=yaw, in_place=True))
        elif self.obj is not self.given:                # identified from close as the known one at its place
            self._moved(self.obj)
        return Status.SUCCESS

    def _moved(self, now: SceneObject | None) -> None:
        """``object``, and its entry in ``objects``, where it stands now: the next skill plans round it there
        (and the object given, if a rival for its name was carried instead, as its close look saw it)."""
        if now is not None:
            self.write("object", now)
        changed = {o.id: o for o in (now, self.unnamed) if o is not None}
        self.write("objects", [changed.get(o.id, o) for o in self.objects])
