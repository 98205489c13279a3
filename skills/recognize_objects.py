"""recognize_objects: which objects are known (and where they belong) and which are rubbish."""

from __future__ import annotations

from executive import Skill, Status
from skills.services.perception import PerceptionError
from skills.types import Observation, SceneObject


class RecognizeObjects(Skill):
    """Recognise each object against the learned ones: known (label, target, in place) or rubbish.

    Colour, texture and shape cues with adaptive weights; each learned object
    is on the table at most once, so labels are given jointly. A known
    object gets its memorised ``target`` (table frame x, y, yaw) and
    ``in_place``: within 3 cm and 15 degrees of it (yaw modulo the
    object's symmetry). Every verdict has a ``confidence`` (0-1); when one
    is below ``min_confidence`` the objects are still written, and the skill
    fails so that the tree can observe again from another head or base pose.
    """

    class Params(Skill.Params):
        table: str = "table"
        """The learned table whose layout gives the targets."""
        min_confidence: float = 0.1
        """Verdicts less sure than this fail the skill (after writing the objects)."""

    inputs = {"observation": Observation, "objects": list[SceneObject]}
    outputs = {"objects": list[SceneObject]}
    services = ("perception",)

    def start(self) -> None:
        observation, objects = self.read("observation"), self.read("objects")
        perception = self.service("perception")
        self.job = self.spawn(lambda token: perception.recognize(observation, objects, self.params.table))

    def update(self) -> Status:
        if not self.job.done():
            return Status.RUNNING
        try:
            objects = self.job.result()
        except PerceptionError as exc:
            return self.fail(str(exc))
        self.write("objects", objects)
        self.event("recognised: " + (", ".join(_describe(o) for o in objects) or "nothing"),
                   objects=[{"id": o.id, "label": o.label, "confidence": round(o.confidence, 3),
                             "in_place": o.in_place} for o in objects])
        unsure = [o for o in objects if o.confidence < self.params.min_confidence]
        if unsure:
            return self.fail("unsure of " + ", ".join(_unsure(o) for o in unsure)
                             + ": observe from another head or base pose", unsure=[o.id for o in unsure])
        return Status.SUCCESS


def _describe(o: SceneObject) -> str:
    if not o.known:
        return f"{o.id} rubbish"
    where = "" if o.in_place is None else (" in place" if o.in_place else " out of place")
    return f"{o.id} {o.label}{where}"


def _unsure(o: SceneObject) -> str:
    if o.partial:
        return f"{o.id} (partly out of view)"
    return f"{o.id} ({'like ' + o.label if o.label else 'rubbish?'}, confidence {o.confidence:.2f})"
