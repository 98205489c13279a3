"""How clean is the table? The simulation's answer key for a cleaning run (tests and benchmarks only).

``grade(tidy, now)`` compares two ground-truth snapshots (``Stagehand.truth()``
dictionaries: the tidy table when it was learned, the world after
``clean_table``) with the cleaning benchmark's criteria:

- every known object within ``position_tolerance`` (3 cm) and
  ``yaw_tolerance`` (15 deg) of its tidy pose; a round object's yaw does
  not count, a box's counts modulo half a turn (a square box's a quarter);
- every rubbish item in the bin its material calls for (burnable or not);
- at least ``debris_removed`` (95 %) of the spilt debris area gone (the particles'
  footprints: a flake counts for more than a grain of salt); the problem
  names each spill still there with the share of its area left.

The robot never sees this: it judges itself with ``verify_tidy``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .catalogue import item

ROUND = frozenset({"ball", "cup", "bottle", "cone", "cylinder", "can", "jar", "vase", "bowl", "plate", "lathe"})


@dataclass
class Grade:
    known: bool
    rubbish: bool
    debris: bool
    debris_removed: float                                 # share of the spilt area gone (particle footprints)
    problems: list[str] = field(default_factory=list)     # one line per object or criterion that failed
    known_count: tuple[int, int] = (0, 0)                 # known objects in place, of all
    rubbish_count: tuple[int, int] = (0, 0)               # rubbish items in their bin, of all

    @property
    def success(self) -> bool:
        return self.known and self.rubbish and self.debris


def grade(tidy: dict, now: dict, *, position_tolerance: float = 0.03, yaw_tolerance: float = math.radians(15.0),
          debris_removed: float = 0.95) -> Grade:
    """Grade the world ``now`` against the ``tidy`` one it was learned from (see the module doc)."""
    known: list[str] = []
    objects = {o["name"]: o for o in now["objects"]}
    for o in tidy["objects"]:
        if o["kind"] != "known":
            continue
        seen = objects.get(o["name"])
        if seen is None or seen["table"] is None:
            where = "gone" if seen is None else f"in {seen['bin']}" if seen["bin"] else "off the table"
            known.append(f"{o['name']}: {where}")
            continue
        error = math.dist(seen["position"][:2], o["position"][:2])
        turn = yaw_error(item(o["item"]), seen["table_pose"][2], o["table_pose"][2])
        if error > position_tolerance or turn > yaw_tolerance:
            known.append(f"{o['name']}: {error * 100:.1f} cm, {math.degrees(turn):.0f} deg from its place")
    rubbish: list[str] = []
    bins = {b["name"]: b["accepts"] for b in now["bins"]}
    for o in now["objects"]:
        if o["kind"] != "rubbish":
            continue
        want = "burnable" if o["burnable"] else "unburnable"
        if o["bin"] is None:
            where = "on the table" if o["table"] else "held" if o["held"] else "on the floor"
            rubbish.append(f"{o['name']} ({o['material']}): {where}, not in the {want} bin")
        elif bins.get(o["bin"]) != want:
            rubbish.append(f"{o['name']} ({o['material']}): in the {bins.get(o['bin'])} bin, not the {want} one")
    removed = 1.0 - float(now.get("debris_remaining", 0.0))
    debris = [] if removed >= debris_removed else \
        [f"debris: {removed * 100:.0f} % removed (at least {debris_removed * 100:.0f} % wanted){_left(now)}"]
    n_known = sum(o["kind"] == "known" for o in tidy["objects"])
    n_rubbish = sum(o["kind"] == "rubbish" for o in now["objects"])
    return Grade(not known, not rubbish, not debris, removed, known + rubbish + debris,
                 (n_known - len(known), n_known), (n_rubbish - len(rubbish), n_rubbish))


def _left(now: dict) -> str:
    """The spills still there, most left first: which kind of debris a run misses tells why."""
    left = sorted(((d["area"] / d["initial_area"], d["kind"]) for d in now.get("debris", ())
                   if d["initial_area"] > 0 and d["area"] > 0), reverse=True)
    return "; left: " + ", ".join(f"{kind} {share * 100:.0f} %" for share, kind in left) if left else ""


def yaw_error(spec, a: float, b: float) -> float:
    """|a - b| (rad) as the grade counts it: modulo the turn that leaves catalogue item ``spec`` looking
    the same (a round one any, a box half a turn, a square box a quarter, anything else a whole one)."""
    if spec.shape in ROUND:
        return 0.0
    if spec.shape == "box":
        period = math.pi / 2 if abs(spec.size[0] - spec.size[1]) < 0.005 else math.pi
    else:
        period = 2 * math.pi
    return abs((a - b + period / 2) % period - period / 2)
