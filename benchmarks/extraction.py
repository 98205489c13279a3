"""Perception: object extraction against the simulator's per-pixel truth.

The cleaning task's own scenes (``hardware.sim.generate``: the tidy table of
each seed and its mess) are seen from where the learn and clean trees look:
the start pose and a step closer, each with the four head poses of
``learn_table``. Every frame goes through :func:`perception.objects.extract_objects`
under each variant of the plan-view merge rules, side by side on the same
frames, and each detection is compared with the TOF image's instance ids:

- a **sighting** is a table object with at least ``MIN_PIXELS`` TOF pixels;
- **merged**: a sighting whose detection also holds at least ``SHARE`` of
  its pixels' count from another object (two objects learned as one);
- **split**: a sighting whose pixels fall in two or more detections with at
  least ``SHARE`` of them each (one object taken for two: a fragment becomes
  rubbish);
- **missed**: a sighting no detection holds ``SHARE`` of;
- **phantom**: a detection with no object's pixels in most of it.

Variants: the default, the shadow rule without its reach (as it was before
2026-12-21), other reaches, no shadow rule, and image clustering.

    .venv/bin/python benchmarks/extraction.py [--seed N] [--quick] [--json FILE] [--scenes N]
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from figures import write_json  # noqa: E402
from hardware.sim import generate  # noqa: E402
from hardware.sim.world import World  # noqa: E402
from perception.frame import Frame  # noqa: E402
from perception.objects import Extraction, extract_objects  # noqa: E402
from perception.table import detect_table  # noqa: E402

MIN_PIXELS = 15
SHARE = 0.15
HEADS = ((0.0, 0.35), (0.0, 0.6), (0.35, 0.5), (-0.35, 0.5))   # learn_table's views
STEP = 0.23                                                      # learn_table's step closer (m)
VARIANTS = {
    "default": Extraction(),
    "reach 0.3": replace(Extraction(), shadow_reach=0.3),
    "reach 1.0": replace(Extraction(), shadow_reach=1.0),
    "no reach (before)": replace(Extraction(), shadow_reach=float("inf")),
    "top from the highest point (before)": replace(Extraction(), shadow_top=100.0),
    "no shadow rule": replace(Extraction(), shadow_merge=False),
    "image clustering": replace(Extraction(), clustering="image"),
}
COUNTS = ("sightings", "merged", "split", "missed", "phantoms", "detections")


def frames(seed: int):
    """(scene name, frame, TOF instance ids, {instance: object name}) of every view of a seed's scenes."""
    tidy = generate.tidy(seed, graspable=True)
    for scene in (tidy, generate.mess(tidy, seed, graspable=True)):
        for step in (0.0, STEP):
            for pan, tilt in HEADS:
                s = copy.deepcopy(scene)
                s.base = (scene.base[0] + step, scene.base[1], scene.base[2])
                s.joints = {"head_tilt_joint": tilt, "head_pan_joint": pan}
                world = World(s, seed=seed)
                sensor = world.camera.capture()
                truth = world.ground_truth()
                names = {o.instance: o.name for o in truth.objects if o.table is not None}
                yield (f"{scene.name} +{step:.2f} m, head {pan:+.2f}/{tilt:.2f}", Frame.of(sensor),
                       truth.labels(sensor).tof, names)


def score(found, ids: np.ndarray, names: dict[int, str]) -> tuple[dict, list[str]]:
    """The counts of one frame's detections against its instance image, and what went wrong."""
    counts = dict.fromkeys(COUNTS, 0)
    notes = []
    visible = {i: int((ids == i).sum()) for i in names}
    visible = {i: n for i, n in visible.items() if n >= MIN_PIXELS}
    held = {i: [] for i in visible}             # detection indices holding SHARE of each sighting
    counts["detections"] = len(found)
    for k, obj in enumerate(found):
        inside = ids[obj.tof_mask]
        members = [i for i in visible if (inside == i).sum() >= SHARE * visible[i]]
        for i in members:
            held[i].append(k)
        if max(((inside == i).sum() for i in names), default=0) < 0.5 * len(inside):
            counts["phantoms"] += 1
        if len(members) > 1:
            notes.append("merged " + " + ".join(names[i] for i in members))
    for i, ks in held.items():
        counts["sightings"] += 1
        if not ks:
            counts["missed"] += 1
            notes.append(f"missed {names[i]}")
        elif len(ks) > 1:
            counts["split"] += 1
            notes.append(f"split {names[i]} in {len(ks)}")
        if any(sum((ids[found[k].tof_mask] == j).sum() >= SHARE * visible[j] for j in visible) > 1 for k in ks):
            counts["merged"] += 1
    return counts, notes


def run(seeds: list[int], verbose: bool) -> dict:
    totals = {v: dict.fromkeys(COUNTS, 0) for v in VARIANTS}
    times = {v: 0.0 for v in VARIANTS}
    problems = {v: [] for v in VARIANTS}
    views = 0
    for seed in seeds:
        for where, frame, ids, names in frames(seed):
            views += 1
            table = detect_table(frame.cloud)
            # Untimed first pass: the first extraction of a frame pays ~3 ms of cold caches, which
            # would otherwise go to whichever variant comes first.
            extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
            for variant, params in VARIANTS.items():
                t0 = time.perf_counter()
                found = extract_objects(frame.cloud, table, frame.registration, params, nir=frame.nir)
                times[variant] += time.perf_counter() - t0
                counts, notes = score(found, ids, names)
                for key in COUNTS:
                    totals[variant][key] += counts[key]
                problems[variant] += [f"seed {seed} {where}: {n}" for n in notes]
                if verbose and notes:
                    print(f"  {variant:18s} seed {seed} {where}: {'; '.join(notes)}")
    return {"seeds": seeds, "views": views,
            "variants": {v: {**totals[v], "ms_per_frame": round(1000 * times[v] / max(views, 1), 1),
                             "problems": problems[v]} for v in VARIANTS}}


def table(result: dict) -> str:
    lines = [f"{result['views']} views of {len(result['seeds'])} seeds' tidy and messy tables "
             f"(seeds {result['seeds'][0]}-{result['seeds'][-1]})",
             f"{'variant':18s} {'sightings':>9s} {'merged':>7s} {'split':>6s} {'missed':>7s} "
             f"{'phantoms':>8s} {'ms/frame':>8s}"]
    for v, r in result["variants"].items():
        lines.append(f"{v:18s} {r['sightings']:9d} {r['merged']:7d} {r['split']:6d} {r['missed']:7d} "
                     f"{r['phantoms']:8d} {r['ms_per_frame']:8.1f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0, help="first scene seed")
    ap.add_argument("--scenes", type=int, default=None, help="seeds to run (default 16, quick 3)")
    ap.add_argument("--quick", action="store_true", help="three seeds")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--verbose", action="store_true", help="print every frame's problems")
    args = ap.parse_args(argv)
    n = args.scenes or (3 if args.quick else 16)
    result = run(list(range(args.seed, args.seed + n)), args.verbose)
    print(table(result))
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
