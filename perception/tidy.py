"""Tidy-state comparison: how far the table is from the layout it memorised.

In the learning phase the robot memorises a :class:`Layout`: which known
objects stand on the table and where (table-frame x, y and yaw). After
cleaning it compares what it sees with that layout (:func:`compare`):

- a known object is **in place** when its position is within
  ``position_tolerance`` and its yaw within ``yaw_tolerance`` of the
  memorised pose, else **out of place** (with both errors);
- a memorised object not seen is **missing**, unless its place is named
  ``hidden`` (behind another object in the views: the caller judges), where
  it is taken to stand; a known object seen but not in the layout (or seen
  twice) is **extra**;
- unknown objects still on the table are **rubbish** left;
- debris regions still detected add up to the **debris area**.

The **tidy score** is ``(in_place + hidden) / (layout objects + extra + rubbish +
debris regions)``: 1 for a tidy table, and every defect costs as much as
one misplaced object. ``tidy`` is the strict verdict: everything in place (or hidden),
no extra object, no rubbish and less debris than ``debris_tolerance``.

Surprise: yaw is compared modulo the object's symmetry (``yaw_period``):
a box's footprint looks the same turned by 180 degrees, a can's by any
angle, so a can is never out of place for its yaw.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import asdict, dataclass, field

import numpy as np


@dataclass
class Placement:
    """Where one known object belongs (table frame)."""

    name: str
    x: float
    y: float
    yaw: float = 0.0
    yaw_period: float = np.pi       # 0: yaw does not matter


@dataclass
class Layout:
    """The memorised tidy state of one table."""

    placements: list[Placement]
    table_pose: list[list[float]] | None = None   # 4x4 world pose of the table frame at learning
    meta: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"placements": [asdict(p) for p in self.placements], "table_pose": self.table_pose,
                "meta": self.meta}

    @classmethod
    def from_dict(cls, data: dict) -> "Layout":
        return cls([Placement(**p) for p in data["placements"]], data.get("table_pose"),
                   data.get("meta", {}))


@dataclass
class Seen:
    """One object seen on the table now: its verdict (None = unknown) and pose."""

    name: str | None
    x: float
    y: float
    yaw: float = 0.0


@dataclass
class Misplaced:
    name: str
    position_error: float       # metres
    yaw_error: float            # radians (0 when the yaw does not matter)
    x: float
    y: float


@dataclass
class TidyReport:
    in_place: list[str]
    out_of_place: list[Misplaced]
    missing: list[str]
    extra: list[Seen]
    rubbish: list[Seen]
    debris_area: float          # m^2
    debris_regions: int
    score: float                # 0..1
    tidy: bool
    hidden: list[str] = field(default_factory=list)   # not seen, its place seen by no view


def yaw_error(a: float, b: float, period: float) -> float:
    """Smallest angle between two yaws, modulo ``period`` (0 = any yaw matches)."""
    if period <= 0:
        return 0.0
    d = (a - b) % period
    return float(min(d, period - d))


def compare(layout: Layout, seen: list[Seen], debris_areas: list[float] = (), *,
            position_tolerance: float = 0.03, yaw_tolerance: float = np.radians(15.0),
            debris_tolerance: float = 5e-4, hidden: Collection[str] = ()) -> TidyReport:
    """Compare the objects and debris seen now with the memorised ``layout``; ``hidden`` names the
    memorised objects whose places no view shows (those not seen are taken to stand there)."""
    by_name: dict[str, list[Seen]] = {}
    rubbish = []
    for s in seen:
        if s.name is None:
            rubbish.append(s)
        else:
            by_name.setdefault(s.name, []).append(s)
    in_place, out, missing, extra, unseen = [], [], [], [], []
    for p in layout.placements:
        candidates = by_name.pop(p.name, [])
        if not candidates:
            (unseen if p.name in hidden else missing).append(p.name)
            continue
        dist = [np.hypot(c.x - p.x, c.y - p.y) for c in candidates]
        best = int(np.argmin(dist))
        c = candidates.pop(best)
        extra.extend(candidates)
        e_yaw = yaw_error(c.yaw, p.yaw, p.yaw_period)
        if dist[best] <= position_tolerance and e_yaw <= yaw_tolerance:
            in_place.append(p.name)
        else:
            out.append(Misplaced(p.name, float(dist[best]), e_yaw, c.x, c.y))
    for rest in by_name.values():
        extra.extend(rest)
    area = float(sum(debris_areas))
    items = len(layout.placements) + len(extra) + len(rubbish) + len(list(debris_areas))
    score = (len(in_place) + len(unseen)) / items if items else 1.0
    tidy = (len(in_place) + len(unseen) == len(layout.placements) and not extra and not rubbish
            and area <= debris_tolerance)
    return TidyReport(in_place, out, missing, extra, rubbish, area, len(list(debris_areas)),
                      float(score), bool(tidy), unseen)
