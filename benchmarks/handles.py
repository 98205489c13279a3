"""Perception: a mug's heading from its handle, seen from the places the robot looks from.

Each mug of the catalogue stands on a table at twelve yaws (30 deg apart,
offset by the seed, at a spot the seed picks) and is seen from four places:
the near side's start pose, a step closer, and the two ends of the table
(where ``restore_object`` looks for a handle no view has shown). Every frame
goes through :func:`perception.objects.extract_objects` under each variant of
:class:`perception.heading.HandleSearch`, side by side on the same frames:

- **visible**: views where the handle is at least ``VISIBLE`` deg off the
  line of sight behind the mug (in the cone straight behind, the body hides
  it and no rule is meant to see it);
- **shown**: visible views whose mug has a heading over a whole turn;
  **wrong**: headings more than 20 deg from the truth (any view);
- **false**: views of a can, a carton or a cup (no handle) that came out
  with a heading over a whole turn.

Variants: the default; the rim's radius from the top's enclosing circle with
a 1 cm gap (the rule before 2026-12-21, less the height and fill bounds
added with the default); the median for the rim; the default rim, 1 cm gap.

    .venv/bin/python benchmarks/handles.py [--seed N] [--quick] [--json FILE]
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import seeded  # noqa: E402
from hardware.sim import catalogue  # noqa: E402
from hardware.sim.scene import Scene  # noqa: E402
from hardware.sim.world import World  # noqa: E402
from perception.frame import Frame  # noqa: E402
from perception.heading import HandleSearch  # noqa: E402
from perception.objects import Extraction, extract_objects  # noqa: E402
from perception.table import detect_table  # noqa: E402

TABLE = "grey_table"
MUGS = ("red_mug", "pink_mug", "mug_white")
OTHERS = ("cola_can", "tuna_can", "juice_carton", "cup_white")
VISIBLE = 60.0          # deg off straight behind
WRONG = 20.0            # deg
VARIANTS = {
    "default": Extraction(),
    "enclosing circle, gap 1 cm": replace(Extraction(), handle=HandleSearch(rim=None, gap=0.01)),
    "rim p50": replace(Extraction(), handle=HandleSearch(rim=50.0)),
    "rim p60, gap 1 cm": replace(Extraction(), handle=HandleSearch(gap=0.01)),
}


def views(spot) -> list[tuple[str, tuple[float, float, float], float, float]]:
    """(name, base pose, head pan, head tilt) of the four places, the head aimed at ``spot`` (table x, y)."""
    length, width = catalogue.item(TABLE, catalogue.TableKind).size[:2]
    target = (2.0 + spot[0], spot[1])
    out = []
    for name, base in (("near side", (2.0 - length / 2 - 0.45, 0.1, 0.0)),
                       ("a step closer", (2.0 - length / 2 - 0.3, 0.0, 0.0)),
                       ("end +y", (2.0, width / 2 + 0.45, -math.pi / 2)),
                       ("end -y", (2.0, -width / 2 - 0.45, math.pi / 2))):
        dx, dy = target[0] - base[0], target[1] - base[1]
        out.append((name, base, math.atan2(dy, dx) - base[2], math.atan2(0.55, math.hypot(dx, dy))))
    return out


def frame(item: str, spot, yaw: float, base, pan: float, tilt: float):
    scene = Scene(name="handles", location=1, seed=0)
    scene.add_table(TABLE, (2.0, 0.0, 0.0))
    scene.base = base
    scene.joints = {"head_tilt_joint": tilt, "head_pan_joint": pan}
    name = scene.place(item, spot, yaw)
    world = World(scene, seed=0)
    f = Frame.of(world.camera.capture())
    return f, next(o for o in world.ground_truth().objects if o.name == name).pose


def _wrap_deg(a: float) -> float:
    return math.degrees((a + math.pi) % (2 * math.pi) - math.pi)


def run(seed: int, quick: bool) -> dict:
    rng = np.random.default_rng(seed)
    spot = (float(rng.uniform(-0.25, 0.1)), float(rng.uniform(-0.15, 0.15)))
    start = float(rng.uniform(0, 30))
    yaws = np.radians(start + np.arange(0, 360, 60 if quick else 30))
    items = (MUGS[:1] + OTHERS[::2]) if quick else (MUGS + OTHERS)
    out = {v: {"visible": 0, "shown": 0, "wrong": 0, "errors": [], "others": 0, "false": 0, "misses": [],
                 "false_views": []}
           for v in VARIANTS}
    for item in items:
        for where, base, pan, tilt in views(spot):
            for yaw in yaws:
                f, truth = frame(item, spot, float(yaw), base, pan, tilt)
                table = detect_table(f.cloud)
                centre, ahead = table.to_table(np.vstack([truth[:3, 3], truth[:3, 3] + truth[:3, 0]]))[:, :2]
                facing = math.atan2(*(ahead - centre)[::-1])
                camera = table.to_table(f.cloud.origin[None])[0, :2]
                off_behind = abs(_wrap_deg(facing - math.atan2(*(centre - camera)[::-1])))
                for variant, params in VARIANTS.items():
                    found = extract_objects(f.cloud, table, f.registration, params, nir=f.nir)
                    obj = max(found, key=lambda o: len(o.points)) if found else None
                    turn = obj is not None and obj.yaw_period == 2 * math.pi
                    r = out[variant]
                    if item not in MUGS:
                        r["others"] += 1
                        r["false"] += turn
                        if turn:
                            r["false_views"].append(f"{item} from {where}")
                        continue
                    if off_behind >= VISIBLE:
                        r["visible"] += 1
                        r["shown"] += turn
                        if not turn:
                            r["misses"].append(f"{item} from {where}, handle {off_behind:.0f} deg off behind")
                    if turn:
                        error = abs(_wrap_deg(obj.yaw - facing))
                        r["errors"].append(round(error, 1))
                        r["wrong"] += error > WRONG
    for r in out.values():
        e = r.pop("errors")
        r["median_error_deg"] = float(np.median(e)) if e else None
        r["max_error_deg"] = float(np.max(e)) if e else None
    return {"seed": seed, "spot": spot, "yaws": len(yaws), "mugs": [i for i in items if i in MUGS],
            "others": [i for i in items if i not in MUGS], "variants": out}


def table(result: dict) -> str:
    lines = [f"mugs {', '.join(result['mugs'])}; no handle: {', '.join(result['others'])}; "
             f"{result['yaws']} yaws x 4 places at table ({result['spot'][0]:+.2f}, {result['spot'][1]:+.2f})",
             f"{'variant':26s} {'shown / visible':>16s} {'wrong':>6s} {'median':>7s} {'max':>5s} "
             f"{'false / views':>14s}"]
    for v, r in result["variants"].items():
        med = "-" if r["median_error_deg"] is None else f"{r['median_error_deg']:.1f}"
        top = "-" if r["max_error_deg"] is None else f"{r['max_error_deg']:.0f}"
        lines.append(f"{v:26s} {r['shown']:7d} / {r['visible']:<6d} {r['wrong']:6d} {med:>7s} {top:>5s} "
                     f"{r['false']:7d} / {r['others']:<5d}")
    return "\n".join(lines)


def _worth_a_look(result: dict) -> list[str]:
    default = result["variants"]["default"]
    return ["  missed: " + m for m in default["misses"]] + ["  false: " + m for m in default["false_views"]]


def main(argv=None) -> int:
    return seeded.main(argv, __doc__, run, table, quick="one mug, two others, six yaws",
                       verbose=("list the default's misses and false handles", _worth_a_look))


if __name__ == "__main__":
    sys.exit(main())
