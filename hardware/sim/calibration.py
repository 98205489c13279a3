"""The factory calibration, rendered: the texture codebook and the NIR material map.

A robot must hold two models before it learns anything on site: the
500-word dense-SIFT **codebook** (learned from images that contain none of
the objects it will recognise) and the **material map** (learned from
labelled samples of the six materials). A real robot's maker would produce
them once on a calibration rig; here the simulator stands in for the rig,
and this script is run once to write the files that ship in
``skills/calibration/`` (a robot never runs it, and never needs the
simulator to read them)::

    python -m hardware.sim.calibration                 # both files, ~5 min
    python -m hardware.sim.calibration --quick --out /tmp/cal    # a small run, for tests

What it renders:

- **Calibration samples** (:func:`samples`), 12 per material: tiles,
  blocks, sticks, rolls, cups, crumpled balls, cloth heaps, cans, plates...
  of the six materials, with their own shapes, sizes, textures and NIR
  reflectivities drawn from seeds of their own (reflectivity within +-25 %
  of the material's, wider than the catalogue's rubbish), including two
  carbon-black plastics. They are *not* the catalogue's rubbish items:
  the map is tested on those, not trained on them. They do share the
  simulator's optics of each material class (base reflectivity, specular
  lobes, ink), which is what a real rig's samples would share with real
  rubbish only approximately: expect the simulated figures to flatter.
- **Codebook images**: each table kind with calibration samples on it (no
  catalogue item at all) from the robot's standpoint and others, under the
  five lighting presets; dense SIFT over the whole white-balanced image.
- **Material views**: one sample at a time on a table, seen from 0.45 to
  1.9 m at 12 to 65 degrees of elevation (the distances and angles the
  robot sees a table's objects from), its pixels found the way the robot
  finds them (``perception.learning.material_samples``).

Everything is seeded: the same command writes the same bytes.
"""

from __future__ import annotations

import argparse
import base64
import dataclasses
import json
import sys
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from perception.features import FeatureConfig, FeatureExtractor
from perception.heft import HeftModel
from perception.frame import Frame
from perception.learning import material_samples
from perception.material import MapLearning, MaterialFeatures, MaterialMap, PixelSamples
from perception.texture import Codebook

from . import catalogue, shapes
from .catalogue import Item
from .mass import mass
from .materials import MATERIAL_CLASSES, MATERIALS
from .poses import look_at
from .scene import ObjectPlacement, Scene
from .textures import Texture, brand_name
from .world import World

GENERATOR_VERSION = 1
FORMAT = "tablebot-calibration"       # read by skills.calibration
OUT = Path(__file__).resolve().parents[2] / "skills" / "calibration"
TABLE_POSE = (2.0, 0.0, 0.0)
DISTANCES = (0.45, 1.9)               # metres, camera to sample
ELEVATIONS = (np.radians(12.0), np.radians(65.0))


# ----------------------------------------------------------------------------- samples

def _rgb(rng, lo=20, hi=245) -> tuple[int, int, int]:
    return tuple(int(v) for v in rng.integers(lo, hi, 3))


def _shade(c, f) -> tuple[int, int, int]:
    return tuple(int(np.clip(v * f, 0, 255)) for v in c)


def _sample_shape(material: str, k: int, rng) -> tuple[str, tuple, str]:
    """(shape, dims, texture pattern) of sample ``k`` of ``material``."""
    u = rng.uniform
    choices = {
        "wood": [("box", (u(.05, .10), u(.04, .08), u(.008, .03)), "wood"),
                 ("box", (u(.08, .20), u(.010, .022), u(.006, .014)), "wood"),
                 ("cylinder", (u(.015, .045), u(.008, .05)), "wood"),
                 ("shard", (u(.05, .09), u(.04, .06), u(.015, .03)), "wood")],
        "fabric": [("cloth", (u(.04, .065), u(.015, .03)), "weave"),
                   ("box", (u(.06, .10), u(.05, .08), u(.004, .03)), "weave"),
                   ("crumpled", (u(.025, .035),), "weave"),
                   ("cylinder", (u(.02, .03), u(.015, .03)), "weave")],
        "paper": [("crumpled", (u(.018, .035),), "crumple"),
                  ("box", (u(.05, .09), u(.05, .08), u(.03, .07)), "box"),
                  ("box", (u(.07, .12), u(.05, .09), u(.004, .01)), "stripes"),
                  ("cup", (u(.03, .042), u(.06, .10)), "label"),
                  ("shard", (u(.06, .09), u(.05, .07), u(.02, .035)), "speckle")],
        "plastic": [("cup", (u(.03, .042), u(.05, .10)), "plain"),
                    ("bottle", (u(.028, .036), u(.14, .20)), "label"),
                    ("box", (u(.10, .15), u(.08, .11), u(.015, .05)), "plain"),
                    ("cylinder", (u(.014, .045), u(.008, .015)), "plain"),
                    ("crumpled", (u(.02, .03),), "crumple")],
        "can": [("can", (u(.028, .045), u(.04, .17)), "label"),
                ("crushed", (u(.03, .035), u(.11, .16)), "label"),
                ("cylinder", (u(.015, .03), u(.008, .05)), "plain"),
                ("crumpled", (u(.02, .03),), "crumple"),
                ("box", (u(.08, .11), u(.05, .07), u(.02, .03)), "plain")],
        "ceramic": [("cup", (u(.025, .04), u(.04, .08)), "glaze"),
                    ("plate", (u(.05, .09), u(.015, .02)), "glaze"),
                    ("bowl", (u(.05, .08), u(.04, .06)), "glaze"),
                    ("shard", (u(.04, .06), u(.03, .05), u(.008, .04)), "glaze"),
                    ("box", (u(.04, .06), u(.04, .06), u(.008, .015)), "speckle")],
    }[material]
    shape, dims, pattern = choices[k % len(choices)]
    return shape, tuple(round(float(d), 4) for d in dims), pattern


def _sample_texture(material: str, shape: str, dims: tuple, pattern: str, seed: int, rng,
                    dark: bool) -> Texture:
    base = (25, 25, 28) if dark else _rgb(rng)
    if material == "wood":
        base = _shade((205, 165, 115), rng.uniform(0.5, 1.15))
    elif material == "can":
        base = _shade((192, 192, 198), rng.uniform(0.9, 1.05))
    elif material == "ceramic" and rng.random() < 0.6:
        base = _shade((240, 238, 232), rng.uniform(0.9, 1.0))
    second = _shade(base, rng.uniform(0.6, 0.85))
    if pattern == "label":
        return Texture("label", (base, _rgb(rng), _rgb(rng), _rgb(rng)), text=brand_name(seed), seed=seed,
                       size=(512, 256), band=shapes.band(shape, dims))
    if pattern == "box":
        return Texture("box", (base, _rgb(rng), _rgb(rng)), text=brand_name(seed, 2), seed=seed,
                       size=(256, 128), net=(dims[1], dims[0]))
    if pattern == "glaze":
        return Texture("glaze", (base, _rgb(rng)), seed=seed, size=(64, 64), band=shapes.band(shape, dims))
    if pattern in ("crumple", "plain"):
        return Texture(pattern, (base,), seed=seed, size=(128, 128))
    return Texture(pattern, (base, second, _rgb(rng)), seed=seed, size=(128, 128))


def samples(per_material: int = 12) -> list[Item]:
    """The calibration samples, ``per_material`` of each of the six materials (deterministic)."""
    out = []
    for material in MATERIAL_CLASSES:
        m = MATERIALS[material]
        for k in range(per_material):
            name = f"calibration_{material}_{k + 1}"
            seed = catalogue.stable_seed(name)
            rng = np.random.default_rng(seed)
            shape, dims, pattern = _sample_shape(material, k, rng)
            dark = material == "plastic" and k in (2, 7)          # carbon-black plastics absorb NIR
            texture = _sample_texture(material, shape, dims, pattern, seed, rng, dark)
            nir = 0.05 if dark else m.nir * rng.uniform(0.75, 1.25)
            out.append(Item(name, "rubbish", None, material, shape, dims, texture, float(nir), float(m.specular)))
    return out


@dataclass
class _SamplePlacement(ObjectPlacement):
    """An object placement whose item is a calibration sample, not a catalogue entry."""

    sample: Item | None = field(default=None, repr=False)

    @property
    def spec(self) -> Item:
        return self.sample


def _world(table: str, placed: list[tuple[Item, tuple[float, float], float]], location: int = 1,
           seed: int = 0) -> tuple[World, list[str]]:
    scene = Scene(name="calibration", location=location, seed=seed)
    scene.add_table(table, TABLE_POSE)
    spec = catalogue.item(table, catalogue.TableKind)
    scene.base = (TABLE_POSE[0] - spec.size[0] / 2 - 0.5, 0.0, 0.0)
    scene.joints = {"head_tilt_joint": 0.45}
    names = []
    for item, (x, y), yaw in placed:
        name = scene._unique(item.name)
        scene.objects.append(_SamplePlacement(name, item.name, scene.tables[0].name, (x, y, yaw), sample=item))
        names.append(name)
    return World(scene, seed=seed), names


# ----------------------------------------------------------------------------- codebook

def codebook_images(items: list[Item], count: int, seed: int = 0) -> list[np.ndarray]:
    """White-balanced RGB images of tables with calibration samples only, varied lights and views."""
    rng = np.random.default_rng([seed, 1])
    kinds = [t.name for t in catalogue.tables()]
    balance = FeatureExtractor(FeatureConfig(), None).balance
    out = []
    for k in range(count):
        kind = kinds[k % len(kinds)]
        spec = catalogue.item(kind, catalogue.TableKind)
        picks = rng.choice(len(items), 7, replace=False)
        hx, hy = spec.size[0] / 2 - 0.1, spec.size[1] / 2 - 0.1
        placed = [(items[int(i)], (float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy))),
                   float(rng.uniform(-np.pi, np.pi))) for i in picks]
        world, _ = _world(kind, placed, location=1 + k % 5, seed=seed + k)
        centre = np.array([TABLE_POSE[0] + rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2), 0.72])
        azimuth = np.pi + rng.uniform(-1.2, 1.2)
        distance, elevation = rng.uniform(0.8, 2.0), rng.uniform(np.radians(15), np.radians(50))
        eye = centre + distance * np.array([np.cos(elevation) * np.cos(azimuth),
                                            np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
        frame = world.camera.capture(look_at(eye, centre))
        out.append(balance(frame.color))
    return out


def learn_codebook(images: list[np.ndarray], size: int = 500, seed: int = 0) -> tuple[Codebook, int]:
    import cv2

    config = FeatureConfig()
    descriptors = [config.sift.compute(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), np.ones(rgb.shape[:2], bool))
                   for rgb in images]
    all_descriptors = np.concatenate(descriptors)
    return Codebook.learn(all_descriptors, size=size, seed=seed), len(all_descriptors)


# ----------------------------------------------------------------------------- material map

def material_views(item: Item, views: int, seed: int) -> list[PixelSamples]:
    """Labelled NIR pixels of ``item`` alone on a table, from ``views`` random viewpoints."""
    rng = np.random.default_rng([seed, 2])
    kinds = [t.name for t in catalogue.tables()]
    kind = kinds[catalogue.stable_seed(item.name) % len(kinds)]
    spot = (float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.15, 0.15)))
    world, (name,) = _world(kind, [(item, spot, float(rng.uniform(-np.pi, np.pi)))], seed=seed)
    centre = world.object_pose(name)[:3, 3] + [0.0, 0.0, 0.02]
    out = []
    for _ in range(views):
        d = float(rng.uniform(*DISTANCES))
        elevation = float(rng.uniform(*ELEVATIONS))
        azimuth = float(np.pi + rng.uniform(-1.0, 1.0))
        eye = centre + d * np.array([np.cos(elevation) * np.cos(azimuth),
                                     np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
        frame = Frame.of(world.camera.capture(look_at(eye, centre)))
        got = material_samples(frame, item.material)
        if got is not None and len(got):
            out.append(got)
    return out


def learn_material_map(items: list[Item], views: int, seed: int = 0) -> tuple[MaterialMap, int, int]:
    parts = []
    for k, item in enumerate(items):
        parts.extend(material_views(item, views, seed * 1000 + k))
        print(f"material: {k + 1}/{len(items)} {item.name}", file=sys.stderr)
    pixels = PixelSamples.concat(parts)
    # Silhouette pixels can take the depth of the floor behind the sample: keep the distances
    # the views were taken from, or the map's grid grows to metres nobody looks from.
    near = (pixels.distance >= DISTANCES[0] - 0.1) & (pixels.distance <= DISTANCES[1] + 0.1)
    pixels = PixelSamples(pixels.values[near], pixels.distance[near], pixels.angle[near], pixels.label[near])
    return MaterialMap.learn(pixels, MapLearning(), features=MaterialFeatures()), len(parts), len(pixels)


def bounding_volume(item: Item) -> float:
    """m^3 of the item's bounding box in its own frame: what perception's size measures of it."""
    v = shapes.mesh(item.shape, item.dims).vertices
    return float(np.prod(v.max(axis=0) - v.min(axis=0)))


def learn_heft_model(items: list[Item]) -> HeftModel:
    """Each class's apparent density (mass over bounding volume) from the samples' simulated masses."""
    return HeftModel.learn([i.material for i in items], [mass(i) for i in items],
                           [bounding_volume(i) for i in items])


# ----------------------------------------------------------------------------- files

def encode(model: str, arrays: dict[str, np.ndarray], meta: dict, quantise: tuple[str, ...] = ()) -> str:
    """A calibration file's text (the format ``skills.calibration`` reads).

    Arrays named in ``quantise`` (values in [0, 1], such as posteriors) are
    stored as uint8 with ``scale`` 1/255: a material map's posterior grid
    shrinks from ~8 MB to well under one, for errors of at most 0.002.
    """
    out = {}
    for name, value in arrays.items():
        a = np.ascontiguousarray(value)
        spec = {}
        if name in quantise:
            a = np.round(np.clip(a, 0.0, 1.0) * 255).astype(np.uint8)
            spec["scale"] = 1.0 / 255
        a = a.astype(a.dtype.newbyteorder("<"), copy=False)
        out[name] = {"dtype": a.dtype.str, "shape": list(a.shape), "zlib": True, **spec,
                     "base64": base64.b64encode(zlib.compress(a.tobytes(), 9)).decode("ascii")}
    return json.dumps({"format": FORMAT, "version": 1, "model": model, "meta": meta, "arrays": out},
                      indent=1, sort_keys=True) + "\n"


def _provenance(**fields) -> dict:
    return {"generator": "hardware.sim.calibration", "generator_version": GENERATOR_VERSION, **fields}


MODELS = ("codebook", "material", "heft")


def generate(out: Path, *, quick: bool = False, only: tuple[str, ...] = MODELS,
             seed: int = 0) -> list[Path]:
    """Render, learn and write the calibration files into ``out``; returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    items = samples(4 if quick else 12)
    written = []
    if "codebook" in only:
        count, size = (3, 64) if quick else (30, 500)
        t0 = time.perf_counter()
        codebook, descriptors = learn_codebook(codebook_images(items, count, seed), size, seed)
        meta = {"sift": dataclasses.asdict(FeatureConfig().sift), "provenance": _provenance(
            seed=seed, images=count, descriptors=descriptors, words=size,
            trained_on=("dense SIFT (perception.features.FeatureConfig defaults) of white-balanced images of "
                        "every table kind with calibration samples on them, under the five lighting presets; "
                        "no catalogue object or rubbish item appears in them"))}
        path = out / "codebook.json"
        path.write_text(encode("codebook", {"words": codebook.words}, meta), encoding="utf-8")
        written.append(path)
        print(f"codebook: {size} words from {descriptors} descriptors of {count} images "
              f"({time.perf_counter() - t0:.0f} s) -> {path}", file=sys.stderr)
    if "material" in only:
        views = 3 if quick else 10
        t0 = time.perf_counter()
        material_map, kept, pixels = learn_material_map(items, views, seed)
        arrays, meta = material_map.to_arrays()
        by_material = {m: [i.name for i in items if i.material == m] for m in MATERIAL_CLASSES}
        meta["provenance"] = _provenance(
            seed=seed, samples=by_material, views_per_sample=views, views_kept=kept, pixels=pixels,
            distance_range=list(DISTANCES), elevation_range_deg=[float(np.degrees(e)) for e in ELEVATIONS],
            trained_on=("NIR pixels of simulated calibration samples (hardware.sim.calibration.samples): "
                        "shapes, sizes, textures and reflectivities of their own, not the catalogue's rubbish "
                        "items, but the simulator's optics of each material class"))
        path = out / "material.json"
        path.write_text(encode("material", arrays, meta, quantise=("posterior",)), encoding="utf-8")
        written.append(path)
        print(f"material map: {pixels} pixels of {kept} views ({time.perf_counter() - t0:.0f} s) -> {path}",
              file=sys.stderr)
    if "heft" in only:
        heft = learn_heft_model(items)
        arrays, meta = heft.to_arrays()
        meta["provenance"] = _provenance(
            samples={m: [i.name for i in items if i.material == m] for m in MATERIAL_CLASSES},
            trained_on=("masses of the calibration samples (hardware.sim.mass: wall or bulk density of each "
                        "material, the shape's walls or fill) over the volume of their bounding boxes"))
        path = out / "heft.json"
        path.write_text(encode("heft", arrays, meta), encoding="utf-8")
        written.append(path)
        print("heft model: " + ", ".join(f"{c} {np.exp(mu):.0f} kg/m^3 (x/ {np.exp(sd):.1f})" for c, mu, sd in
                                         zip(heft.classes, heft.log_mean, heft.log_sigma)) + f" -> {path}",
              file=sys.stderr)
    return written


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hardware.sim.calibration", description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=OUT, help=f"folder to write to (default {OUT})")
    ap.add_argument("--quick", action="store_true", help="a few samples and images (for tests), not for shipping")
    ap.add_argument("--only", default=",".join(MODELS), help=f"comma-separated: {', '.join(MODELS)}")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    only = tuple(s.strip() for s in args.only.split(",") if s.strip())
    bad = [s for s in only if s not in MODELS]
    if bad:
        ap.error(f"--only: unknown model(s) {', '.join(bad)}; choose from {', '.join(MODELS)}")
    generate(args.out, quick=args.quick, only=only, seed=args.seed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
