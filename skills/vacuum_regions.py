"""``vacuum_regions``: vacuum every debris region on the table.

For each region (a table-frame box from ``detect_debris``), a
boustrophedon pass (``planning.arm.vacuum``): lanes along the region's
longer side, ``lane_spacing`` apart (less than the nozzle's reach, so
they overlap), the nozzle pointing down ``working_height`` above the
table, suction on for the pass and off after it (also when halted).
Regions out of the arm's reach are reached by driving to the table side
facing them. When the arm cannot pass a region because objects are in
its way (the wrist above the nozzle meets a tall neighbour from every
side), up to ``move_aside`` of them are set down on free spots of the
table (the next in the way once the first is gone too), the region is
passed, and each is put back where it stood, as a person clears a spot
before wiping it. The skill succeeds when every
region was passed; one that could not be (out of reach from every side,
still blocked) does not stop the others, and the failure names them.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

from pydantic import Field

from executive import Status
from skills._worker import WorkerSkill
from skills.services.manipulation import (Reach, fetch, free_spots, plan_vacuum, put, put_first, retreat, set_down,
                                         vacuum)
from skills.services.motion import MotionError
from skills.services.navigation import NavigationError
from skills.types import DebrisRegion, SceneObject, TableEstimate


class VacuumRegions(WorkerSkill):
    """Sweep the vacuum nozzle over each debris region with suction on; succeed when all were passed."""

    class Params(WorkerSkill.Params):
        lane_spacing: float = Field(0.025, gt=0.0, le=0.04)
        """Metres between neighbouring lanes (the nozzle takes about 4 cm: at most 0.04)."""
        working_height: float = Field(0.01, ge=0.0, le=0.03)
        """Nozzle height above the table while passing, metres."""
        margin: float = Field(0.015, ge=0.0, le=0.05)
        """Metres the pass reaches beyond each side of the region's box (grains scatter round a spill)."""
        move_aside: int = Field(2, ge=0, le=4)
        """Objects in the arm's way set aside (and put back) to pass a region, at most; 0: never."""

    inputs = {"debris": list[DebrisRegion], "table": TableEstimate, "objects": list[SceneObject]}
    services = ("arm", "gripper", "head", "camera", "vacuum", "base", "clock", "motion", "navigation",
                "localisation", "perception")
    halt_timeout = 5.0

    def start(self) -> None:
        self.regions, self.table, self.objects = self.read("debris"), self.read("table"), self.read("objects")
        super().start()

    def work(self, token) -> list[str]:
        m, nav, vac = self.service("motion"), self.service("navigation"), self.service("vacuum")
        failed, hopeless = [], True
        with m.lock:
            m.set_scene(self.table, self.objects)
            reach = Reach(m, nav, self.table, self.objects, token, event=self.event)
            for k, region in enumerate(self.regions):
                try:
                    try:
                        length = self._pass(m, vac, reach, region, token)
                    except MotionError as error:
                        blockers = in_the_way(error, self._current(m), self.params.move_aside)
                        if not blockers:
                            raise
                        self.event(f"debris {region.id}: {', '.join(_named(o) for o in blockers)} in the way; "
                                   f"setting {'it' if len(blockers) == 1 else 'them'} aside")
                        length = self._cleared(m, vac, region, blockers, token)
                    self.event(f"debris {region.id} vacuumed", length=round(length, 2))
                except (MotionError, NavigationError) as error:
                    failed.append(f"{region.id}: {error}")
                    hopeless &= getattr(error, "final", False)
                    self.event(f"debris {region.id} not vacuumed: {error}")
                self.progress((k + 1) / len(self.regions), "vacuuming")
            retreat(m, token)
        if failed:
            raise MotionError(f"{len(failed)} of {len(self.regions)} debris regions could not be vacuumed: "
                              + "; ".join(failed), final=hopeless)
        return [r.id for r in self.regions]

    def _pass(self, m, vac, reach: Reach, region: DebrisRegion, token) -> float:
        centre = ((region.box[0] + region.box[2]) / 2, (region.box[1] + region.box[3]) / 2)
        plan = reach.plan(centre, f"vacuum debris {region.id}", lambda: plan_vacuum(
            m, region, token, lane_spacing=self.params.lane_spacing, working_height=self.params.working_height,
            pad=self.params.margin))
        return vacuum(m, vac, plan, token)

    def _current(self, m) -> list[SceneObject]:
        """The objects where this robot last put them (the list is from an earlier look)."""
        out = []
        for o in self.objects:
            placed = m.placed.get(o.id)
            if placed is None:
                out.append(o)
            elif placed.pose is not None:
                out.append(replace(o, position=placed.pose[:2], yaw=placed.pose[2]))
        return out

    def _cleared(self, m, vac, region: DebrisRegion, blockers: list[SceneObject], token) -> float:
        """Set ``blockers`` aside, pass ``region``, put them back where they stood (also when the pass fails).

        A spill among several objects shows the next in the way only once the first is gone: while
        the pass still names another and fewer than ``move_aside`` are aside, that one goes too.
        """
        nav, gripper, perception = self.service("navigation"), self.service("gripper"), self.service("perception")
        common = dict(progress=None, event=self.event)
        aside = []
        try:
            while True:
                for obj in blockers:
                    objects = self._current(m)
                    spots = aside_spots(self.table, objects, obj, region, self.params.margin)
                    if not spots:
                        raise MotionError(f"no free spot on the table to set {_named(obj)} aside")
                    held = fetch(m, nav, perception, gripper, obj, self.table, objects, token, **common)
                    aside.append((held.object, self._set_down(m, held, spots, objects, token, common)))
                    retreat(m, token)
                m.set_scene(self.table, self.objects)
                reach = Reach(m, nav, self.table, self._current(m), token, event=self.event)
                try:
                    return self._pass(m, vac, reach, region, token)
                except MotionError as error:
                    gone = {obj.id for obj, _ in aside}
                    blockers = in_the_way(error, [o for o in self._current(m) if o.id not in gone],
                                          self.params.move_aside - len(aside))
                    if not blockers:
                        raise
                    self.event(f"debris {region.id}: {', '.join(_named(o) for o in blockers)} in the way too; "
                               f"setting {'it' if len(blockers) == 1 else 'them'} aside")
        finally:
            for obj, spot in reversed(aside):
                objects = self._current(m)
                moved = replace(obj, position=spot[:2], yaw=spot[2])
                held = fetch(m, nav, perception, gripper, moved, self.table, objects, token, **common)
                self._put_back(m, held, obj, spot, objects, region, token, common)
                retreat(m, token)

    def _put_back(self, m, held, obj: SceneObject, spot, objects, region: DebrisRegion, token, common) -> None:
        """Put ``held`` back where ``obj`` stood; failing that, where it was set aside (it went there) or on
        the nearest free spot (:func:`set_down`): it is never kept in the gripper."""
        nav, gripper = self.service("navigation"), self.service("gripper")
        try:
            put(m, nav, gripper, held, (*obj.position, obj.yaw), self.table, objects, token, **common)
            self.event(f"{_named(obj)} put back after vacuuming debris {region.id}")
        except MotionError as error:
            where = set_down(m, nav, gripper, held, [spot], self.table, objects, token, **common)
            self.event(f"{_named(obj)} could not be put back where it stood ({error}); set down at "
                       f"({where[0]:+.2f}, {where[1]:+.2f}) instead", at=[round(float(v), 3) for v in where])

    def _set_down(self, m, held, spots, objects, token, common) -> tuple[float, float, float]:
        """Put ``held`` on the first of ``spots`` it can be put on (where it went), else back where it stood."""
        nav, gripper = self.service("navigation"), self.service("gripper")
        try:
            return put_first(m, nav, gripper, held, spots, self.table, objects, token, **common)
        except MotionError as error:
            put(m, nav, gripper, held, (*held.object.position, held.object.yaw), self.table, objects, token,
                **common)
            raise MotionError(f"{_named(held.object)} could be set aside nowhere ({error}); put back")

    def done(self, result) -> Status:
        return Status.SUCCESS


def in_the_way(error: MotionError, objects: list[SceneObject], most: int) -> list[SceneObject]:
    """The objects a failed pass names as touched (``obj:<id>``), most often named first, at most ``most``."""
    counts: dict[str, int] = {}
    for name in re.findall(r"\bobj:([\w.-]+)", str(error)):
        counts[name] = counts.get(name, 0) + 1
    by_id = {o.id: o for o in objects}
    named = sorted((i for i in counts if i in by_id), key=lambda i: -counts[i])
    return [by_id[i] for i in named[:most]]


ASIDE = 0.15     # m between a pass's edge and what was set aside: the fingers reach 12 cm beside the nozzle


def aside_spots(table: TableEstimate, objects: list[SceneObject], obj: SceneObject, region: DebrisRegion,
                pad: float, count: int = 3) -> list[tuple[float, float, float]]:
    """Free spots to set ``obj`` aside on, nearest first, its whole footprint ``ASIDE`` clear of the pass
    over ``region`` (its box grown by ``pad``). Clear by its centre alone, what was set aside stood in
    the way: in 50 episodes, 14 of the 30 passes that failed after objects were set aside touched one
    of them (seed 5's box, with a finger, at the first lane)."""
    return [p for p in free_spots(table, objects, obj, obj.position, count=400)
            if _clear_of(p, region, margin=pad + ASIDE + obj.reach)][:count]


def _clear_of(spot, region: DebrisRegion, margin: float) -> bool:
    x0, y0, x1, y1 = region.box
    dx = max(x0 - spot[0], 0.0, spot[0] - x1)
    dy = max(y0 - spot[1], 0.0, spot[1] - y1)
    return math.hypot(dx, dy) >= margin


def _named(obj: SceneObject) -> str:
    return f"{obj.label} ({obj.id})" if obj.label else obj.id
