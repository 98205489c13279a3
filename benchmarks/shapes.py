"""Perception: whether one view tells a box from a round thing, and a box's heading.

Each object stands on a table at twelve yaws (30 deg apart, offset by the
seed, at a spot the seed picks) and is seen from the four places of
``handles.py`` (the near side's start pose, a step closer, the two ends).
Every frame goes through :func:`perception.objects.extract_objects` under
each variant of ``Extraction.box_top``, side by side on the same frames:

- **boxes seen round**: views of a box whose heading came out with no
  symmetry (the yaw then counts for nothing, in learning and in restoring);
- **squares seen square**: views of a square box (a cube, a carton) with
  a quarter turn's symmetry;
- **round seen as boxes**: views of a can, a cup or a jar with any
  symmetry but none or a whole turn (a mug's handle);
- **yaw error**: over the views of a box with a heading, modulo the
  box's symmetry (the grade's: a quarter turn square, else a half), and
  **wrong**: more than 15 deg (the grade's tolerance).

Variants: the default (a nearly square footprint whose top fills at least
0.85 of its rectangle is a square box's), the footprint alone (the rule
before 2026-12-24), and 0.80 / 0.90 for the top.

    .venv/bin/python benchmarks/shapes.py [--seed N] [--quick] [--json FILE]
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
from handles import frame, views  # noqa: E402
from hardware.sim import catalogue  # noqa: E402
from perception.objects import Extraction, extract_objects  # noqa: E402
from perception.table import detect_table  # noqa: E402

SQUARES = ("blue_block", "juice_carton")
OBLONG = ("soap_box", "tea_box", "lime_brick")
ROUND = ("cola_can", "peach_can", "red_pillbox", "black_jar", "cup_white", "yellow_cup")
WRONG = 15.0            # deg: the grade's yaw tolerance
VARIANTS = {
    "default (top 0.85)": Extraction(),
    "footprint only": replace(Extraction(), box_top=None),
    "top 0.80": replace(Extraction(), box_top=0.80),
    "top 0.90": replace(Extraction(), box_top=0.90),
}


def _item_yaw(pose: np.ndarray, table) -> float:
    """The table-frame direction of the item's x axis."""
    centre, ahead = table.to_table(np.vstack([pose[:3, 3], pose[:3, 3] + pose[:3, 0]]))[:, :2]
    return math.atan2(*(ahead - centre)[::-1])


def _error_deg(yaw: float, truth: float, period: float) -> float:
    return abs(math.degrees((yaw - truth + period / 2) % period - period / 2))


def run(seed: int, quick: bool) -> dict:
    rng = np.random.default_rng(seed)
    spot = (float(rng.uniform(-0.25, 0.1)), float(rng.uniform(-0.15, 0.15)))
    start = float(rng.uniform(0, 30))
    yaws = np.radians(start + np.arange(0, 360, 60 if quick else 30))
    items = (SQUARES[:1] + OBLONG[:1] + ROUND[:2]) if quick else (SQUARES + OBLONG + ROUND)
    out = {v: {"box_views": 0, "boxes_round": 0, "square_views": 0, "squares_square": 0, "round_views": 0,
               "round_as_box": 0, "wrong": 0, "errors": [], "misses": []} for v in VARIANTS}
    for item in items:
        spec = catalogue.item(item)
        square = item in SQUARES
        period = math.pi / 2 if square else math.pi
        for where, base, pan, tilt in views(spot):
            for yaw in yaws:
                f, truth = frame(item, spot, float(yaw), base, pan, tilt)
                table = detect_table(f.cloud)
                # the perceived heading is the long side's; the item's x axis is its first size
                facing = _item_yaw(truth, table) + (0.0 if spec.size[0] >= spec.size[1] else math.pi / 2)
                for variant, params in VARIANTS.items():
                    found = extract_objects(f.cloud, table, f.registration, params, nir=f.nir)
                    obj = max(found, key=lambda o: len(o.points)) if found else None
                    seen = 0.0 if obj is None else float(obj.yaw_period)
                    r = out[variant]
                    if item in ROUND:
                        r["round_views"] += 1
                        r["round_as_box"] += seen not in (0.0, 2 * math.pi)
                        continue
                    r["box_views"] += 1
                    r["square_views"] += square
                    r["squares_square"] += square and seen == math.pi / 2
                    if seen in (0.0, 2 * math.pi):
                        r["boxes_round"] += 1
                        r["misses"].append(f"{item} at {math.degrees(yaw):.0f} deg from {where}")
                        continue
                    error = _error_deg(obj.yaw, facing, period)
                    r["errors"].append(round(error, 1))
                    r["wrong"] += error > WRONG
    for r in out.values():
        e = r.pop("errors")
        r["median_error_deg"] = float(np.median(e)) if e else None
        r["p90_error_deg"] = float(np.percentile(e, 90)) if e else None
    return {"seed": seed, "spot": spot, "yaws": len(yaws), "boxes": [i for i in items if i not in ROUND],
            "round": [i for i in items if i in ROUND], "variants": out}


def table(result: dict) -> str:
    lines = [f"boxes {', '.join(result['boxes'])}; round: {', '.join(result['round'])}; "
             f"{result['yaws']} yaws x 4 places at table ({result['spot'][0]:+.2f}, {result['spot'][1]:+.2f})",
             f"{'variant':20s} {'boxes seen round':>17s} {'squares square':>15s} {'round as boxes':>15s} "
             f"{'yaw median':>10s} {'p90':>5s} {'wrong':>6s}"]
    for v, r in result["variants"].items():
        med = "-" if r["median_error_deg"] is None else f"{r['median_error_deg']:.1f}"
        p90 = "-" if r["p90_error_deg"] is None else f"{r['p90_error_deg']:.0f}"
        lines.append(f"{v:20s} {r['boxes_round']:8d} / {r['box_views']:<6d} {r['squares_square']:6d} / "
                     f"{r['square_views']:<6d} {r['round_as_box']:6d} / {r['round_views']:<6d} {med:>10s} "
                     f"{p90:>5s} {r['wrong']:6d}")
    return "\n".join(lines)


def _worth_a_look(result: dict) -> list[str]:
    return ["  seen round: " + m for m in result["variants"]["default (top 0.85)"]["misses"]]


def main(argv=None) -> int:
    return seeded.main(argv, __doc__, run, table, quick="one square box, one oblong, two round things, six yaws",
                       verbose=("list the default's boxes seen round", _worth_a_look))


if __name__ == "__main__":
    sys.exit(main())
