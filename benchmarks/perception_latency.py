"""Perception: time per stage and in total for one frame of a messy table.

One registered frame (176x144 TOF + 640x480 colour) of a simulated table
with about ten objects (known ones and rubbish) and some debris goes
through every stage of ``perception.scene.perceive``: cloud, registration,
table plane, objects, the three cues, recognition, material (of the unknown
objects), debris, tidy comparison. The models are learned first, as the
robot would: a codebook from object-free images, the 50 known objects
(``--views`` views each), a material map from rubbish items not on the
table, the table GMM and the tidy layout from the tidy scene.

Each measured frame is a fresh capture with the head turned slightly, so
nothing is reused between frames. Every configuration runs on the same
world side by side: the table plane by RHT and by RANSAC, and BLAS limited
to one thread or left at its default (small matrix products are far slower
with two threads on a loaded two-core machine), all with ``perceive``'s default
``workers``; one BLAS thread with RHT runs again with the other choice (no
second thread, or one), since whether a second thread pays depends on a free
core. Wall-clock figures depend on the load (printed); ``cpu ms`` is the
process's CPU time (all its threads: it exceeds the wall time where two ran). Recognition also gets
timed against a database of 2500 views (the paper's 50 per object, made by
repeating the learned views), under both BLAS settings, since its cost grows
with the database. The issue's goal, <= 50 ms total per frame, is checked per
configuration (``goal_met`` in the JSON).

    .venv/bin/python benchmarks/perception_latency.py [--seed N] [--quick] [--json FILE]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).parent))

import recognition as bench  # noqa: E402  (the staging helpers)
from figures import write_json  # noqa: E402

from hardware.sim import catalogue, generate  # noqa: E402
from hardware.sim.world import World  # noqa: E402

from perception.features import CUES, FeatureConfig, FeatureExtractor, Features  # noqa: E402
from perception.frame import Frame  # noqa: E402
from perception.learning import Detection, layout_of  # noqa: E402
from perception.material import MaterialMap, PixelSamples  # noqa: E402
from perception.objects import extract_objects  # noqa: E402
from perception.recognition import Recognizer, Views  # noqa: E402
from perception.scene import WORKERS, Models, perceive  # noqa: E402
from perception.table import detect_table  # noqa: E402
from perception.debris import TableModel  # noqa: E402

GOAL_MS = 50.0        # issue 6: total per frame on this machine
STAGES = ("cloud", "registration", "plane", "objects", "features.color", "features.texture",
          "features.shape", "recognition", "material", "debris", "tidy")


def build_models(args, rng, tidy_world) -> tuple[Models, dict]:
    config = FeatureConfig()
    print("latency: codebook ...", file=sys.stderr)
    codebook = bench.learn_codebook(config, args.seed, 3 if args.quick else 6, 500)
    extractor = FeatureExtractor(config, codebook)
    known = catalogue.known_objects()
    spot = bench.learn_spot(catalogue.item(bench.STAGE_TABLE, catalogue.TableKind))
    views = []
    for k, it in enumerate(known):
        print(f"latency: learning {k + 1}/{len(known)} {it.name}", file=sys.stderr)
        poses = [(spot[0], spot[1], 2 * np.pi * i / args.views) for i in range(args.views)]
        views += bench.object_views(it.name, it.category, poses, (1,), seed=args.seed * 1000 + k)
    bench.featurise(views, extractor, baselines=False)
    db_views = bench.views_matrix(views)
    recognizer = Recognizer(db_views)
    on_table = {o.spec.name for o in tidy_world.scene.objects}
    junk = [r for r in catalogue.rubbish() if r.name not in on_table][:: (6 if args.quick else 3)]
    parts = []
    for k, it in enumerate(junk):
        print(f"latency: material {k + 1}/{len(junk)} {it.name}", file=sys.stderr)
        for v in bench.material_views(it.name, rng, 3, (0.55, 1.0), args.seed * 1000 + 4000 + k):
            if v is not None:
                parts.append(next(iter(v.values())).labelled(it.material))
    material = MaterialMap.learn(PixelSamples.concat(parts))
    sensor, frame = bench.capture(tidy_world)
    table = detect_table(frame.cloud)
    objects = extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
    table_model = TableModel.learn_from(frame.cloud, table, frame.registration, frame.color, frame.nir,
                                        frame.integration_time, objects)
    layout = layout_of(frame, table, objects, recognizer, extractor)
    info = {"database_views": len(db_views), "database_objects": len(db_views.objects),
            "material_items": len(junk), "layout_objects": len(layout.placements)}
    return Models(extractor, recognizer, material, table_model, layout), info


BLAS = {"one BLAS thread": 1, "default BLAS threads": None}
# (BLAS, plane method, perceive's workers): each BLAS setting with both methods at perceive's
# default workers, and one BLAS thread with RHT again at the other choice (threads or none).
OTHER_WORKERS = 1 if WORKERS > 1 else 2
CONFIGS = [(b, m, WORKERS) for b in BLAS for m in ("rht", "ransac")] + \
    [("one BLAS thread", "rht", OTHER_WORKERS)]


def _label(blas: str, method: str, workers: int) -> str:
    return f"{blas}, {method}" + ("" if workers == WORKERS else f", {workers} worker{'s' * (workers > 1)}")


def measure(args) -> dict:
    rng = np.random.default_rng(args.seed)
    tidy = generate.tidy(args.seed, n_objects=7)
    mess = generate.mess(tidy, args.seed)
    models, info = build_models(args, rng, World(tidy, seed=args.seed))
    world = World(mess, seed=args.seed + 1)
    world.camera.capture()                              # warm the renderer
    runs, counts = {}, []
    for blas, method, workers in CONFIGS:
        limit = BLAS[blas]
        samples = {s: [] for s in STAGES}
        totals, cpu = [], []
        with threadpool_limits(limit) if limit else contextlib.nullcontext():
            for k in range(args.frames + 1):
                world.joints.set_positions({"head_pan_joint": 0.03 * np.sin(k),
                                            "head_tilt_joint": 0.45 + 0.02 * np.cos(k)})
                frame = Frame.of(world.camera.capture())
                w0, c0 = time.perf_counter(), time.process_time()
                scene = perceive(frame, models, Detection(method=method), workers=workers)
                wall, proc = time.perf_counter() - w0, time.process_time() - c0
                if k == 0:
                    continue                        # first call pays imports and caches
                for s in STAGES:
                    samples[s].append(scene.timings.get(s, 0.0))
                totals.append(wall)
                cpu.append(proc)
                counts.append((len(scene.objects), len(scene.debris),
                               sum(1 for s in scene.objects if s.recognition and not s.recognition.known)))
        runs[_label(blas, method, workers)] = {
            "workers": workers, "stages": {s: _stats(v) for s, v in samples.items()},
            "total": _stats(totals), "cpu_ms_median": round(1000 * statistics.median(cpu), 2)}
    big = {}
    for label, limit in BLAS.items():
        with threadpool_limits(limit) if limit else contextlib.nullcontext():
            big[label] = _recognition_at_scale(models.recognizer, rng)
    objects, debris, unknown = (int(np.median([c[i] for c in counts])) for i in range(3))
    return {"frames": args.frames, "objects_on_table": len(mess.objects), "objects_seen": objects,
            "unknown_seen": unknown, "debris_regions": debris, **info, "runs": runs,
            "recognition_2500_views_ms_per_object": big["one BLAS thread"],
            "recognition_2500_views_ms_by_blas": big}


def _recognition_at_scale(recognizer: Recognizer, rng, target: int = 2500) -> float:
    """Median time of one recognition against ``target`` views (the learned ones, repeated)."""
    v = recognizer.views
    reps = int(np.ceil(target / len(v)))
    idx = np.tile(np.arange(len(v)), reps)[:target]
    big = Views(v.names[idx], **{c: v.cue(c)[idx] for c in CUES})
    rec = Recognizer(big, recognizer.matching, recognizer.sigma)
    probe = Features(v.color[0], v.texture[0], v.shape[0])
    times = []
    for _ in range(30):
        t0 = time.perf_counter()
        rec.recognize(probe)
        times.append(time.perf_counter() - t0)
    return round(1000 * statistics.median(times), 3)


def _stats(values) -> dict:
    ms = sorted(1000 * x for x in values)
    if not ms:
        return {"median_ms": 0.0, "p90_ms": 0.0, "n": 0}
    return {"median_ms": round(statistics.median(ms), 2), "p90_ms": round(ms[int(0.9 * (len(ms) - 1))], 2),
            "n": len(ms)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="fewer views and frames")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--frames", type=int, default=None, help="measured frames (default 30, quick 8)")
    ap.add_argument("--views", type=int, default=None, help="learned views per object (default 8, quick 2)")
    args = ap.parse_args(argv)
    args.frames = args.frames or (8 if args.quick else 30)
    args.views = args.views or (2 if args.quick else 8)
    load = os.getloadavg()
    r = measure(args)
    r["load_average"] = [round(x, 2) for x in load]
    r["goal_total_ms"] = GOAL_MS
    r["goal_met"] = {n: run["total"]["median_ms"] <= GOAL_MS for n, run in r["runs"].items()}
    print(f"\n### Perception latency: {r['objects_seen']} objects seen ({r['unknown_seen']} unknown), "
          f"{r['debris_regions']} debris regions, database of {r['database_views']} views\n")
    names = list(r["runs"])
    print("| stage | " + " | ".join(f"{n} (median / p90 ms)" for n in names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for s in STAGES:
        print(f"| {s} | " + " | ".join(f"{r['runs'][n]['stages'][s]['median_ms']:.2f} / "
                                       f"{r['runs'][n]['stages'][s]['p90_ms']:.2f}" for n in names) + " |")
    print("| **total** | " + " | ".join(f"**{r['runs'][n]['total']['median_ms']:.2f}** / "
                                        f"{r['runs'][n]['total']['p90_ms']:.2f}" for n in names) + " |")
    print("| CPU per frame | " + " | ".join(f"{r['runs'][n]['cpu_ms_median']:.2f}" for n in names) + " |")
    print("\nOne recognition against 2500 views: " + ", ".join(
        f"{ms:.3f} ms ({n})" for n, ms in r["recognition_2500_views_ms_by_blas"].items())
        + f"; load average {load[0]:.2f}")
    print(f"Goal <= {GOAL_MS:.0f} ms total (median): " + ", ".join(
        f"{n} {'met' if ok else 'not met'}" for n, ok in r["goal_met"].items()))
    if args.json:
        write_json(args.json, r)
    return 0


if __name__ == "__main__":
    sys.exit(main())
