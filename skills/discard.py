"""``discard``: throw a piece of rubbish into the bin of its material.

Burnable rubbish (paper, wood, fabric: ``burnable`` on its
``SceneObject``, from material recognition) goes to the burnable bin,
the rest to the unburnable one. First the head looks at it: a close look
that recognises it as a known object (a distant view may not) keeps it on
the table, and the skill fails saying so; unless another object on the table
already carries that label, ``objects`` then gets it as that known object (its
label, memorised place and confidence from the close look), for the known
objects' pass to put back. When another one does (a twin), the head looks at
that one from close too, and the two close looks decide which of them is the
known object (:func:`settle_twin`): the item is thrown away, or it becomes the
known object and the twin what its own close look saw, or, too close to call,
both stay for another look. The skill grasps it (driving to the side
facing it when needed), stows the arm with it and weighs it there
(``weigh``: the servos' currents against the empty hand's at the same pose,
:mod:`skills.services.weighing`); the weight for the object's size is
evidence of its material beside the NIR reading (glazed ceramic reflects
NIR like paper, but weighs ten times as much: :mod:`perception.heft`), and
the bin is the likelier one after both. Then it drives to the bin, holds
it over the bin's opening with its lowest point ``clearance`` above the
rim and opens the gripper there, at rest: a drop within the opening, not
a throw. Then it stows the arm and drives back to the table side it came
from. ``bin`` gets the bin it went to, and ``objects`` loses it (the skills
after it plan round what is still on the table).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from executive import Status
from skills._worker import WorkerSkill
from perception.material import BURNABLE
from skills.services import weighing
from skills.services.manipulation import CLOSE_FORCE, drop, fetch, identified_close, known_from_close
from skills.services.motion import MotionError
from skills.services.perception import PerceptionError
from skills.services.twins import not_labelled, said_of, settle_twin, twin_of
from skills.types import SceneObject, TableEstimate


class Discard(WorkerSkill):
    """Take a piece of rubbish to the bin its material calls for and drop it in; then return to the table."""

    class Params(WorkerSkill.Params):
        clearance: float = 0.05
        """Metres between the object's lowest point and the bin's rim when it is let go."""
        force: float = CLOSE_FORCE
        """Squeeze force of the gripper, newtons."""
        come_back: bool = True
        """Drive back to the table side it came from afterwards."""
        known_confidence: float = 0.2
        """A close look that recognises the object as known with at least this confidence keeps it
        on the table (the skill fails); 1.0: never look."""
        twin_margin: float = 0.25
        """When another object carries the label the close look gives, the likelihood (0-1) by which
        one close look must beat the other's to settle which of the two is the known object (at 0.1,
        a crushed can beat the peach can it looked like, 0.77 to 0.65, and the can was thrown away)."""
        weigh: bool = True
        """Weigh the object in the hand and let its weight for its size correct the NIR's bin."""

    inputs = {"object": SceneObject, "table": TableEstimate, "objects": list[SceneObject]}
    outputs = {"bin": str, "objects": list[SceneObject]}
    services = ("arm", "gripper", "head", "camera", "base", "clock", "motion", "navigation", "localisation",
                "perception", "knowledge")
    halt_timeout = 5.0

    def start(self) -> None:
        self.obj, self.table, self.objects = self.read("object"), self.read("table"), self.read("objects")
        self.known: list[SceneObject] = []        # as close looks saw them, when it keeps the object
        super().start()

    def work(self, token) -> str:
        obj = self.obj
        name = obj.label or obj.id
        if obj.burnable is None:
            raise MotionError(f"the material of {name} is not known: recognise its material first")
        kind = "burnable" if obj.burnable else "unburnable"
        m, nav, gripper = self.service("motion"), self.service("navigation"), self.service("gripper")
        bins = nav.bins()
        if kind not in bins:
            raise MotionError(f"no {kind} bin was taught: teach the bins first (teach_bins)")
        with m.lock:
            m.set_scene(self.table, self.objects)
            here = nav.here()
            if self.params.weigh:
                weighing.ensure_tare(m, token)
            if self.params.known_confidence < 1.0:
                self._keep_if_known(m, obj, token)
            held = fetch(m, nav, self.service("perception"), gripper, obj, self.table, self.objects, token,
                         force=self.params.force, progress=self.progress, event=self.event)
            side = nav.here()
            moved = bool(np.hypot(*(side[:2] - here[:2])) > 0.05)
            m.move_named("stow", token)
            if self.params.weigh:
                weighed = self._weighed(m, obj, kind, token)
                if weighed in bins:
                    kind = weighed
                else:
                    self.event(f"no {weighed} bin was taught: {name} goes into the {kind} one, as NIR said")
            nav.go(nav.bin_goals(kind), token, self.progress)
            m.set_scene(self.table, self.objects)
            b = bins[kind]
            rim = m.base_T_map() @ np.array([b.position[0], b.position[1], b.height, 1.0])
            drop(m, gripper, held, rim[:3], token, clearance=self.params.clearance)
            self.event(f"{name} dropped into the {kind} bin")
            if self.params.weigh:
                weighing.tare(m, token)          # the empty hand at stow: the next weighing's reference
            m.move_named("stow", token)
            if self.params.come_back:
                # back to the side it took the object from (where it stood before, if that was nearer)
                target = self.table.to_map(obj.position)
                goals = nav.table_goals(self.table.pose, self.table.size, toward=target, name=self.table.name)
                back = side if moved else here
                goals.sort(key=lambda g: float(np.hypot(*(g.pose[:2] - back[:2]))))
                nav.go(goals, token, self.progress)
        return kind

    def _keep_if_known(self, m, obj: SceneObject, token) -> None:
        """Fail (for good) when a close look recognises ``obj`` as a known object; see the module doc."""
        seen = known_from_close(m, self.service("perception"), obj, self.table, token,
                                min_confidence=self.params.known_confidence)
        if seen is None:
            return
        twin = twin_of(seen, obj, self.objects)
        said = f"{obj.id} looks like the known {seen.label} from close up (confidence {seen.confidence:.2f})"
        if twin is None:
            self.known = [dataclasses.replace(seen, id=obj.id)]
            raise MotionError(f"{said}: not thrown away; it is put back with the known objects", final=True)
        self._settle(m, obj, seen, twin, said, token)

    def _settle(self, m, obj: SceneObject, seen: SceneObject, twin: SceneObject, said: str, token) -> None:
        """Look at the ``twin`` from close too; return if ``obj`` is rubbish after all, else fail saying why."""
        theirs = identified_close(m, self.service("perception"), twin, self.table, token)
        verdict = settle_twin(seen, theirs, self.params.twin_margin, self.params.known_confidence)
        compared = f"{seen.likelihood:.2f} against {twin.id}'s {said_of(theirs, seen.label)}"
        if verdict == "twin":
            self.event(f"{said}, but {twin.id} on the table looks more like it from close up ({compared}): "
                       f"thrown away")
            return
        if verdict == "this":
            self.known = [dataclasses.replace(seen, id=obj.id),
                          not_labelled(dataclasses.replace(theirs, id=twin.id), seen.label)]
            raise MotionError(f"{said}, more than {twin.id} on the table, taken for it ({compared}): not thrown "
                              f"away; it is put back with the known objects, and {twin.id} is "
                              f"{theirs.label or 'rubbish'}", final=True)
        raise MotionError(f"{said}, but {twin.id} on the table was taken for {seen.label} ({compared}): "
                          f"not thrown away; observe both again", final=True)

    def failed(self, error: Exception) -> None:
        if self.known:
            seen = {o.id: o for o in self.known}
            self.write("objects", [seen.get(o.id, o) for o in self.objects])

    def _weighed(self, m, obj: SceneObject, kind: str, token) -> str:
        """The bin after weighing: the NIR posteriors times the weight's likelihood for the object's size."""
        name = obj.label or obj.id
        weight = weighing.weigh(m, token)
        try:
            posteriors = self.service("perception").heft(obj, weight.mass, weight.sigma)
        except PerceptionError as exc:               # no NIR posteriors or no heft model: the NIR bin stands
            self.event(f"{name} weighs {weight.mass * 1e3:.0f} g; not used ({exc})")
            return kind
        burnable = sum(p for c, p in posteriors.items() if c in BURNABLE)
        weighed = "burnable" if burnable >= 0.5 else "unburnable"
        material = max(posteriors, key=posteriors.get)
        density = weight.mass / float(np.prod(obj.size))
        self.event(f"{name} weighs {weight.mass * 1e3:.0f} +- {weight.sigma * 1e3:.0f} g ({density:.0f} kg/m^3): "
                   f"{material}, {weighed}" + ("" if weighed == kind else f" (NIR said {kind})"),
                   mass=round(weight.mass, 4), sigma=round(weight.sigma, 4),
                   posteriors={c: round(p, 3) for c, p in posteriors.items()})
        return weighed

    def done(self, kind: str) -> Status:
        self.write("bin", kind)
        self.write("objects", [o for o in self.objects if o.id != self.obj.id])    # nothing to plan round there
        return Status.SUCCESS
