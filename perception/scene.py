"""The whole pipeline on one frame: table, objects, identities, materials, debris, tidiness.

:func:`perceive` runs every stage in the paper's order on one
:class:`~perception.frame.Frame` with the models of one table
(:class:`Models`, loaded from the database): detect the table plane,
extract the objects on it, compute each object's cues and recognise it;
for each **unknown** object recognise its material; detect debris with the
table GMM; and, if a tidy layout is stored, compare. Each stage's wall time
is recorded in :attr:`Scene.timings` (seconds), which is what
``benchmarks/perception_latency.py`` reports. Debris detection may run in a
second thread beside the objects' cues (``workers``), with the same results.

Skills that need one stage call that stage's module directly; this is the
composition they would otherwise each rebuild.
"""

from __future__ import annotations

import time
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field

import numpy as np

from perception.database import Database
from perception.debris import DebrisRegion, TableModel
from perception.features import FeatureExtractor, Features
from perception.frame import Frame
from perception.learning import Detection
from perception.material import MaterialMap, MaterialResult
from perception.objects import TableObject, extract_objects
from perception.recognition import Matching, Recognition, Recognizer
from perception.table import Table, detect_table
from perception.tidy import Layout, Seen, TidyReport, compare

WORKERS = 1     # threads perceive's stages may use by default (2: debris detection in a second)


@dataclass
class Models:
    """What perception has learned, for one table."""

    extractor: FeatureExtractor
    recognizer: Recognizer | None = None
    material_map: MaterialMap | None = None
    table_model: TableModel | None = None
    layout: Layout | None = None

    @classmethod
    def load(cls, db: Database, table: str | None = None, matching: Matching | None = None) -> "Models":
        has_views = any(o.views for o in db.objects())
        return cls(db.extractor(), db.recognizer(matching) if has_views else None,
                   db.material_map(), db.table_model(table) if table else None,
                   db.layout(table) if table else None)


@dataclass
class SeenObject:
    object: TableObject
    features: Features | None = None
    recognition: Recognition | None = None
    material: MaterialResult | None = None


@dataclass
class Scene:
    table: Table | None
    objects: list[SeenObject] = field(default_factory=list)
    debris: list[DebrisRegion] = field(default_factory=list)
    tidy: TidyReport | None = None
    timings: dict[str, float] = field(default_factory=dict)


def perceive(frame: Frame, models: Models, detection: Detection | None = None,
             workers: int = WORKERS) -> Scene:
    """Run every stage that ``models`` make possible on ``frame``.

    ``workers`` is how many threads the stages may use. With 2, debris
    detection runs in a second thread beside the objects' cues, recognition
    and materials: it needs only the extracted objects, they need nothing of
    it, and NumPy and OpenCV release the GIL, so with a free core the two
    overlap. The default (:data:`WORKERS`) is 1, every stage in the caller's
    thread: with no core to spare (another process busy, or OpenCV's own
    threads in SIFT) the two threads only contend for the GIL and the frame
    takes longer; more than 2 use no more. Each stage reads the same inputs
    and writes its own results in either thread, so the scene is the same
    bit for bit; only the ``timings`` of the two overlap.
    """
    if workers < 1:
        raise ValueError(f"perceive needs at least one worker (the caller's thread), not {workers}")
    d = detection or Detection()
    timings: dict[str, float] = {}
    clock = _clock(timings)
    with clock("cloud"):
        cloud = frame.cloud
    with clock("registration"):
        registration = frame.registration
    reference = np.asarray(models.layout.table_pose) if models.layout and models.layout.table_pose else None
    with clock("plane"):
        table = detect_table(cloud, d.method, d.constraint, reference=reference)
    if table is None:
        return Scene(None, timings=timings)
    with clock("objects"):
        objects = extract_objects(cloud, table, registration, d.extraction, frame.nir)
    with ThreadPoolExecutor(1) if workers > 1 else nullcontext() as pool:
        debris = None
        if models.table_model is not None:
            debris = _submit(pool, _timed, models.table_model.detect, cloud, table, registration,
                             frame.color, frame.nir, frame.integration_time, objects)
        seen = _seen(frame, models, objects, clock)
        regions: list[DebrisRegion] = []
        if debris is not None:
            regions, timings["debris"] = debris.result()
    tidy = None
    if models.layout is not None:
        with clock("tidy"):
            tidy = compare(models.layout, [
                Seen(s.recognition.name if s.recognition else None, float(s.object.position[0]),
                     float(s.object.position[1]), s.object.yaw) for s in seen],
                [r.area for r in regions])
    return Scene(table, seen, regions, tidy, timings)


def _seen(frame: Frame, models: Models, objects: list[TableObject], clock) -> list[SeenObject]:
    """Each object with its cues, its recognition and (unknown ones) its material."""
    ex = models.extractor
    with clock("features.color"):
        image = ex.balance(frame.color)
        colors = [ex.color(image, o.color_mask, o.color_box) for o in objects]
    with clock("features.texture"):
        size = ex.codebook.size if ex.codebook is not None else 0
        gray = ex.gray(image) if size else None
        textures = [ex.texture(gray, o.color_mask, o.color_box) if size else np.zeros(0, np.float32)
                    for o in objects]
    with clock("features.shape"):
        shapes = [ex.shape(o.points) for o in objects]
    seen = [SeenObject(o, Features(c, t, sh)) for o, c, t, sh in zip(objects, colors, textures, shapes)]
    if models.recognizer is not None:
        with clock("recognition"):
            for s in seen:
                s.recognition = models.recognizer.recognize(s.features)
    if models.material_map is not None:
        with clock("material"):
            for s in seen:
                if s.recognition is None or not s.recognition.known:
                    s.material = models.material_map.classify_object(
                        frame.cloud, frame.nir, frame.integration_time, s.object.tof_mask)
    return seen


def _submit(pool: ThreadPoolExecutor | None, fn, *args) -> Future:
    """``fn(*args)`` in ``pool``, or here and now without one."""
    if pool is not None:
        return pool.submit(fn, *args)
    done: Future = Future()
    done.set_result(fn(*args))
    return done


def _timed(fn, *args):
    """``fn(*args)`` and its wall time (s): a stage in another thread keeps its own clock."""
    start = time.perf_counter()
    result = fn(*args)
    return result, time.perf_counter() - start


def _clock(timings: dict[str, float]):
    @contextmanager
    def span(name: str):
        start = time.perf_counter()
        try:
            yield
        finally:
            timings[name] = timings.get(name, 0.0) + time.perf_counter() - start
    return span
