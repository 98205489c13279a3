"""Perception: the paper's recognition experiments, replicated on the simulator.

Four experiments, each printed as markdown tables and written to ``--json``
(plots with ``--plots DIR``):

1. **objects** (the paper's Table 1, Figs. 11-13): the 50 known objects of
   the catalogue's five categories are learned at location 1 from views
   taken while the object turns in front of the robot's head, and tested at
   all five locations (10 views each, random pose near the learning spot).
   Rates for each cue, colour+texture, all three with fixed and with
   adaptive weights, the Reconstructed variants side by side, and the two
   keypoint baselines (OpenCV SIFT; opponent-colour SIFT for Colour-SIFT);
   by category and by location; the mean adaptive weights by category and
   location. Recognition here is closed-set, as in the paper.
   **open set**: the 60 rubbish items, never learned, shown the same way:
   how many are called unknown, against how many known views are accepted,
   over a sweep of the unknown threshold.
2. **material**: the 60 rubbish items (6 materials) seen from 60-80 cm,
   five-fold cross-validation *by item* (an item is never in its own
   training set): confusion matrix, 6-class average, burnable/unburnable,
   for each pixel feature set with the notes' smoothing (mean), the product
   of posteriors and, for the default features, the object stage
   (``perception.material_object``); all of a feature set's rows come from
   the same map of each fold. One more row adds the heft (``perception.heft``,
   learned from the calibration samples' masses): the default map's
   posteriors fused with a weighing of the item (its simulated mass plus
   Gaussian noise of ``--weighing-sigma``) over the volume of the box
   perception measured in that view: what ``discard`` does with the object
   in the hand.
3. **debris**: tables of four kinds, the GMM learned on the tidy table,
   then a clean scene and messy scenes with spills of the 15 debris kinds;
   PASCAL VOC rule in the colour image (IoU > 0.5, duplicates are false
   positives).
4. **plane**: the table plane by RHT and by RANSAC on the same frames
   (tilt and height error against the simulator's table, time), and object
   extraction against the simulator's labels (found, split, merged,
   spurious).

Then the paper's figures and claims beside ours, and the issue's goals with
whether each is met (``paper_comparison`` and ``goals`` in the JSON).

    .venv/bin/python benchmarks/recognition.py [--seed N] [--quick] [--json FILE]
                                               [--plots DIR] [--only objects,material,...]
                                               [--views-cache FILE] [--weighing-sigma KG]
                                               [--report JSON]

``--seed`` chooses the test poses, camera placements and scenes; ``--quick``
uses fewer objects and views (~8 minutes instead of ~25 on the loaded
two-core machine). Rendering, featurising the views twice (two colour
constancy settings) and the material cross-validation take most of the
time; every recognition variant is computed on the same rendered views.
``--report JSON`` prints an earlier run's figures again, with the paper
comparison and goals, without running anything.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import os
import pickle
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hardware.sim import catalogue, generate
from hardware.sim.calibration import learn_heft_model
from hardware.sim.calibration import samples as calibration_samples
from hardware.sim.mass import mass
from hardware.sim.poses import look_at
from hardware.sim.scene import Scene
from hardware.sim.world import World

from perception.debris import TableModel, TableModelParams
from perception.features import CUES, FeatureConfig, FeatureExtractor, Features, grey_world
from perception.frame import Frame
from perception.keypoints import KeypointMatcher
from perception.material import BURNABLE, CLASSES, MaterialFeatures, MaterialMap, PixelSamples, pixel_features
from perception.objects import Extraction, extract_objects
from perception.recognition import Matching, Recognizer, Views
from perception.table import detect_table
from perception.texture import Codebook

from figures import write_json

LOCATIONS = (1, 2, 3, 4, 5)
STAGE_TABLE = "grey_table"          # where single objects are shown
CROP_PAD = 28                       # colour pixels kept around an object (SIFT's reach)


# ----------------------------------------------------------------------------- staging

def stage(items, table_kind: str = STAGE_TABLE, location: int = 1, seed: int = 0):
    """A world with one table, the robot in front of it and ``items`` = [(item, (x, y), yaw)]."""
    spec = catalogue.item(table_kind, catalogue.TableKind)
    scene = Scene(name="bench", location=location, seed=seed)
    scene.add_table(table_kind, (2.0, 0.0, 0.0))
    scene.base = (2.0 - spec.size[0] / 2 - 0.5, 0.0, 0.0)
    scene.joints = {"head_tilt_joint": 0.45}
    names = [scene.place(item, at, yaw) for item, at, yaw in items]
    return World(scene, seed=seed), names, spec


def learn_spot(spec) -> tuple[float, float]:
    """Where objects stand to be learned: 30 cm in from the table's near edge."""
    return (-spec.size[0] / 2 + 0.30, 0.0)


def capture(world, pose=None):
    sensor = world.camera.capture(pose)
    return sensor, Frame.of(sensor)


def target_object(frame: Frame, truth_mask: np.ndarray | None, extraction: Extraction | None = None,
                  method: str = "rht"):
    """The object of a single-object view, as the robot picks it (the largest), and its IoU with truth."""
    table = detect_table(frame.cloud, method)
    if table is None:
        return None, None, 0.0
    objects = [o for o in extract_objects(frame.cloud, table, frame.registration, extraction, frame.nir)
               if o.color_mask is not None and o.color_mask.any()]
    if not objects:
        return table, None, 0.0
    obj = max(objects, key=lambda o: len(o.points))
    iou = 0.0
    if truth_mask is not None:
        inter = np.sum(obj.tof_mask & truth_mask)
        iou = float(inter / max(1, np.sum(obj.tof_mask | truth_mask)))
    return table, obj, iou


@dataclass
class View:
    """What the recognition experiments keep of one rendered view of an object."""

    item: str
    group: str                  # category (known) or material (rubbish)
    location: int
    iou: float                  # extraction against the simulator's label
    rgb: np.ndarray | None = None      # colour crop around the object
    mask: np.ndarray | None = None     # its mask in the crop
    points: np.ndarray | None = None   # the object's 3D points
    gains: np.ndarray | None = None    # grey-world gains of the whole frame
    features: Features | None = None
    sift: np.ndarray | None = None
    opponent: np.ndarray | None = None

    @property
    def found(self) -> bool:
        return self.rgb is not None


def keep_view(item, group, location, frame, obj, iou) -> View:
    if obj is None:
        return View(item, group, location, iou)
    ys, xs = np.nonzero(obj.color_mask)
    h, w = obj.color_mask.shape
    y0, y1 = max(0, ys.min() - CROP_PAD), min(h, ys.max() + CROP_PAD + 1)
    x0, x1 = max(0, xs.min() - CROP_PAD), min(w, xs.max() + CROP_PAD + 1)
    return View(item, group, location, iou, frame.color[y0:y1, x0:x1].copy(),
                obj.color_mask[y0:y1, x0:x1].copy(), obj.points.astype(np.float32),
                grey_world(frame.color))


def truth_tof_mask(world, sensor, name) -> np.ndarray:
    labels = world.ground_truth().labels(sensor)
    return labels.mask(name, "tof")


def object_views(item: str, group: str, poses: list[tuple[float, float, float]], locations,
                 seed: int, extraction=None) -> list[View]:
    """Views of ``item`` alone on the stage table at each (x, y, yaw) and location."""
    world, (name,), spec = stage([(item, poses[0][:2], poses[0][2])], seed=seed)
    out = []
    for location in locations:
        world.set_location(location)
        for x, y, yaw in poses:
            world.move_object(name, (x, y), yaw)
            sensor, frame = capture(world)
            _, obj, iou = target_object(frame, truth_tof_mask(world, sensor, name), extraction)
            out.append(keep_view(item, group, location, frame, obj, iou))
    return out


# ----------------------------------------------------------------------------- features

def codebook_images(seed: int, count: int) -> list[np.ndarray]:
    """Grey images of tables with rubbish only: none of the 50 objects to recognise."""
    rng = np.random.default_rng([seed, 7])
    junk = [r.name for r in catalogue.rubbish()]
    kinds = [t.name for t in catalogue.tables()]
    out = []
    for k in range(count):
        kind = kinds[k % len(kinds)]
        spec = catalogue.item(kind, catalogue.TableKind)
        picks = rng.choice(len(junk), 6, replace=False)
        items = [(junk[int(i)], (float(rng.uniform(-0.3, 0.2) * spec.size[0] / 1.2),
                                 float(rng.uniform(-0.25, 0.25))), float(rng.uniform(-np.pi, np.pi)))
                 for i in picks]
        try:
            world, _, _ = stage(items, kind, seed=seed + k)
        except Exception:
            world, _, _ = stage(items[:3], kind, seed=seed + k)
        gray = capture(world)[1].color.mean(axis=2).astype(np.uint8)
        out.append(gray)
    return out


def learn_codebook(config: FeatureConfig, seed: int, images: int, size: int) -> Codebook:
    descriptors = [config.sift.compute(g, np.ones(g.shape, bool)) for g in codebook_images(seed, images)]
    return Codebook.learn(np.concatenate(descriptors), size=size, seed=seed, max_samples=60_000)


def featurise(views: list[View], extractor: FeatureExtractor, baselines: bool) -> None:
    sift = KeypointMatcher("sift") if baselines else None
    opponent = KeypointMatcher("opponent") if baselines else None
    for v in views:
        if not v.found:
            continue
        v.features = extractor.compute(v.rgb, v.mask, v.points, gains=v.gains)
        if baselines:
            v.sift = sift.describe(v.rgb, v.mask)
            v.opponent = opponent.describe(v.rgb, v.mask)


def views_matrix(views: list[View]) -> Views:
    found = [v for v in views if v.found]
    return Views(np.array([v.item for v in found], dtype=object),
                 **{c: np.stack([v.features.cue(c) for v in found]) for c in CUES})


# ----------------------------------------------------------------------------- experiment 1

MODES = {
    "colour": Matching(cues=("color",), weighting="fixed"),
    "texture": Matching(cues=("texture",), weighting="fixed"),
    "shape": Matching(cues=("shape",), weighting="fixed"),
    "colour+texture": Matching(cues=("color", "texture"), weighting="fixed"),
    "all, fixed weights": Matching(weighting="fixed"),
    "all, adaptive weights": Matching(),     # global: w ~ sigma / d1, the notes' form
}
VARIANTS = {       # Reconstructed readings, side by side with the default
    "adaptive, local separation": Matching(adaptive="local"),
    "adaptive, exponential likelihood": Matching(likelihood="exponential"),
    "adaptive, weights capped at 0.6": Matching(max_weight=0.6),
    "fixed, exponential likelihood": Matching(weighting="fixed", likelihood="exponential"),
}


def rate(hits: list[bool]) -> float:
    return float(np.mean(hits)) if hits else float("nan")


FEATURE_CONFIGS = {
    "grey-world white balance (default)": FeatureConfig(),
    "no colour constancy (paper)": FeatureConfig(color_constancy="none"),
}


def collect_objects(args, rng) -> dict:
    """Render the objects experiment's views (or load them from ``--views-cache``)."""
    if args.views_cache and args.views_cache.exists():
        with open(args.views_cache, "rb") as f:
            cached = pickle.load(f)
        if cached.get("key") == _cache_key(args):
            print(f"objects: views from {args.views_cache}", file=sys.stderr)
            return cached
    known = catalogue.known_objects()
    if args.quick:
        per = {}
        for it in known:
            per.setdefault(it.category, []).append(it)
        known = [it for cat in catalogue.CATEGORIES for it in per[cat][:3]]
    n_learn, n_test = (12, 3) if args.quick else (24, 10)
    t0 = time.perf_counter()
    spot = learn_spot(catalogue.item(STAGE_TABLE, catalogue.TableKind))
    learn, test = [], []
    for k, it in enumerate(known):
        print(f"objects: {k + 1}/{len(known)} {it.name}", file=sys.stderr)
        poses = [(spot[0], spot[1], 2 * np.pi * i / n_learn + float(rng.uniform(-0.05, 0.05)))
                 for i in range(n_learn)]
        learn += object_views(it.name, it.category, poses, (1,), seed=args.seed * 1000 + k)
        tposes = [(spot[0] + float(rng.uniform(-0.08, 0.08)), spot[1] + float(rng.uniform(-0.1, 0.1)),
                   float(rng.uniform(-np.pi, np.pi))) for _ in range(n_test)]
        test += object_views(it.name, it.category, tposes, LOCATIONS, seed=args.seed * 1000 + 500 + k)
    rubbish = catalogue.rubbish()
    if args.quick:
        rubbish = rubbish[::5]
    unknown = []
    for k, it in enumerate(rubbish):
        pose = [(spot[0] + float(rng.uniform(-0.08, 0.08)), spot[1] + float(rng.uniform(-0.1, 0.1)),
                 float(rng.uniform(-np.pi, np.pi)))]
        unknown += object_views(it.name, it.material, pose, LOCATIONS, seed=args.seed * 1000 + 900 + k)
    codebook_images = codebook_images_for(args)
    data = {"key": _cache_key(args), "objects": len(known), "learn": learn, "test": test,
            "unknown": unknown, "codebook_images": codebook_images,
            "render_s": round(time.perf_counter() - t0, 1)}
    if args.views_cache:
        with open(args.views_cache, "wb") as f:
            pickle.dump(data, f)
    return data


def _cache_key(args) -> tuple:
    return (args.seed, args.quick, args.codebook_images)


def codebook_images_for(args) -> list[np.ndarray]:
    print(f"objects: {args.codebook_images} object-free images for the codebook", file=sys.stderr)
    return codebook_images(args.seed, args.codebook_images)


def run_objects(args, rng) -> dict:
    data = collect_objects(args, rng)
    learn, test, unknown = data["learn"], data["test"], data["unknown"]
    found = [v for v in test if v.found]
    results: dict = {"objects": data["objects"], "learn_views": len(learn), "test_views": len(test),
                     "learn_extracted": rate([v.found for v in learn]),
                     "test_extracted": rate([v.found for v in test]),
                     "test_extraction_iou": float(np.mean([v.iou for v in found])) if found else 0.0,
                     "render_and_extract_s": data["render_s"], "modes": {}, "variants": {},
                     "feature_configs": {}}
    for ci, (cname, config) in enumerate(FEATURE_CONFIGS.items()):
        grays = [config.sift.compute(g, np.ones(g.shape, bool)) for g in data["codebook_images"]]
        codebook = Codebook.learn(np.concatenate(grays), size=500, seed=args.seed, max_samples=60_000)
        featurise(learn + test + unknown, FeatureExtractor(config, codebook), baselines=(ci == 0))
        db = views_matrix(learn)
        sigma = {c: db.sigma(c) for c in CUES}
        rows, weights_log = {}, []
        tables = (("modes", MODES), ("variants", VARIANTS)) if ci == 0 else (("modes", MODES),)
        for table, modes in tables:
            for name, matching in modes.items():
                rec = Recognizer(db, _closed(matching), sigma)
                hits = []
                for v in test:
                    r = rec.recognize(v.features) if v.found else None
                    hits.append(bool(r is not None and r.best == v.item))
                    if name == "all, adaptive weights" and r is not None:
                        weights_log.append((v.group, v.location, r.weights))
                rows.setdefault(table, {})[name] = _breakdown(test, hits)
        results["feature_configs"][cname] = {"sigma": sigma, "modes": rows["modes"],
                                             "weights": _mean_weights(weights_log),
                                             "open_set": _open_set(db, sigma, test, unknown)}
        if ci == 0:
            results["modes"], results["variants"] = rows["modes"], rows["variants"]
            results["sigma"], results["weights"] = sigma, _mean_weights(weights_log)
            results["open_set"] = results["feature_configs"][cname]["open_set"]
            for name, method in (("SIFT keypoints", "sift"), ("opponent-colour SIFT keypoints", "opponent")):
                matcher = KeypointMatcher(method)
                for v in learn:
                    if v.found:
                        matcher.add(v.item, v.rgb, v.mask)
                hits = [bool(v.found and matcher.match(v.rgb, v.mask).name == v.item) for v in test]
                results["modes"][name] = _breakdown(test, hits)
    return results


def _closed(m: Matching) -> Matching:
    return Matching(**{**vars(m), "unknown_threshold": 0.0})


def _breakdown(views: list[View], hits: list[bool]) -> dict:
    out = {"overall": rate(hits)}
    out["by_category"] = {c: rate([h for v, h in zip(views, hits) if v.group == c]) for c in catalogue.CATEGORIES}
    out["by_location"] = {str(loc): rate([h for v, h in zip(views, hits) if v.location == loc]) for loc in LOCATIONS}
    return out


def _mean_weights(log) -> dict:
    out = {}
    for cat in catalogue.CATEGORIES:
        for loc in LOCATIONS:
            ws = [w for c, l, w in log if c == cat and l == loc]
            if ws:
                out[f"{cat}/{loc}"] = {c: float(np.mean([w[c] for w in ws])) for c in CUES}
    return out


def _open_set(db, sigma, known_views, unknown_views) -> dict:
    """Known views accepted with the right name vs rubbish called unknown, over thresholds."""
    out = {}
    thresholds = [0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5]
    for label, unknown_weighting in (("adaptive verdict", "same"), ("fixed-weight verdict", "fixed")):
        rec = Recognizer(db, Matching(unknown_threshold=0.0, unknown_weighting=unknown_weighting), sigma)
        k_scores, k_right, u_scores = [], [], []
        for v in known_views:
            if v.found:
                r = rec.recognize(v.features)
                k_scores.append(r.verdict)
                k_right.append(r.best == v.item)
            else:
                k_scores.append(-1.0)
                k_right.append(False)
        for v in unknown_views:
            if v.found:
                r = rec.recognize(v.features)
                u_scores.append(r.verdict)
        rows = []
        for t in thresholds:
            accepted = [s >= t and ok for s, ok in zip(k_scores, k_right)]
            rejected = [s < t for s in u_scores]
            rows.append({"threshold": t, "known_accepted_correct": rate(accepted),
                         "rubbish_rejected": rate(rejected)})
        out[label] = rows
    return out


# ----------------------------------------------------------------------------- experiment 2

MATERIAL_FEATURES = {
    "reflectance, distance, angle, NIR contrast (default)": MaterialFeatures(),
    "reflectance, distance, angle (notes)": MaterialFeatures(contrast=False),
}
MATERIAL_SMOOTHING = ("mean", "product")
SIZE = "size"                       # a material view's perceived box (m), beside its pixel features
HEFT_ROW = "mean"                   # the smoothing of the default features that is fused with the heft
OBJECT_STAGE_FEATURES = "reflectance, distance, angle, NIR contrast (default)"   # the stage needs contrast


def material_views(item, rng, n, d_range, seed, extraction=None) -> list:
    """Per view of ``item`` from ``d_range`` metres: {feature set: PixelSamples}, or None."""
    spec = catalogue.item(STAGE_TABLE, catalogue.TableKind)
    spot = (-spec.size[0] / 2 + 0.35, 0.0)
    world, (name,), _ = stage([(item, spot, float(rng.uniform(-np.pi, np.pi)))], seed=seed)
    centre = world.object_pose(name)[:3, 3] + [0, 0, 0.02]
    out = []
    for _ in range(n):
        d = float(rng.uniform(*d_range))
        elevation = float(rng.uniform(np.radians(35), np.radians(60)))
        azimuth = float(np.pi + rng.uniform(-0.8, 0.8))     # from the robot's side of the table
        eye = centre + d * np.array([np.cos(elevation) * np.cos(azimuth),
                                     np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
        sensor, frame = capture(world, look_at(eye, centre))
        _, obj, _ = target_object(frame, None, extraction)
        if obj is None:
            out.append(None)
            continue
        view = {k: pixel_features(frame.cloud, frame.nir, frame.integration_time, obj.tof_mask, f)
                for k, f in MATERIAL_FEATURES.items()}
        view[SIZE] = tuple(float(v) for v in obj.size)
        out.append(view)
    return out


def run_material(args, rng) -> dict:
    items = catalogue.rubbish()
    if args.quick:
        by = {}
        for it in items:
            by.setdefault(it.material, []).append(it)
        items = [it for m in CLASSES for it in by[m][:5]]
    n_train, n_test = (4, 2) if args.quick else (8, 5)
    cache = args.views_cache.with_name(args.views_cache.stem + "_material.pkl") if args.views_cache else None
    data = None
    if cache and cache.exists():
        with open(cache, "rb") as f:
            stored = pickle.load(f)
        if stored.get("key") == (_cache_key(args), tuple(MATERIAL_FEATURES), SIZE):
            data = stored["data"]
    if data is None:
        data = {}
        for k, it in enumerate(items):
            print(f"material: {k + 1}/{len(items)} {it.name}", file=sys.stderr)
            data[it.name] = (it.material,
                             material_views(it.name, rng, n_train, (0.55, 0.85), args.seed * 1000 + 2000 + k),
                             material_views(it.name, rng, n_test, (0.60, 0.80), args.seed * 1000 + 3000 + k))
        if cache:
            with open(cache, "wb") as f:
                pickle.dump({"key": (_cache_key(args), tuple(MATERIAL_FEATURES), SIZE), "data": data}, f)
    folds = 5
    order = {m: [n for n, (mm, _, _) in data.items() if mm == m] for m in CLASSES}
    fold_of = {n: i % folds for m in CLASSES for i, n in enumerate(order[m])}
    out = {"items": len(items), "train_views": n_train, "test_views": n_test, "folds": folds,
           "classes": list(CLASSES), "weighing_sigma": args.weighing_sigma, "feature_sets": {}}
    weighing = _Weighing(learn_heft_model(calibration_samples()), {it.name: mass(it) for it in items},
                         args.weighing_sigma, np.random.default_rng([args.seed, 3]))
    for key, features in MATERIAL_FEATURES.items():
        default = key == OBJECT_STAGE_FEATURES
        smoothings = MATERIAL_SMOOTHING + (("object",) if default else ())
        rows = _cross_validate(data, fold_of, folds, key, features, smoothings, weighing if default else None)
        for smoothing, row in rows.items():
            label = {"object": "object stage", "heft": f"{HEFT_ROW} of posteriors, with the heft"}.get(
                smoothing, f"{smoothing} of posteriors")
            out["feature_sets"][f"{key}, {label}"] = row
    return out


@dataclass
class _Weighing:
    """A simulated weighing of each test item, and the heft model its evidence goes through."""

    model: object               # perception.heft.HeftModel
    masses: dict[str, float]    # item -> kg
    sigma: float
    rng: np.random.Generator

    def fuse(self, item: str, result, size):
        measured = max(0.0, self.masses[item] + float(self.rng.normal(0.0, self.sigma)))
        posteriors = self.model.fuse(result.posteriors, measured, float(np.prod(size)), self.sigma)
        material = max(posteriors, key=posteriors.get)
        return dataclasses.replace(result, material=material, burnable=material in BURNABLE,
                                   confidence=posteriors[material], posteriors=posteriors)


def _cross_validate(data, fold_of, folds, key, features, smoothings, weighing=None) -> dict[str, dict]:
    """Each smoothing's figures, every one from the same map of each fold (learned once per fold);
    with ``weighing``, also the ``HEFT_ROW`` smoothing's results fused with the heft ("heft")."""
    tallies = {s: _MaterialTally() for s in smoothings + (("heft",) if weighing else ())}
    for f in range(folds):
        train = [v[key].labelled(mat) for name, (mat, views, _) in data.items() if fold_of[name] != f
                 for v in views if v is not None]
        mm = MaterialMap.learn(PixelSamples.concat(train), features=features)
        if "object" in smoothings:
            mm = mm.with_object_stage(train)
        for name, (mat, _, test) in data.items():
            if fold_of[name] != f:
                continue
            for v in test:
                for smoothing in smoothings:
                    tallies[smoothing].add(mat, None if v is None else mm.classify(v[key], smoothing=smoothing))
                if weighing:
                    result = None if v is None else mm.classify(v[key], smoothing=HEFT_ROW)
                    tallies["heft"].add(mat, result if result is None or result.status != "ok"
                                        else weighing.fuse(name, result, v[SIZE]))
    return {s: t.figures() for s, t in tallies.items()}


class _MaterialTally:
    """The confusion matrix and rates of one material variant over the test views."""

    def __init__(self):
        self.confusion = np.zeros((len(CLASSES), len(CLASSES)), int)
        self.burn_hits, self.confidences, self.not_learned, self.missing = [], [], 0, 0

    def add(self, truth: str, result) -> None:
        if result is None:
            self.missing += 1
        elif result.status != "ok":
            self.not_learned += 1
        else:
            self.confusion[CLASSES.index(truth), CLASSES.index(result.material)] += 1
            self.burn_hits.append(result.burnable == (truth in BURNABLE))
            self.confidences.append(result.confidence)

    def figures(self) -> dict:
        recall = self.confusion.diagonal() / np.maximum(self.confusion.sum(axis=1), 1)
        return {"confusion": self.confusion.tolist(), "per_class": {c: float(r) for c, r in zip(CLASSES, recall)},
                "six_class_average": float(recall.mean()), "burnable_rate": rate(self.burn_hits),
                "not_learned_here": self.not_learned, "not_extracted": self.missing,
                "mean_confidence": float(np.mean(self.confidences)) if self.confidences else 0.0}


# ----------------------------------------------------------------------------- experiment 3

def _extra_spills(scene, rng, count):
    """Spill more debris kinds where nothing stands (the paper had ~10 per scene)."""
    table = scene.tables[0]
    half = np.asarray(table.spec.size) / 2 - 0.07
    taken = [(o.pose[0], o.pose[1], float(np.hypot(*o.spec.size[:2]) / 2)) for o in scene.objects]
    taken += [(s.center[0], s.center[1], s.radius) for s in scene.debris]
    kinds = [d.name for d in catalogue.debris_kinds()]
    used = {s.kind for s in scene.debris}
    free = [k for k in kinds if k not in used]
    rng.shuffle(free)
    for kind in free[:count]:
        r = float(rng.uniform(0.025, 0.045))
        for _ in range(200):
            x, y = rng.uniform(-half[0] + r, half[0] - r), rng.uniform(-half[1] + r, half[1] - r)
            if x > 0.25 * half[0] * 2:       # keep to the near 3/4 where the camera sees well
                continue
            if all(np.hypot(x - a, y - b) > r + rb + 0.02 for a, b, rb in taken):
                scene.spill(kind, (float(x), float(y)), radius=r, seed=int(rng.integers(1 << 16)))
                taken.append((x, y, r))
                break


def _iou(a, b) -> float:
    ix = max(0, min(a[2], b[2]) - max(a[0], b[0]) + 1)
    iy = max(0, min(a[3], b[3]) - max(a[1], b[1]) + 1)
    inter = ix * iy
    area = lambda r: (r[2] - r[0] + 1) * (r[3] - r[1] + 1)
    return inter / float(area(a) + area(b) - inter)


def voc(predicted: list[tuple], truth: list[tuple], threshold: float = 0.5):
    """(true positives, false positives, matched truth flags); predictions best first."""
    matched = [False] * len(truth)
    tp = fp = 0
    for p in predicted:
        best, best_iou = -1, threshold
        for i, t in enumerate(truth):
            iou = _iou(p, t)
            if iou > best_iou and not matched[i]:
                best, best_iou = i, iou
        if best >= 0:
            matched[best] = True
            tp += 1
        else:
            fp += 1
    return tp, fp, matched


DEBRIS_VARIANTS = {
    "colour grid, chroma + NIR (default)": TableModelParams(),
    "before: median-cell join 1 cm, rim 2 cm, no growth, no rise test": TableModelParams(
        join_by="pixels", join=0.01, edge_margin=0.02, grow_near_objects=False, max_rise=float("inf")),
    "join by the median cell": TableModelParams(join_by="pixels", join=0.01),
    "join within 1 cm": TableModelParams(join=0.01),
    "join within 2 cm": TableModelParams(join=0.02),
    "join within 5 mm": TableModelParams(join=0.005),
    "rim 2 cm": TableModelParams(edge_margin=0.02),
    "no growth into the object margin": TableModelParams(grow_near_objects=False),
    "no rise test": TableModelParams(max_rise=float("inf")),
    "rise test at 3 mm": TableModelParams(max_rise=0.003),
    "weak pixels (margin < 7) within 1 cm grow a region": TableModelParams(grow=0.01, grow_margin=7.0),
    "regions from 1 cm^2 and 4 pixels": TableModelParams(min_area=1e-4, min_pixels=4),
    "colour grid, hue, saturation + NIR (notes)": TableModelParams(hue="linear"),
    "colour grid, colour only": TableModelParams(use_nir=False),
    "colour grid, NIR only": TableModelParams(use_color=False),
    "TOF grid, chroma + NIR": TableModelParams(resolution="tof"),
    "full-resolution colour grid": TableModelParams(scale=1),
    "threshold 1 log unit lower": TableModelParams(threshold_margin=1.0),
}


def run_debris(args, rng) -> dict:
    kinds = ["white_table", "oak_table", "walnut_table", "grey_table"]
    messy_per_table = 1 if args.quick else 2
    scenes, frames_for_plane = [], []
    for ti, kind in enumerate(kinds):
        seed = args.seed * 100 + ti
        print(f"debris: {kind}", file=sys.stderr)
        tidy = generate.tidy(seed, table=kind)
        world = World(tidy, seed=seed)
        sensor, learn_frame = capture(world)
        frames_for_plane.append((learn_frame, world, sensor))
        _, clean_frame = capture(World(tidy, seed=seed + 50))
        messy = []
        for m in range(messy_per_table):
            mess = generate.mess(tidy, seed * 10 + m)
            _extra_spills(mess, rng, 6)
            world = World(mess, seed=seed + 100 + m)
            sensor, frame = capture(world)
            frames_for_plane.append((frame, world, sensor))
            kind_of = {s.name: s.kind for s in mess.debris}
            visible = _visibility(mess, world, sensor, seed + 100 + m)
            truth = [(kind_of[n], b, visible.get(n, 0.0))
                     for n, b in world.ground_truth().debris_boxes(sensor, "color")]
            messy.append((frame, truth))
        scenes.append((kind, learn_frame, clean_frame, messy))
    variants = {}
    for name, params in DEBRIS_VARIANTS.items():
        variants[name] = _score_debris(scenes, params)
    default = next(iter(variants))
    return {"tables": kinds, "scenes": len(kinds) * (1 + messy_per_table), **variants[default],
            "variants": {k: {f: v[f] for f in ("detection_rate", "precision", "false_positives",
                                                 "clean_scene_false_positives", "detection_rate_all")}
                         for k, v in variants.items()},
            "_frames": frames_for_plane}


def _visibility(scene, world, sensor, seed) -> dict[str, float]:
    """Share of each spill's colour pixels that the objects leave visible (an object-free render)."""
    bare = copy.deepcopy(scene)
    bare.objects = []
    empty = World(bare, seed=seed)
    empty_sensor = empty.camera.capture()
    labels_all = world.ground_truth().labels(sensor).color
    labels_bare = empty.ground_truth().labels(empty_sensor).color
    out = {}
    for d in world.ground_truth().debris:
        e = next(x for x in empty.ground_truth().debris if x.name == d.name)
        total = int(np.sum(labels_bare == e.instance))
        out[d.name] = float(np.sum(labels_all == d.instance) / total) if total else 0.0
    return out


def _score_debris(scenes, params: TableModelParams, min_visible: float = 0.5) -> dict:
    """VOC scores on the spills at least ``min_visible`` visible; hidden ones neither count nor punish."""
    totals = {"truth": 0, "tp": 0, "fp": 0, "clean_fp": 0, "truth_all": 0, "tp_all": 0}
    per_table, per_kind = {}, {}
    for kind, learn_frame, clean_frame, messy in scenes:
        model = _learn_table(learn_frame, params)
        row = {"truth": 0, "tp": 0, "fp": 0, "clean_fp": len(_detect(model, clean_frame)),
               "truth_all": 0, "tp_all": 0}
        for frame, truth in messy:
            regions = sorted(_detect(model, frame), key=lambda r: r.score)
            boxes = [(r.color_box[0], r.color_box[1], r.color_box[2] - 1, r.color_box[3] - 1)
                     for r in regions]
            tp_all, _, _ = voc(boxes, [b for _, b, _ in truth])
            row["truth_all"] += len(truth)
            row["tp_all"] += tp_all
            shown = [(k, b) for k, b, vis in truth if vis >= min_visible]
            hidden = [b for _, b, vis in truth if vis < min_visible]
            # A detection of a mostly hidden spill is no false positive: drop those first.
            boxes = [p for p in boxes if not any(_iou(p, h) > 0.5 for h in hidden)]
            tp, fp, matched = voc(boxes, [b for _, b in shown])
            row["truth"] += len(shown)
            row["tp"] += tp
            row["fp"] += fp
            for (k, _), hit in zip(shown, matched):
                per_kind.setdefault(k, []).append(hit)
        per_table[kind] = {**row, "detection_rate": row["tp"] / max(1, row["truth"])}
        for k in totals:
            totals[k] += row[k]
    return {"per_table": per_table, "per_kind": {k: rate(v) for k, v in sorted(per_kind.items())},
            "truth_boxes": totals["truth"], "detection_rate": totals["tp"] / max(1, totals["truth"]),
            "truth_boxes_all": totals["truth_all"],
            "detection_rate_all": totals["tp_all"] / max(1, totals["truth_all"]),
            "precision": totals["tp"] / max(1, totals["tp"] + totals["fp"]),
            "false_positives": totals["fp"], "clean_scene_false_positives": totals["clean_fp"]}


def _learn_table(frame: Frame, params: TableModelParams) -> TableModel:
    table = detect_table(frame.cloud)
    objects = extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
    return TableModel.learn_from(frame.cloud, table, frame.registration, frame.color, frame.nir,
                                 frame.integration_time, objects, params)


def _detect(model: TableModel, frame: Frame):
    table = detect_table(frame.cloud)
    objects = extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
    return model.detect(frame.cloud, table, frame.registration, frame.color, frame.nir,
                        frame.integration_time, objects)


# ----------------------------------------------------------------------------- experiment 4

def run_plane(frames, args) -> dict:
    """RHT against RANSAC on the same frames, and object extraction against the labels."""
    out = {}
    for method in ("rht", "ransac"):
        tilt, height, times, failures = [], [], [], 0
        for frame, world, sensor in frames:
            spec = world.scene.tables[0].spec
            t0 = time.perf_counter()
            table = detect_table(frame.cloud, method)
            times.append(time.perf_counter() - t0)
            if table is None:
                failures += 1
                continue
            tilt.append(np.degrees(table.plane.tilt((0, 0, 1))))
            # The plane's height under the true table centre (its offset alone mixes in tilt).
            cx, cy, _ = world.scene.tables[0].pose
            n = table.plane.normal
            z = (table.plane.offset - n[0] * cx - n[1] * cy) / n[2]
            height.append(abs(z - spec.height) * 1000)
        out[method] = {"frames": len(frames), "failures": failures,
                       "tilt_deg_median": float(np.median(tilt)), "tilt_deg_max": float(np.max(tilt)),
                       "height_mm_median": float(np.median(height)), "height_mm_max": float(np.max(height)),
                       "time_ms_median": float(np.median(times) * 1000)}
    out["extraction"] = _extraction_quality(frames)
    return out


def _extraction_quality(frames, min_pixels: int = 20) -> dict:
    found = split = merged = spurious = truth_n = clusters = 0
    for frame, world, sensor in frames:
        table = detect_table(frame.cloud)
        objects = extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
        labels = world.ground_truth().labels(sensor)
        ids = {i for i, e in labels.entities.items() if e.kind == "object"}
        truth = {i: labels.tof == i for i in ids if np.sum(labels.tof == i) >= min_pixels}
        truth_n += len(truth)
        clusters += len(objects)
        for i, m in truth.items():
            shares = [np.sum(o.tof_mask & m) / m.sum() for o in objects]
            if any(np.sum(o.tof_mask & m) / np.sum(o.tof_mask | m) >= 0.5 for o in objects):
                found += 1
            if sum(s > 0.1 for s in shares) > 1:
                split += 1
        for o in objects:
            owners = [np.sum(o.tof_mask & m) / o.tof_mask.sum() for m in truth.values()]
            if sum(s > 0.1 for s in owners) > 1:
                merged += 1
            if not owners or max(owners) < 0.5:
                spurious += 1
    return {"truth_objects": truth_n, "clusters": clusters, "found_iou_0.5": found / max(1, truth_n),
            "split": split, "merged": merged, "spurious": spurious}


# ----------------------------------------------------------------------------- reporting

def _pct(x) -> str:
    return "-" if x != x else f"{100 * x:.1f}"


def print_objects(r: dict) -> None:
    print(f"\n### Objects: {r['objects']} objects, {r['learn_views']} learning views (location 1), "
          f"{r['test_views']} test views (locations 1-5)\n")
    print(f"Extraction: {_pct(r['test_extracted'])} % of test views found, mean IoU {r['test_extraction_iou']:.2f}\n")
    cats = list(catalogue.CATEGORIES)
    print("| method | overall | " + " | ".join(cats) + " | " + " | ".join(f"loc {l}" for l in LOCATIONS) + " |")
    print("|---" * (2 + len(cats) + len(LOCATIONS)) + "|")
    for table in ("modes", "variants"):
        for name, b in r[table].items():
            print(f"| {name} | {_pct(b['overall'])} | " + " | ".join(_pct(b['by_category'][c]) for c in cats)
                  + " | " + " | ".join(_pct(b['by_location'][str(l)]) for l in LOCATIONS) + " |")
    if len(r.get("feature_configs", {})) > 1:
        print("\nColour constancy, side by side:\n")
        print("| features | " + " | ".join(k for k in MODES) + " | adaptive at loc 5 |")
        print("|---" * (len(MODES) + 2) + "|")
        for cname, x in r["feature_configs"].items():
            print(f"| {cname} | " + " | ".join(_pct(x['modes'][k]['overall']) for k in MODES)
                  + f" | {_pct(x['modes']['all, adaptive weights']['by_location']['5'])} |")
    print("\nMean adaptive weights (colour / texture / shape):\n")
    print("| category | " + " | ".join(f"loc {l}" for l in LOCATIONS) + " |")
    print("|---" * (1 + len(LOCATIONS)) + "|")
    for c in cats:
        cells = []
        for l in LOCATIONS:
            w = r["weights"].get(f"{c}/{l}")
            cells.append("-" if w is None else " / ".join(f"{w[k]:.2f}" for k in CUES))
        print(f"| {c} | " + " | ".join(cells) + " |")
    print("\nOpen set (rubbish items as unknown inputs):\n")
    print("| verdict | threshold | known accepted and right | rubbish called unknown |")
    print("|---|---|---|---|")
    for label, rows in r["open_set"].items():
        for row in rows:
            print(f"| {label} | {row['threshold']:.2f} | {_pct(row['known_accepted_correct'])} | "
                  f"{_pct(row['rubbish_rejected'])} |")


def print_material(r: dict) -> None:
    print(f"\n### Material: {r['items']} items, {r['folds']}-fold by item, "
          f"{r['test_views']} test views per item at 60-80 cm\n")
    for key, x in r["feature_sets"].items():
        print(f"Features: {key}\n")
        print("| true \\ recognised | " + " | ".join(r["classes"]) + " | recall |")
        print("|---" * (len(r["classes"]) + 2) + "|")
        for c, row in zip(r["classes"], x["confusion"]):
            print(f"| {c} | " + " | ".join(str(v) for v in row) + f" | {_pct(x['per_class'][c])} |")
        print(f"\n6-class average {_pct(x['six_class_average'])} %, burnable/unburnable "
              f"{_pct(x['burnable_rate'])} %, not learned here {x['not_learned_here']}, "
              f"not extracted {x['not_extracted']}, mean confidence {x['mean_confidence']:.2f}\n")


def print_debris(r: dict) -> None:
    print(f"\n### Debris: {len(r['tables'])} tables, {r['scenes']} scenes, {r['truth_boxes']} debris boxes\n")
    print("| table | debris | detected | false positives | false positives (clean scene) | rate |")
    print("|---|---|---|---|---|---|")
    for t, row in r["per_table"].items():
        print(f"| {t} | {row['truth']} | {row['tp']} | {row['fp']} | {row['clean_fp']} | {_pct(row['detection_rate'])} |")
    print(f"\nDetection rate {_pct(r['detection_rate'])} % of the {r['truth_boxes']} spills at least half "
          f"visible ({_pct(r['detection_rate_all'])} % of all {r['truth_boxes_all']} boxes), "
          f"precision {_pct(r['precision'])} %\n")
    print("| table model | detection rate | of all boxes | precision | false positives | on clean scenes |")
    print("|---|---|---|---|---|---|")
    for k, v in r["variants"].items():
        print(f"| {k} | {_pct(v['detection_rate'])} | {_pct(v['detection_rate_all'])} | {_pct(v['precision'])} | "
              f"{v['false_positives']} | {v['clean_scene_false_positives']} |")
    print()
    print("| debris kind | detected |")
    print("|---|---|")
    for k, v in r["per_kind"].items():
        print(f"| {k} | {_pct(v)} |")


def print_plane(r: dict) -> None:
    print("\n### Plane: RHT and RANSAC on the same frames\n")
    print("| method | frames | failures | tilt median (deg) | tilt max | height error at the table centre, median (mm) | max | time median (ms) |")
    print("|---|---|---|---|---|---|---|---|")
    for m in ("rht", "ransac"):
        x = r[m]
        print(f"| {m} | {x['frames']} | {x['failures']} | {x['tilt_deg_median']:.2f} | {x['tilt_deg_max']:.2f} | "
              f"{x['height_mm_median']:.1f} | {x['height_mm_max']:.1f} | {x['time_ms_median']:.1f} |")
    e = r["extraction"]
    print(f"\nExtraction: {e['truth_objects']} objects in view, {_pct(e['found_iou_0.5'])} % found (IoU >= 0.5), "
          f"{e['split']} split, {e['merged']} merged clusters, {e['spurious']} spurious clusters of {e['clusters']}")


def plots(results: dict, out: Path) -> list[str]:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plots", file=sys.stderr)
        return []
    out.mkdir(parents=True, exist_ok=True)
    written = []
    r = results.get("objects")
    if r:
        rows = {**r["modes"]}
        for key, labels, fname in (("by_category", list(catalogue.CATEGORIES), "recognition_by_category.png"),
                                   ("by_location", [str(l) for l in LOCATIONS], "recognition_by_location.png")):
            fig, ax = plt.subplots(figsize=(10, 4.8))
            width = 0.8 / len(rows)
            for i, (name, b) in enumerate(rows.items()):
                ax.bar(np.arange(len(labels)) + i * width, [100 * b[key][l] for l in labels], width, label=name)
            ax.set_xticks(np.arange(len(labels)) + 0.4 - width / 2, labels)
            ax.set_ylabel("recognition rate (%)")
            ax.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.08))
            fig.tight_layout()
            fig.savefig(out / fname, dpi=110)
            plt.close(fig)
            written.append(str(out / fname))
        fig, axes = plt.subplots(len(catalogue.CATEGORIES), len(LOCATIONS), figsize=(10, 9), sharey=True)
        for i, c in enumerate(catalogue.CATEGORIES):
            for j, l in enumerate(LOCATIONS):
                w = r["weights"].get(f"{c}/{l}", {k: 0 for k in CUES})
                axes[i, j].bar(range(3), [w[k] for k in CUES], color=["tab:red", "tab:green", "tab:blue"])
                axes[i, j].set_xticks(range(3), ["C", "T", "S"])
                axes[i, j].set_ylim(0, 1)
                if i == 0:
                    axes[i, j].set_title(f"location {l}")
                if j == 0:
                    axes[i, j].set_ylabel(c, fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "adaptive_weights.png", dpi=110)
        plt.close(fig)
        written.append(str(out / "adaptive_weights.png"))
    m = results.get("material")
    if m:
        fig, ax = plt.subplots(figsize=(5, 4.5))
        conf = np.asarray(next(iter(m["feature_sets"].values()))["confusion"], float)
        conf = conf / np.maximum(conf.sum(axis=1, keepdims=True), 1)
        ax.imshow(conf, cmap="Blues", vmin=0, vmax=1)
        ax.set_xticks(range(len(m["classes"])), m["classes"], rotation=45)
        ax.set_yticks(range(len(m["classes"])), m["classes"])
        for i in range(len(conf)):
            for j in range(len(conf)):
                ax.text(j, i, f"{100 * conf[i, j]:.0f}", ha="center", va="center", fontsize=8)
        ax.set_xlabel("recognised")
        ax.set_ylabel("true")
        fig.tight_layout()
        fig.savefig(out / "material_confusion.png", dpi=110)
        plt.close(fig)
        written.append(str(out / "material_confusion.png"))
    return written


# ----------------------------------------------------------------------------- paper and goals

# The paper's figures (../shared/PAPER_NOTES.md): what our rows stand in for.
PAPER = {   # label: (section, key, paper's figure, what our figure is)
    "colour+texture": ("objects", "colour+texture", 0.760, "mode colour+texture, all locations"),
    "Colour-SIFT keypoints": ("objects", "opponent-colour SIFT keypoints", 0.627,
                              "opponent-colour SIFT keypoint matching, all locations"),
    "burnable/unburnable": ("material", "burnable_rate", 0.977, "default features and smoothing"),
    "debris, PASCAL VOC": ("debris", "detection_rate", 0.793,
                           "default table model, spills at least half visible"),
}
SINGLE_CUES = ("colour", "texture", "shape")


def _default_material(m: dict) -> dict:
    """The material row of the default features and smoothing (the first one run)."""
    return next(iter(m["feature_sets"].values()))


def _spread(b: dict) -> float:
    """Best minus worst rate over the categories and the locations (the paper's 'spread')."""
    rates = [v for v in (*b["by_category"].values(), *b["by_location"].values()) if v == v]
    return max(rates) - min(rates) if rates else float("nan")


def paper_comparison(results: dict) -> list[dict]:
    """The paper's stated figures and claims, each with ours on the simulator."""
    rows = []
    for label, (section, key, paper, what) in PAPER.items():
        r = results.get(section)
        if not r:
            continue
        if section == "objects":
            ours = r["modes"][key]["overall"]
        elif section == "material":
            ours = _default_material(r)[key]
        else:
            ours = r[key]
        rows.append({"figure": label, "paper": paper, "ours": ours, "ours_from": what})
    o = results.get("objects")
    if o:
        m = o["modes"]
        c, cs, t = (m[k]["overall"] for k in ("colour", "opponent-colour SIFT keypoints", "texture"))
        rows.append({"figure": "colour < Colour-SIFT < texture", "paper": True, "ours": bool(c < cs < t),
                     "ours_from": f"colour {_pct(c)}, opponent SIFT {_pct(cs)}, texture {_pct(t)}"})
        others = [k for k in catalogue.CATEGORIES if k != "cans"]
        gap = max(abs(m["shape"]["by_category"][k] - m["texture"]["by_category"][k]) for k in others)
        cans = m["shape"]["by_category"]["cans"] - m["texture"]["by_category"]["cans"]
        rows.append({"figure": "shape about equal to texture except on cans", "paper": True,
                     "ours": bool(gap <= 0.1 and cans < -0.1),
                     "ours_from": f"largest gap outside cans {_pct(gap)} points, on cans shape - texture "
                                  f"{_pct(cans)} points"})
        modes = {k: v for k, v in m.items()}
        best = max(modes, key=lambda k: (modes[k]["overall"], -_spread(modes[k])))
        least = min(modes, key=lambda k: (_spread(modes[k]), -modes[k]["overall"]))
        a = m["all, adaptive weights"]
        rows.append({"figure": "all three, adaptive: best, least spread over categories and locations",
                     "paper": True,
                     "ours": bool(a["overall"] >= max(v["overall"] for v in modes.values())
                                  and _spread(a) <= min(_spread(v) for v in modes.values())),
                     "ours_from": f"best {best} ({_pct(modes[best]['overall'])}), least spread {least} "
                                  f"({_pct(_spread(modes[least]))} points); adaptive {_pct(a['overall'])}, "
                                  f"spread {_pct(_spread(a))} points"})
        dark = [w for k, w in o["weights"].items() if k.endswith("/5")]
        if dark:
            mean = {c: float(np.mean([w[c] for w in dark])) for c in CUES}
            rows.append({"figure": "dark location: the shape weight is the highest", "paper": True,
                         "ours": bool(max(mean, key=mean.get) == "shape"),
                         "ours_from": "mean weights at location 5: "
                                      + ", ".join(f"{c} {mean[c]:.2f}" for c in CUES)})
        s, ss = m["SIFT keypoints"]["by_category"], m["opponent-colour SIFT keypoints"]["by_category"]
        rows.append({"figure": "SIFT matching fails on categories 2 and 5 (few keypoints)", "paper": True,
                     "ours": bool(max(s["same_colour"], s["white_dishes"]) < 0.5),
                     "ours_from": f"SIFT: same_colour {_pct(s['same_colour'])}, white_dishes "
                                  f"{_pct(s['white_dishes'])}; opponent: {_pct(ss['same_colour'])}, "
                                  f"{_pct(ss['white_dishes'])}"})
    return rows


def goals(results: dict) -> list[dict]:
    """The issue's goals on the simulator (issue 6), each with our value and whether it is met."""
    out = []

    def add(goal, value, target, met, detail=""):
        out.append({"goal": goal, "value": value, "target": target, "met": bool(met), "detail": detail})

    o = results.get("objects")
    if o:
        m = o["modes"]
        a, f = m["all, adaptive weights"], m["all, fixed weights"]
        single = max(SINGLE_CUES, key=lambda k: m[k]["overall"])
        add("objects: all three cues, adaptive weights, overall", a["overall"], 0.95, a["overall"] >= 0.95)
        add("objects: adaptive weights at the dark location 5", a["by_location"]["5"], 0.85,
            a["by_location"]["5"] >= 0.85)
        add("objects: adaptive > fixed > best single cue", a["overall"] - f["overall"], 0.0,
            a["overall"] > f["overall"] > m[single]["overall"],
            f"adaptive {_pct(a['overall'])}, fixed {_pct(f['overall'])}, best single cue {single} "
            f"{_pct(m[single]['overall'])} (value: adaptive - fixed)")
    mat = results.get("material")
    if mat:
        x = _default_material(mat)
        add("material: 6-class average", x["six_class_average"], 0.90, x["six_class_average"] >= 0.90)
        add("material: burnable/unburnable", x["burnable_rate"], 0.99, x["burnable_rate"] >= 0.99)
    d = results.get("debris")
    if d:
        add("debris: detection rate (PASCAL VOC)", d["detection_rate"], 0.95, d["detection_rate"] >= 0.95)
    return out


def print_paper_and_goals(results: dict) -> None:
    rows = results.get("paper_comparison") or []
    if rows:
        print("\n### The paper's figures and ours\n")
        print("| figure or claim | paper | ours | ours from |")
        print("|---|---|---|---|")
        for r in rows:
            p, o = r["paper"], r["ours"]
            fmt = (lambda v: ("holds" if v else "does not hold")) if isinstance(p, bool) else _pct
            print(f"| {r['figure']} | {fmt(p)} | {fmt(o)} | {r['ours_from']} |")
    rows = results.get("goals") or []
    if rows:
        print("\n### Goals (issue 6)\n")
        print("| goal | target | ours | met |")
        print("|---|---|---|---|")
        for g in rows:
            target = "> 0" if g["target"] == 0.0 else f">= {_pct(g['target'])} %"
            value = g["detail"] or f"{_pct(g['value'])} %"
            print(f"| {g['goal']} | {target} | {value} | {'**yes**' if g['met'] else '**no**'} |")


# ----------------------------------------------------------------------------- main

EXPERIMENTS = ("objects", "material", "debris", "plane")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="fewer objects and views (a few minutes)")
    ap.add_argument("--json", type=Path, help="write the figures here")
    ap.add_argument("--plots", type=Path, help="write PNG plots into this directory")
    ap.add_argument("--only", default=",".join(EXPERIMENTS),
                    help=f"comma-separated experiments to run (default: {','.join(EXPERIMENTS)})")
    ap.add_argument("--views-cache", type=Path, help="keep the rendered views of the objects (this "
                    "file) and material (FILE_material.pkl) experiments, reuse them on the next run "
                    "with the same seed and mode")
    ap.add_argument("--weighing-sigma", type=float, default=0.003, metavar="KG",
                    help="noise of the simulated weighing in the material experiment's heft row (default 3 g)")
    ap.add_argument("--codebook-images", type=int, default=None,
                    help="object-free images the codebook is learned from (default 10, quick 5)")
    ap.add_argument("--report", type=Path, metavar="JSON",
                    help="run nothing: print the tables, the paper comparison and the goals of a JSON "
                    "file written earlier (with --json, write it back with both; with --plots, redraw)")
    args = ap.parse_args(argv)
    if args.report:
        return report(args)
    chosen = [e.strip() for e in args.only.split(",") if e.strip()]
    bad = [e for e in chosen if e not in EXPERIMENTS]
    if bad:
        ap.error(f"unknown experiment(s) {bad}; choose from {list(EXPERIMENTS)}")
    if args.codebook_images is None:
        args.codebook_images = 5 if args.quick else 10
    load = os.getloadavg()
    results: dict = {"seed": args.seed, "quick": args.quick, "load_average": [round(x, 2) for x in load]}
    t0 = time.perf_counter()
    if "objects" in chosen:
        results["objects"] = run_objects(args, np.random.default_rng([args.seed, 1]))
        print_objects(results["objects"])
    if "material" in chosen:
        results["material"] = run_material(args, np.random.default_rng([args.seed, 2]))
        print_material(results["material"])
    frames = None
    if "debris" in chosen or "plane" in chosen:
        debris = run_debris(args, np.random.default_rng([args.seed, 3]))
        frames = debris.pop("_frames")
        if "debris" in chosen:
            results["debris"] = debris
            print_debris(debris)
    if "plane" in chosen:
        results["plane"] = run_plane(frames, args)
        print_plane(results["plane"])
    results["wall_time_s"] = round(time.perf_counter() - t0, 1)
    results["paper_comparison"], results["goals"] = paper_comparison(results), goals(results)
    print_paper_and_goals(results)
    print(f"\nload average at start {load[0]:.2f}, wall time {results['wall_time_s']} s")
    return _write(results, args)


def report(args) -> int:
    """``--report``: the figures of an earlier run, printed again with the comparison and goals."""
    results = json.loads(args.report.read_text())
    for key, show in (("objects", print_objects), ("material", print_material), ("debris", print_debris),
                      ("plane", print_plane)):
        if key in results:
            show(results[key])
    results["paper_comparison"], results["goals"] = paper_comparison(results), goals(results)
    print_paper_and_goals(results)
    load = results.get("load_average", [float("nan")])
    print(f"\nload average at start {load[0]:.2f}, wall time {results.get('wall_time_s')} s")
    return _write(results, args)


def _write(results: dict, args) -> int:
    if args.plots:
        for p in plots(results, args.plots):
            print(f"wrote {p}")
    if args.json:
        write_json(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
