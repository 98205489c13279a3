"""recognize_material: what an unknown object is made of (NIR reflectance), hence its bin."""

from __future__ import annotations

import dataclasses

from executive import Skill, Status
from perception.material import BURNABLE
from skills.services.manipulation import LOOK_WITHIN
from skills.services.perception import PerceptionError
from skills.types import Observation, SceneObject


class RecognizeMaterial(Skill):
    """Recognise an object's material from the TOF camera's NIR image (the material map).

    Writes ``object`` with ``material`` (wood, fabric, paper: burnable;
    plastic, can, ceramic: unburnable), ``burnable`` and
    ``material_confidence``: the probability of that bin (wood, fabric and
    paper's posteriors summed, or the others'), since the bin is what the
    decision is for. If the object was detected in another observation it
    is found again in this one by its table-frame position (observe it
    again from closer, then call this skill): it keeps its id and
    recognition, and takes this observation's geometry. Fails, after writing the
    object, when the bin is less sure than ``min_confidence``, and without
    writing when the map was not learned for this distance and angle or
    the object shows no usable NIR pixels: the reason says where to look
    from.
    """

    class Params(Skill.Params):
        table: str = "table"
        """The learned table, to find the object again in a new observation."""
        min_confidence: float = 0.7
        """The bin decision must be at least this sure (0.5-1)."""

    inputs = {"observation": Observation, "object": SceneObject}
    outputs = {"object": SceneObject}
    services = ("perception",)

    def start(self) -> None:
        observation, obj = self.read("observation"), self.read("object")
        perception = self.service("perception")

        def work(token):
            here = obj
            if obj.detail is None or obj.detail.meta.get("stamp") != observation.stamp:
                # as far as a grasp's second look searches: an irregular object's footprint centre
                # moves by centimetres between a distant and a close view
                seen = perception.locate(observation, obj, self.params.table, within=LOOK_WITHIN)
                if seen is None:
                    return obj, None
                here = dataclasses.replace(obj, position=seen.position, yaw=seen.yaw, size=seen.size,
                                           shape=seen.shape, color_box=seen.color_box, detail=seen.detail)
            return here, perception.material(observation, here)

        self.job = self.spawn(work)

    def update(self) -> Status:
        if not self.job.done():
            return Status.RUNNING
        try:
            here, result = self.job.result()
        except PerceptionError as exc:
            return self.fail(str(exc))
        if result is None:
            return self.fail(f"{here.id} (at {here.position[0]:+.2f}, {here.position[1]:+.2f} on the table) is "
                             f"not in this observation: look at it and observe again")
        if result.status != "ok":
            return self.fail(f"{here.id}: material not recognised ({result.status.replace('_', ' ')}): {result.hint}")
        burnable = sum(p for m, p in result.posteriors.items() if m in BURNABLE)
        sure = burnable if result.burnable else 1.0 - burnable
        found = dataclasses.replace(here, material=result.material, burnable=result.burnable,
                                    material_confidence=float(sure),
                                    material_posteriors={m: float(p) for m, p in result.posteriors.items()})
        self.write("object", found)
        self.event(f"{found.id}: {result.material} ({'burnable' if result.burnable else 'unburnable'}, "
                   f"{sure:.2f} sure)", posteriors={m: round(p, 3) for m, p in result.posteriors.items()},
                   coverage=round(result.coverage, 3))
        if sure < self.params.min_confidence:
            ranked = sorted(result.posteriors.items(), key=lambda kv: -kv[1])[:3]
            return self.fail(f"{found.id}: unsure whether it is burnable ({sure:.2f}; "
                             + ", ".join(f"{m} {p:.2f}" for m, p in ranked)
                             + "): observe it again from closer or from another side", material=result.material)
        return Status.SUCCESS
