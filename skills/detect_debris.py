"""detect_debris: spilt dust and grains on the table (the table GMM), outside the objects."""

from __future__ import annotations

from pydantic import Field

from executive import Skill, Status
from skills.services.perception import PerceptionError
from skills.types import DebrisRegion, Observation, SceneObject, TableEstimate


class DetectDebris(Skill):
    """Find patches of debris too flat to grasp: table pixels unlike the clean table learned.

    The clean table's GMM (hue, saturation, NIR reflectance) comes from
    learn_table. Pixels of the objects (grown by a margin) are left out;
    dirty pixels close together form one region, and each region's
    table-frame box is where to vacuum. No debris is not a failure.
    """

    class Params(Skill.Params):
        near_part: float = Field(1.0, gt=0.0, le=1.0)
        """Share (0-1] of the table's depth searched, from the edge nearest the camera: a view from a
        long side sees its far half at a grazing angle, and leaves it to the view from the other side."""
        near_edge: float = Field(0.0, ge=0.0, le=0.1)
        """Metres in from the edge nearest the camera left out: seen from just above it, the edge's rim
        and side face pass for a strip of dirt."""

    inputs = {"observation": Observation, "table": TableEstimate, "objects": list[SceneObject]}
    outputs = {"debris": list[DebrisRegion]}
    services = ("perception",)

    def start(self) -> None:
        observation, table, objects = self.read("observation"), self.read("table"), self.read("objects")
        perception = self.service("perception")
        p = self.params
        self.job = self.spawn(lambda token: perception.debris(observation, table, objects, p.near_part, p.near_edge))

    def update(self) -> Status:
        if not self.job.done():
            return Status.RUNNING
        try:
            debris = self.job.result()
        except PerceptionError as exc:
            return self.fail(str(exc))
        self.write("debris", debris)
        area = sum(d.area for d in debris)
        self.event(f"{len(debris)} debris region(s), {area * 1e4:.0f} cm^2",
                   regions=[{"id": d.id, "box": [round(v, 3) for v in d.box], "area": round(d.area, 5)}
                            for d in debris])
        return Status.SUCCESS
