"""The ``perception`` service: observations in, the cleaning task's perception results out.

Skills hand it :class:`~skills.types.Observation` values (a registered
capture whose optical poses are in the map frame) and get the blackboard's
types back: a :class:`~skills.types.TableEstimate`, a list of
:class:`~skills.types.SceneObject`, :class:`~skills.types.DebrisRegion`,
a :class:`~skills.types.TidyVerdict`. Underneath it is ``perception``'s
pipeline with its benchmarked defaults (:class:`Settings`), the models of
the ``knowledge`` database, and the memorised table frame: every table
detection keeps the frame memorised at learning as its reference, so object
positions, tidy places and debris boxes are comparable across runs.

What it adds to the pure pipeline:

- **The table's offset** (:meth:`Perception.detect_table`): with the
  memorised frame as reference the detected frame cannot move with the
  view, so where the table really is shows in how far the top seen now
  sticks out of the memorised rectangle (or rises above or sinks below its
  height). A large offset means the robot is not where it thinks (or the
  table moved): re-localise.
- **Joint labels** (:func:`assign`): each learned object stands on the
  table at most once; the **confidence** of each verdict; and the
  memorised **target** and **in-place** test of each known object (3 cm and
  15 degrees modulo the object's symmetry, as the tidy check).
- **Learning from several viewpoints** (:meth:`Perception.learn_table`):
  the table frame from the union of every view's visible top (and of
  views taken for the extent only, from beside a long table), objects
  associated across views by their table-frame position, each learned from
  all its views, the GMM from every view's table pixels, the layout from
  the mean poses.
- **The sensor head**: registered captures in the map frame
  (:meth:`Perception.capture`: the devices report poses in the odometry
  frame, ``localisation.map_T_odom()`` moves them), smooth head motions
  (:meth:`Perception.look`) and aiming (:class:`HeadModel`: the pan and tilt
  that point the TOF camera at a point, from the robot's URDF).
- **Pictures** for the run record (:func:`png`, :func:`annotate`).

The service is thread-safe (skills call it from worker threads): calls are
serialised.
"""

from __future__ import annotations

import colorsys
import dataclasses
import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import cv2
import numpy as np
from threadpoolctl import threadpool_limits

from perception.debris import TableModel, TableModelParams
from perception.frame import Frame
from perception.heading import DISC, wrap_yaw
from perception.material import MaterialResult
from perception.objects import Extraction, TableObject, extract_objects
from perception.plane import Constraint
from perception.recognition import Matching, Recognizer
from perception.table import Table, detect_table
from perception.tidy import Layout, Placement, Seen, TidyReport, compare, yaw_error
from skills.services.knowledge import Knowledge, MemorisedTable
from hardware.interfaces import Trajectory
from skills.types import TURN, DebrisRegion, Observation, Pose2D, SceneObject, TableEstimate, TidyVerdict


@dataclass
class Settings:
    """Perception's parameters for the cleaning task; the defaults are the benchmarked ones."""

    method: str = "rht"                          # table plane: "rht" (the paper) or "ransac"
    extraction: Extraction = field(default_factory=Extraction)
    matching: Matching = field(default_factory=Matching)
    table_model: TableModelParams = field(default_factory=TableModelParams)
    position_tolerance: float = 0.03             # m: a known object within this of its place is in place
    yaw_tolerance: float = math.radians(15.0)    # and within this of its yaw (modulo its symmetry)
    debris_tolerance: float = 5e-4               # m^2 of debris a tidy table may keep
    debris_extent_margin: float | None = 0.03    # m: debris is looked for on the memorised top this far in from
                                                 # its edges, where the TOF sees none of it too (None: the seen top)
    association: float = 0.05                    # m: views of one object, seen from several places
    height_tolerance: float = 0.015              # m: an object this much taller or shorter is another one
    recall_confidence: float = 0.3               # known sightings at least this sure are remembered...
    recall_window: float = 120.0                 # ...for this long (s), for views that see the object badly
    placed_window: float = 900.0                 # s a known object surely seen at its place is not also elsewhere
    placed_doubt: float = 0.2                    # ...unless, in view, it looks more like itself elsewhere by this


class PerceptionError(Exception):
    """Perception cannot answer; the message says what is missing and what to do."""


# ----------------------------------------------------------------------------- the service

class Perception:
    """Perception for the cleaning task; ``services`` (the robot's) for the sensor head, if it is to capture."""

    def __init__(self, knowledge: Knowledge, services: Any = None, settings: Settings | None = None):
        self.knowledge = knowledge
        self.db = knowledge.db
        self.services = services
        self.settings = settings or Settings()
        self.head = HeadModel()
        self._lock = threading.RLock()
        self._recognizer: Recognizer | None = None
        self._recognizer_key: tuple | None = None
        self._material_map = None
        self._heft_model = None
        self._sightings: list[Sighting] = []
        self._placed: dict[tuple[str, str], Sighting] = {}   # (table, label): last sure sighting at its place

    # -- the sensor head --------------------------------------------------------------

    def map_T_odom(self) -> np.ndarray:
        """The localisation's odom -> map transform (identity while no localisation service exists)."""
        localisation = self._localisation()
        return np.eye(4) if localisation is None else np.asarray(localisation.map_T_odom(), float)

    def base_pose(self) -> Pose2D:
        """The base in the map frame: odometry through ``map_T_odom``."""
        x, y, yaw = self._device("base").odometry().pose
        m = self.map_T_odom() @ _planar(x, y, yaw)
        return Pose2D(float(m[0, 3]), float(m[1, 3]), float(math.atan2(m[1, 0], m[0, 0])))

    def head_angles(self) -> tuple[float, float]:
        state = self._device("head").state()
        q = dict(zip(state.names, np.asarray(state.position, float)))
        return float(q[HeadModel.PAN]), float(q[HeadModel.TILT])

    def look(self, pan: float | None, tilt: float | None, duration: float = 1.0):
        """Turn the head to (pan, tilt) (None keeps that joint) along a smooth cubic; returns the motion.

        The motion takes ``duration`` seconds, or longer if the head's
        velocity and acceleration limits (the servo map's) need it.
        """
        head = self._device("head")
        state = head.state()
        start = np.asarray(state.position, float)
        goal = start.copy()
        for name, value in ((HeadModel.PAN, pan), (HeadModel.TILT, tilt)):
            if value is not None:
                lo, hi = self.head.limits[name]
                if not lo <= value <= hi:
                    raise PerceptionError(f"{name} {value:.2f} rad is outside its range [{lo:.2f}, {hi:.2f}]")
                goal[list(state.names).index(name)] = value
        duration = max(float(duration), self.head.shortest(goal - start, state.names))
        times = np.linspace(0.0, duration, 11)
        s = times / duration
        positions = start + np.outer(3 * s ** 2 - 2 * s ** 3, goal - start)
        velocities = np.outer((6 * s - 6 * s ** 2) / duration, goal - start)
        return head.follow(Trajectory(tuple(state.names), times, positions, velocities))

    def aim(self, point: Sequence[float]) -> tuple[float, float, float]:
        """(pan, tilt, error rad) of the head looking at a map-frame point from where the base stands."""
        base = self.base_pose()
        c, s = math.cos(base.yaw), math.sin(base.yaw)
        dx, dy = point[0] - base.x, point[1] - base.y
        return self.head.aim((c * dx + s * dy, -s * dx + c * dy, point[2]))

    def capture(self, stamp: float | None = None) -> Observation:
        """A registered capture now, its optical poses put into the map frame."""
        camera = self._device("camera")
        head = self.head_angles()
        base = self.base_pose()
        frame = camera.capture()
        to_map = self.map_T_odom()
        registered = dataclasses.replace(frame, color_pose=to_map @ np.asarray(frame.color_pose, float),
                                         tof_pose=to_map @ np.asarray(frame.tof_pose, float))
        return Observation(registered, base, head, float(frame.stamp if stamp is None else stamp))

    def _device(self, name: str):
        if self.services is None:
            raise PerceptionError(f"this perception service has no robot attached (no {name})")
        return getattr(self.services, name)

    def _localisation(self):
        if self.services is None:
            return None
        try:
            return self.services.localisation
        except ModuleNotFoundError as exc:      # the localisation service is not installed yet
            if exc.name != "skills.services.localisation":
                raise
            return None

    # -- frames -----------------------------------------------------------------------

    def frame(self, observation: Observation) -> Frame:
        """The observation's perception frame (built once, kept in ``observation.detail``)."""
        with self._lock:
            if observation.detail is None:
                observation.detail = Frame.of(observation.frame)
            return observation.detail

    # -- the table --------------------------------------------------------------------

    def detect_table(self, observation: Observation, name: str, method: str | None = None,
                     reference: np.ndarray | None = None) -> TableEstimate | None:
        """The table ``name`` in the observation, in its memorised frame if it was learned.

        ``reference`` (a 4x4 map pose) overrides the memorised frame. None
        when no table-like plane is in view.
        """
        with self._lock:
            frame = self.frame(observation)
            memorised = self.knowledge.table(name)
            if reference is None and memorised is not None:
                reference = memorised.pose
            table = detect_table(frame.cloud, method or self.settings.method, Constraint(), reference=reference)
            if table is None:
                return None
            height = float(table.pose[2, 3])
            if memorised is None:
                return TableEstimate(name, table.pose, table.size, height, 0.0, detail=table)
            return TableEstimate(name, table.pose, tuple(memorised.size), height,
                                 table_offset(table, memorised), detail=table)

    # -- objects ----------------------------------------------------------------------

    def detect_objects(self, observation: Observation, table: TableEstimate) -> list[SceneObject]:
        """Objects standing on the table, nearest the camera first; ids ``obj1``, ``obj2``..."""
        with self._lock:
            frame = self.frame(observation)
            found = extract_objects(frame.cloud, _table(table), frame.registration, self.settings.extraction,
                                    frame.nir)
            out = []
            for k, obj in enumerate(found):
                obj.meta["stamp"] = observation.stamp       # which observation its masks belong to
                obj.meta["partial"] = partial(obj, frame)   # cut by the image border
                obj.meta["table_pose"] = table.pose         # where the table frame stood in this observation
                out.append(scene_object(f"obj{k + 1}", obj))
            return out

    def recognizer(self) -> Recognizer | None:
        """A recognizer over the learned objects (rebuilt when they change), None if there are none."""
        with self._lock:
            key = tuple((o.name, o.views) for o in self.db.objects())
            if not any(views for _, views in key):
                return None
            if key != self._recognizer_key:
                self._recognizer = self.db.recognizer(self.settings.matching)
                self._recognizer_key = key
            return self._recognizer

    def recognize(self, observation: Observation, objects: Sequence[SceneObject], table: str) -> list[SceneObject]:
        """Each object known (label, target, in place) or unknown (label None), with a confidence.

        Every learned object stands on the table at most once, so labels are
        assigned jointly (:func:`assign`): when two objects both look most
        like the learned mug, the likelier one is the mug and the other is
        judged on what else it could be. Raises :class:`PerceptionError` if
        no object was ever learned.
        """
        with self._lock:
            recognizer = self.recognizer()
            if recognizer is None:
                raise PerceptionError(f"no object is learned in {self.db.path}: run learn_table (or "
                                      f"learn_object) on the tidy table first")
            frame = self.frame(observation)
            extractor = self.db.extractor()
            names = [str(n) for n in recognizer.views.objects]
            choice = np.full((len(objects), len(names)), -np.inf)
            verdicts = np.zeros((len(objects), len(names)))
            for i, obj in enumerate(objects):
                detail = _detail(obj, observation)
                if detail.color_mask is None or not detail.color_mask.any():
                    detail.meta["recognition"] = None      # hidden from the colour camera: cannot tell
                    continue
                features = extractor.of_object(frame.color, detail)
                detail.meta["recognition"] = recognizer.recognize(features)
                choice[i], verdicts[i] = object_scores(recognizer, features)
            heights = {r.name: r.meta.get("height") for r in self.db.objects()}
            for i, obj in enumerate(objects):
                other = ~height_fits(obj.size[2], [heights.get(n) for n in names], self.settings.height_tolerance)
                choice[i, other], verdicts[i, other] = -np.inf, 0.0
            for i, j in self._taken(observation, objects, names, table, verdicts):
                verdicts[i, j] = 0.0          # ruled out, as surely as anything unlike it (choice stays: seen)
            threshold = self.settings.matching.unknown_threshold
            labels, confidences = assign(choice, verdicts, threshold)
            for i, obj in enumerate(objects):       # partly out of view: whatever it looks like, look again
                obj.detail.meta["partial"] = partial(obj.detail, frame)
                if obj.detail.meta["partial"]:
                    confidences[i] = 0.0
            seen = [dataclasses.replace(obj, label=None if j is None else names[j],
                                        likelihood=float(verdicts[i, j]) if j is not None else
                                        float(verdicts[i].max(initial=0.0)),
                                        confidence=c, target=None, in_place=None)
                    for i, (obj, j, c) in enumerate(zip(objects, labels, confidences))]
            seen = self.place(self._recall(seen, observation.stamp, table, heights), self.db.layout(table))
            s = self.settings
            for o in seen:
                if o.target is not None and o.confidence >= s.recall_confidence and \
                        math.dist(o.position, o.target[:2]) <= s.position_tolerance:
                    self._placed[(table, o.label)] = Sighting(observation.stamp, table, o.label,
                                                              tuple(o.position), o.confidence, o.reach)
            return seen

    def _taken(self, observation: Observation, objects: Sequence[SceneObject], names: list[str],
               table: str, verdicts: np.ndarray) -> list[tuple[int, int]]:
        """(object, learned object) pairs ruled out: a known object a view surely saw at its place in the
        last ``placed_window`` s is not also elsewhere.

        One view sees only part of the table: a grey spray cap seen where the
        grey cup's place is out of view looks most like the cup, and would be
        carried to the cup's place, onto the cup. The robot moves nothing that
        stands at its place, so such a sighting holds until a view sees the
        place empty (the object was moved by someone else). "Elsewhere" is
        beyond both footprints from that sighting: a long box seen split in
        two keeps its name on both halves. When this view shows what stands at
        the place whole, and an object elsewhere that looks more like the known
        one (``verdicts``, by ``placed_doubt``), the sighting was of a
        look-alike (a crushed can the robot itself carried to a jar's place),
        and the view decides: the memory must not hide the jar for good.
        """
        s = self.settings
        self._placed = {k: g for k, g in self._placed.items() if 0.0 <= observation.stamp - g.stamp <= s.placed_window}
        out = []
        for j, name in enumerate(names):
            g = self._placed.get((table, name))
            if g is None:
                continue
            apart = [math.dist(o.position, g.position) > s.association + g.reach + o.reach for o in objects]
            if all(apart) and objects and _seen_empty(observation, objects, g.position):
                del self._placed[(table, name)]
                continue
            here = [verdicts[i, j] for i, far in enumerate(apart) if not far and not objects[i].partial]
            doubted = max(here, default=-np.inf) + s.placed_doubt
            out += [(i, j) for i, far in enumerate(apart) if far and not (here and verdicts[i, j] >= doubted)]
        return out

    def put_in_place(self, table: str, obj: SceneObject, stamp: float) -> None:
        """The robot has just put known ``obj`` at its place (its ``target``): as good as a sighting
        there at ``stamp``, if it was recognised as surely as a sighting must be. The place may be
        out of every later view, and a look-alike elsewhere would be carried onto it."""
        if obj.label is None or obj.target is None or obj.confidence < self.settings.recall_confidence:
            return
        with self._lock:
            self._placed[(table, obj.label)] = Sighting(stamp, table, obj.label, tuple(obj.target[:2]),
                                                        obj.confidence, obj.reach)

    def forget(self) -> None:
        """Forget where known objects were seen (the scene or the learned names changed)."""
        with self._lock:
            self._sightings.clear()
            self._placed.clear()

    begin_run = forget          # a new run: what earlier runs saw may have been moved since

    def _recall(self, seen: list[SceneObject], stamp: float, table: str,
                heights: dict[str, float | None] | None = None) -> list[SceneObject]:
        """Unknown objects standing where a known one was surely seen, or put, take its label.

        A view from another angle may see a known object badly (a sliver
        beside a nearer object, its plain side): if a view at most
        ``recall_window`` s ago saw a known object here (within
        ``association``) with at least ``recall_confidence``, and this view
        gives that label to nothing else, this is that object, as sure as
        it was then (``meta["recalled"]`` holds that view's stamp). So is one
        at a known object's place where, at most ``placed_window`` s ago, the
        robot put it or a view surely saw it (:meth:`_taken`'s memory): the
        robot moves nothing off its place, and a place seen bare since is
        forgotten. Either way only when its height fits the learned object's
        (``heights``, by label). Throwing it away could not be undone.
        """
        s = self.settings
        self._sightings = [g for g in self._sightings if 0.0 <= stamp - g.stamp <= s.recall_window]
        placed = [g for g in self._placed.values() if 0.0 <= stamp - g.stamp <= s.placed_window]
        given = {o.label for o in seen if o.label}
        heights = heights or {}
        out = []
        for o in seen:
            if o.label is None and not o.partial:
                near = [g for g in self._sightings + placed if g.table == table and g.label not in given
                        and math.dist(g.position, o.position) <= s.association
                        and height_fits(o.size[2], [heights.get(g.label)], s.height_tolerance)[0]]
                if near:
                    g = max(near, key=lambda g: g.confidence)
                    o.detail.meta["recalled"] = g.stamp
                    o = dataclasses.replace(o, label=g.label, confidence=g.confidence)
                    given.add(g.label)
            out.append(o)
        self._sightings += [Sighting(stamp, table, o.label, tuple(o.position), o.confidence) for o in seen
                            if o.label and o.confidence >= s.recall_confidence]
        return out

    def place(self, objects: list[SceneObject], layout: Layout | None) -> list[SceneObject]:
        """Give each known object its memorised target and say whether it is in place.

        When one label is seen twice, the one nearer its place gets it; the
        other (and any known object the layout does not hold) gets no target.
        """
        if layout is None:
            return objects
        s = self.settings
        out = list(objects)
        for p in layout.placements:
            candidates = [i for i, o in enumerate(out) if o.label == p.name]
            if not candidates:
                continue
            best = min(candidates, key=lambda i: math.hypot(out[i].position[0] - p.x, out[i].position[1] - p.y))
            o = out[best]
            error = math.hypot(o.position[0] - p.x, o.position[1] - p.y)
            o = as_learned(o, p.yaw_period)
            ok = error <= s.position_tolerance and yaw_error(o.yaw, p.yaw, _period(p, o)) <= s.yaw_tolerance
            out[best] = dataclasses.replace(o, target=(p.x, p.y, p.yaw), target_period=p.yaw_period,
                                            in_place=bool(ok))
        return out

    # -- material ---------------------------------------------------------------------

    def material(self, observation: Observation, obj: SceneObject) -> MaterialResult:
        """The material of ``obj`` from the observation's NIR image (``obj`` must be from it)."""
        with self._lock:
            material_map = self._calibrated("_material_map", self.db.material_map, "material map")
            frame = self.frame(observation)
            detail = _detail(obj, observation)
            return material_map.classify_object(frame.cloud, frame.nir, frame.integration_time, detail.tof_mask)

    def heft(self, obj: SceneObject, mass: float, mass_sigma: float) -> dict[str, float]:
        """``obj``'s material posteriors updated by its weight for its perceived size (perception.heft)."""
        if not obj.material_posteriors:
            raise PerceptionError(f"{obj.id} has no material reading to weigh against: recognise its material first")
        with self._lock:
            heft = self._calibrated("_heft_model", self.db.heft_model, "heft model")
            return heft.fuse(dict(obj.material_posteriors), max(mass, 0.0), float(np.prod(obj.size)), mass_sigma)

    def _calibrated(self, attribute: str, load, what: str):
        """A model the database is seeded with from the shipped calibration, loaded once."""
        model = getattr(self, attribute)
        if model is None:
            model = load()
            if model is None:
                raise PerceptionError(f"{self.db.path} holds no {what}; it is seeded from the shipped "
                                      f"calibration: reinstall tablebot or use a new database")
            setattr(self, attribute, model)
        return model

    def locate(self, observation: Observation, obj: SceneObject, table: str,
               within: float | None = None) -> SceneObject | None:
        """The object of this observation standing where ``obj`` (seen in another) stands, or None."""
        return self._found_again(observation, obj, table, within, recognise=False)

    def identify(self, observation: Observation, obj: SceneObject, table: str,
                 within: float | None = None) -> SceneObject | None:
        """``obj`` found again in this observation by its place and recognised there, or None.

        The whole view is recognised (labels are assigned jointly), so a close
        look can tell a known object that a distant view took for rubbish.
        """
        return self._found_again(observation, obj, table, within, recognise=True)

    def _found_again(self, observation: Observation, obj: SceneObject, table: str, within: float | None,
                     recognise: bool) -> SceneObject | None:
        with self._lock:
            estimate = self.detect_table(observation, table)
            if estimate is None:
                return None
            found = self.detect_objects(observation, estimate)
            if not found:
                return None
            if recognise:
                found = self.recognize(observation, found, table)
            best = min(found, key=lambda o: math.dist(o.position, obj.position))
            limit = self.settings.association if within is None else within
            if math.dist(best.position, obj.position) > limit:
                return None
            return best if obj.target_period is None else as_learned(best, obj.target_period)

    # -- debris -----------------------------------------------------------------------

    def table_model(self, name: str) -> TableModel:
        model = self.db.table_model(name)
        if model is None:
            raise PerceptionError(f"table {name!r} has no learned appearance in {self.db.path}: run "
                                  f"learn_table on it while it is tidy")
        return model

    def debris(self, observation: Observation, table: TableEstimate, objects: Sequence[SceneObject],
               near_part: float = 1.0, near_edge: float = 0.0) -> list[DebrisRegion]:
        """Patches of debris on the table, outside the objects, most unlike the table first.

        ``near_part`` < 1 searches only that share of the top's depth from the
        edge nearest the camera, and ``near_edge`` > 0 leaves that many metres
        in from that edge out (:meth:`perception.table.Table.near_part`).
        """
        if not 0.0 < near_part <= 1.0:
            raise PerceptionError(f"near_part must be in (0, 1] (a share of the table's depth), got {near_part}")
        with self._lock:
            model = self.table_model(table.name)
            frame = self.frame(observation)
            details = [_detail(o, observation) for o in objects]
            top = _table(table)
            if self.settings.debris_extent_margin is not None:
                top = top.extended(table.size, self.settings.debris_extent_margin)
            top = top.near_part(frame.color_pose[:3, 3], near_part, near_edge)
            regions = model.detect(frame.cloud, top, frame.registration, frame.color, frame.nir,
                                   frame.integration_time, details)
            return [DebrisRegion(f"debris{k + 1}", tuple(float(v) for v in r.table_box), float(r.area),
                                 tuple(int(v) for v in r.color_box)) for k, r in enumerate(regions)]

    # -- the tidy check ---------------------------------------------------------------

    def layout(self, name: str) -> Layout:
        layout = self.db.layout(name)
        if layout is None:
            raise PerceptionError(f"table {name!r} has no memorised layout in {self.db.path}: run "
                                  f"learn_table on it while it is tidy")
        return layout

    def verify(self, observations: Sequence[Observation], name: str) -> tuple[TidyVerdict, list[SceneObject],
                                                                           list[DebrisRegion]]:
        """Compare what the observations show with table ``name``'s memorised layout.

        Several observations (the head poses the table was learned from)
        see more than one: each is detected, recognised and searched for
        debris, and the sightings are combined. A known object is in place
        if some view sees it in place (a view where it merges with a
        neighbour misplaces it), missing if no view recognises it, unless no
        view shows its place bare and some view sees something in front of it
        (hidden behind another object: it is taken to stand there, and named
        in ``hidden``; a place out of every view is no evidence). An unknown
        object counts as rubbish unless another view recognises a known
        object there. A debris region counts if at least half of the views
        whose visible top holds it see it too. Returns the verdict and the
        objects and debris of the first view (for its picture).
        """
        with self._lock:
            layout = self.layout(name)
            views = []
            for obs in observations:
                table = self.detect_table(obs, name)
                if table is None:
                    continue
                objects = self.recognize(obs, self.detect_objects(obs, table), name)
                views.append((table, objects, self.debris(obs, table, objects), obs))
            if not views:
                raise PerceptionError(f"table {name!r} is in none of the {len(observations)} observation(s): "
                                      f"look at it (look_at) and observe again")
            s = self.settings
            known: dict[str, SceneObject] = {}
            for _, objects, _, _ in views:
                for o in objects:
                    if o.label is None:
                        continue
                    held = known.get(o.label)
                    if held is None or (o.in_place and not held.in_place) or \
                            (bool(o.in_place) == bool(held.in_place) and o.confidence > held.confidence):
                        known[o.label] = o
            rubbish = _rubbish(views, s.association)
            layout = dataclasses.replace(layout, placements=[
                dataclasses.replace(p, yaw_period=_period(p, known[p.name])) if p.name in known else p
                for p in layout.placements])
            seen = [Seen(o.label, o.position[0], o.position[1], o.yaw) for o in known.values()]
            seen += [Seen(None, x, y) for x, y in rubbish]
            heights = {r.name: r.meta.get("height") or 0.0 for r in self.db.objects()}
            hidden = []
            for p in layout.placements:
                if p.name not in known:
                    shown = {place_seen(obs, table.pose, [o.detail.tof_mask for o in objects], (p.x, p.y),
                                        above=heights.get(p.name, 0.0) / 2) for table, objects, _, obs in views}
                    if "covered" in shown and "bare" not in shown:
                        hidden.append(p.name)
            report = compare(layout, seen, _debris_areas(views), position_tolerance=s.position_tolerance,
                             yaw_tolerance=s.yaw_tolerance, debris_tolerance=s.debris_tolerance, hidden=hidden)
            return verdict(report), views[0][1], views[0][2]

    # -- learning ---------------------------------------------------------------------

    def learn_table(self, observations: Sequence[Observation], name: str, names: Sequence[str] | None = None,
                    replace: bool = True, extent: Sequence[Observation] = (),
                    across: Sequence[Observation] = ()) -> "LearnedTable":
        """Memorise table ``name`` from observations of it while tidy (see the module docs).

        ``extent`` are further observations that count for the table's
        extent (and so its frame) only, not for its objects or its
        appearance: views from beside a long or dark table, whose far end
        the TOF camera does not reach from its near end. ``across`` count
        for the objects only: views from beside the table show objects
        that stand behind others in every view from its end (and their
        far side's grazing rim would widen the top).

        ``names`` names the objects left to right as the first observation
        shows them (all of them, or an error says how many there are);
        without it they get generated names (``red_cylinder``, ``white_box_2``).
        Objects already learned under those names are replaced when
        ``replace``; objects an earlier learning of this table stored under
        other names are removed (learning the table again would otherwise
        keep two entries for one object, and each would rival the other).
        """
        with self._lock:
            if not observations:
                raise PerceptionError("learn_table needs at least one observation of the tidy table")
            self._sightings.clear()             # the names may change
            self._placed.clear()
            first = None
            for obs in observations:
                first = detect_table(self.frame(obs).cloud, self.settings.method, Constraint())
                if first is not None:
                    break
            if first is None:
                raise PerceptionError(f"no table in any of the {len(observations)} observations: look at "
                                      f"the table (look_at) and observe again")
            views, polygons = [], []
            for obs in observations:
                t = detect_table(self.frame(obs).cloud, self.settings.method, Constraint(), reference=first.pose)
                if t is not None:
                    views.append(obs)
                    polygons.append(t.polygon)
            polygons += self._ends(extent, first, polygons)
            pose, size = union_frame(first.pose, polygons)
            tables, clusters = [], []
            for obs in views:
                whole = self._whole(obs, pose, size, tables)
                if whole is not None:
                    associate(clusters, len(tables) - 1, whole, self.settings.association)
            clusters = [c for c in unmerged(clusters) if not _phantom(c, tables)]
            front = len(tables)                 # the views the table's appearance is learned from
            clusters += self._behind(across, pose, size, tables, clusters)
            if not clusters:
                raise PerceptionError(f"no object stands on table {name!r} in any observation: learn_table "
                                      f"memorises the tidy table with its objects on it")
            order = sorted(range(len(clusters)), key=lambda i: _image_u(views[0], pose, clusters[i].position))
            if names is not None:
                if len(names) != len(clusters) or len(set(names)) != len(names):
                    where = ", ".join(f"({clusters[i].position[0]:+.2f}, {clusters[i].position[1]:+.2f})"
                                      for i in order)
                    raise PerceptionError(f"{len(names)} names given for {len(clusters)} objects on the table "
                                          f"(table-frame x, y left to right: {where}); give one distinct name "
                                          f"per object, left to right as the first observation shows them")
                chosen = {i: n for i, n in zip(order, names)}
            else:
                chosen = generated_names([clusters[i] for i in order], tables, self.db.extractor().balance)
                chosen = {order[k]: n for k, n in chosen.items()}
            extractor = self.db.extractor()
            for stale in self.db.objects():     # a table learned again: its earlier objects go
                if stale.category == f"table:{name}" and stale.name not in chosen.values():
                    self.db.remove_object(stale.name)
            learned = []
            for i, cluster in enumerate(clusters):
                features = [extractor.of_object(tables[k][0].detail.color, obj) for k, obj in cluster.members]
                self.db.add_object(chosen[i], features, category=f"table:{name}", replace=replace,
                                   meta={"table": name, "views": len(features), "height": cluster.height})
                learned.append(LearnedObject(chosen[i], cluster.centre, cluster.yaw, cluster.yaw_period,
                                             len(features)))
            samples = []
            for obs, t, found in tables[:front]:
                f = obs.detail
                samples.append(TableModel.frame_features(f.cloud, t, f.registration, f.color, f.nir,
                                                         f.integration_time, found, self.settings.table_model).values)
            model = TableModel.learn(np.concatenate(samples), self.settings.table_model)
            self.db.set_table_model(name, model)
            layout = Layout([Placement(o.name, float(o.position[0]), float(o.position[1]), float(o.yaw),
                                       float(o.yaw_period)) for o in learned], pose.tolist(),
                            {"observations": len(tables)})
            self.db.set_layout(name, layout)
            height = float(pose[2, 3])
            self.knowledge.set_table(MemorisedTable(name, pose, size, height))
            shown = [dataclasses.replace(scene_object(f"obj{i + 1}", o), label=chosen[i])
                     for i, c in enumerate(clusters) for k, o in c.members if k == 0]
            return LearnedTable(name, pose, size, height, sorted(learned, key=lambda o: o.name), len(tables),
                                tables[0][0], shown)

    def _whole(self, obs: Observation, pose: np.ndarray, size, tables: list) -> list[TableObject] | None:
        """The objects ``obs`` shows whole on the top (``pose``, ``size``); the view joins ``tables``.
        None: the table is not found in it."""
        frame = self.frame(obs)
        t = detect_table(frame.cloud, self.settings.method, Constraint(), reference=pose)
        if t is None:      # seen with the first frame as reference: rarely lost now, but possible
            return None
        found = extract_objects(frame.cloud, t, frame.registration, self.settings.extraction, frame.nir)
        tables.append((obs, t, found))
        return [o for o in found if o.color_mask is not None and o.color_mask.any()
                and not partial(o, frame) and _on(o.position, size)]

    def _behind(self, across: Sequence[Observation], pose: np.ndarray, size, tables: list,
                clusters: list[_Cluster]) -> list[_Cluster]:
        """The objects the views from beside the table (``across``) add to ``clusters`` (those they also
        see get these views).

        From beside the table the far objects lie at a grazing angle: a tall box's edge comes out as a
        slice of its own, centimetres off, and two neighbours as one. An object only these views show
        counts when it is no slice of an object the other views learned (its centre outside their
        footprints, grown by ``association``) and no two of those stand in its footprint (kept
        whole, these views gave seeds 11, 17 and 18 of the cleaning benchmark slices learned as
        objects, and a box dropped as a merge of two of its slices).
        """
        within = self.settings.association
        found = list(clusters)
        for obs in across:
            whole = self._whole(obs, pose, size, tables)
            if whole is not None:
                associate(found, len(tables) - 1, whole, within)
        return [c for c in found[len(clusters):]
                if not any(_inside(k.typical, c.position, within) for k in clusters)
                and sum(_inside(c.typical, k.position, 0.01) for k in clusters) < 2]

    def _ends(self, extent: Sequence[Observation], first: Table, polygons: list[np.ndarray]) -> list[np.ndarray]:
        """The top each of ``extent`` sees, in ``first``'s frame, for the length only: cut to the width
        the ``polygons`` show (from beside the table, its far side lies at a grazing angle whose rim
        pixels widen the top).

        A view of an end shows more floor and wall than top: the plane is looked for among the
        points near the height already learned, or it is not found at all.
        """
        if not (extent and polygons):
            return []
        height, band = float(first.pose[2, 3]), 0.05
        near_top = Constraint(offset_range=(height - band, height + band))
        seen = np.concatenate(polygons)[:, 1]
        out = []
        for obs in extent:
            cloud = self.frame(obs).cloud
            with np.errstate(invalid="ignore"):
                near = cloud.valid & (np.abs(cloud.world[..., 2] - height) < band)
            t = detect_table(dataclasses.replace(cloud, valid=near), self.settings.method, near_top,
                             reference=first.pose)
            if t is not None:
                out.append(np.column_stack([t.polygon[:, 0], np.clip(t.polygon[:, 1], seen.min(), seen.max())]))
        return out

    def learn_object(self, observations: Sequence[Observation], name: str, table: str | None = None,
                     near: tuple[float, float] | None = None, replace: bool = False) -> int:
        """Add object ``name`` to the database from its views; returns how many views it got.

        In each observation the object is the one nearest ``near`` (a point
        in the frame of the memorised ``table``) or, without ``near``, the
        largest on the table.
        """
        with self._lock:
            extractor = self.db.extractor()
            features, heights, skipped = [], [], 0
            for obs in observations:
                frame = self.frame(obs)
                if table:
                    estimate = self.detect_table(obs, table)
                    t = None if estimate is None else estimate.detail
                else:
                    t = detect_table(frame.cloud, self.settings.method, Constraint())
                found = [] if t is None else [o for o in extract_objects(
                    frame.cloud, t, frame.registration, self.settings.extraction, frame.nir)
                    if o.color_mask is not None and o.color_mask.any()]
                if not found:
                    skipped += 1
                    continue
                if near is not None:
                    obj = min(found, key=lambda o: math.dist(o.position, near))
                else:
                    obj = max(found, key=lambda o: len(o.points))
                features.append(extractor.of_object(frame.color, obj))
                heights.append(float(obj.size[2]))
            if not features:
                raise PerceptionError(f"object {name!r}: none of the {len(observations)} observations showed an "
                                      f"object on a table; put it on the table in view and observe again")
            self.db.add_object(name, features, replace=replace, meta={"views": len(features), "skipped": skipped,
                                                                       "height": float(np.median(heights))})
            return len(features)

    # -- pictures ---------------------------------------------------------------------

    def annotate(self, observation: Observation, objects: Sequence[SceneObject] = (),
                 debris: Sequence[DebrisRegion] = (), title: str = "") -> bytes:
        """PNG of the observation's colour image with the objects and debris drawn on it."""
        return annotate(self.frame(observation).color, objects, debris, title)

    def close(self) -> None:
        """Nothing of its own to release (the knowledge service owns the database)."""


# ----------------------------------------------------------------------------- values

@dataclass(frozen=True)
class Sighting:
    """A known object surely seen: where (table frame), when (the observation's stamp), how sure."""

    stamp: float
    table: str
    label: str
    position: tuple[float, float]
    confidence: float
    reach: float = 0.0              # m from its centre to its footprint's corners


def _seen_empty(observation: Observation, objects: Sequence[SceneObject], xy: tuple[float, float]) -> bool:
    """Does this view (its objects) show the table-frame point ``xy`` bare (:func:`_bare`)?"""
    table_pose = objects[0].detail.meta.get("table_pose")
    return table_pose is not None and _bare(observation, table_pose, [o.detail.tof_mask for o in objects], xy)


def _bare(observation: Observation, table_pose: np.ndarray, masks: Sequence[np.ndarray], xy: tuple[float, float],
          above: float = 0.0) -> bool:
    """Does the observation show the table-frame point ``xy`` bare (:func:`place_seen`)?"""
    return place_seen(observation, table_pose, masks, xy, above) == "bare"


def place_seen(observation: Observation, table_pose: np.ndarray, masks: Sequence[np.ndarray],
               xy: tuple[float, float], above: float = 0.0, margin: int = 8, depth_tolerance: float = 0.03) -> str:
    """What the observation shows at the table-frame point ``xy``: ``"bare"`` top, ``"covered"`` (by one
    of the view's object ``masks``, or a TOF return nearer than the top: something stands there or in
    front of it), or ``"unseen"`` (outside the TOF image, which objects are found in, or at its
    border, or no return at all).

    The TOF's ray is the one through the point ``above`` the top: from a distant, low view a can's
    foot and the top around it are at one depth, the ray through its middle tells them apart. A dark
    top's far end returns nothing (seed 16's cans, 1.1 m off on walnut, were taken for phantoms when
    a place there counted as bare).
    """
    frame = observation.detail
    point = table_pose @ np.array([xy[0], xy[1], above, 1.0])
    local = np.linalg.inv(frame.tof_pose) @ point
    if local[2] <= 0:
        return "unseen"
    k = frame.tof_intrinsics
    u, v = int(k.fx * local[0] / local[2] + k.cx), int(k.fy * local[1] / local[2] + k.cy)
    if not (margin <= u < k.width - margin and margin <= v < k.height - margin):
        return "unseen"
    if any(m[v, u] for m in masks):
        return "covered"
    origin = np.linalg.inv(table_pose) @ frame.tof_pose[:, 3]         # the camera in the table frame
    if origin[2] <= above:
        return "unseen"
    depth = frame.depth[v, u]
    if not np.isfinite(depth):
        return "unseen"
    top = local[2] * origin[2] / (origin[2] - above)        # the ray's depth where it meets the top plane
    return "bare" if depth >= top - depth_tolerance else "covered"


def _phantom(cluster: _Cluster, tables: Sequence[tuple[Observation, Table, list[TableObject]]],
             bare_views: int = 2) -> bool:
    """Seen in one observation only, while at least ``bare_views`` others show its place bare: a
    fragment or noise (a long box's far end split off in one view, a speck), not an object. Learned,
    it would never be seen again, and every later check of the table would find it missing. An
    object the others do not show because a nearer one hides it is kept."""
    seen_in = {k for k, _ in cluster.members}
    if len(seen_in) > 1:
        return False
    bare = sum(_bare(obs, t.pose, [o.tof_mask for o in found], cluster.position, above=cluster.height / 2)
               for k, (obs, t, found) in enumerate(tables) if k not in seen_in)
    return bare >= bare_views


@dataclass
class LearnedObject:
    name: str
    position: tuple[float, float]        # table frame
    yaw: float
    yaw_period: float
    views: int


@dataclass
class LearnedTable:
    name: str
    pose: np.ndarray
    size: tuple[float, float]
    height: float
    objects: list[LearnedObject]
    observations: int                    # observations in which the table was found
    first: Observation | None = None     # the first of them, and the objects it shows, named
    shown: list[SceneObject] = field(default_factory=list)


def shape_of(yaw_period: float) -> str:
    """A footprint's shape for planning and names: round ones and mugs are cylinders, the rest boxes."""
    return "cylinder" if yaw_period in (0.0, TURN) else "box"


def scene_object(object_id: str, obj: TableObject) -> SceneObject:
    length, width, height = (float(v) for v in obj.size)
    return SceneObject(object_id, (float(obj.position[0]), float(obj.position[1])), float(obj.yaw),
                       (length, width, height), shape_of(obj.yaw_period),
                       color_box=None if obj.color_box is None else tuple(int(v) for v in obj.color_box),
                       yaw_period=float(obj.yaw_period), detail=obj)


def object_scores(recognizer: Recognizer, features) -> tuple[np.ndarray, np.ndarray]:
    """Per learned object: the log likelihood that picks it, and the verdict likelihood that accepts it.

    As ``Recognizer.recognize``: adaptive weights choose, and the verdict is
    judged with the same weights or with equal ones (``unknown_weighting``).
    """
    m = recognizer.matching
    d = recognizer.distances(features)
    w = recognizer.weights(d)
    starts = recognizer.views.starts
    choose = np.maximum.reduceat(recognizer.log_likelihoods(d, w), starts)
    if m.unknown_weighting == "fixed" and m.weighting == "adaptive":
        equal = {c: 1.0 / len(m.cues) for c in m.cues}
        return choose, np.exp(np.maximum.reduceat(recognizer.log_likelihoods(d, equal), starts))
    return choose, np.exp(choose)


def height_fits(height: float, learned: Sequence[float | None], tolerance: float) -> np.ndarray:
    """Which learned objects a seen one of ``height`` can be: the objects stand upright (the mess only
    turns them about the vertical) and the TOF measures a top within millimetres, so an object of
    another height is another object, whatever its colour says (objects learned without a height: any).
    """
    return np.array([h is None or abs(height - h) <= tolerance for h in learned], dtype=bool)


def assign(choice: np.ndarray, verdicts: np.ndarray, threshold: float) -> tuple[list[int | None], list[float]]:
    """Labels for seen objects (rows) among learned ones (columns), each learned object used once.

    ``choice`` holds log likelihoods (-inf: no view of the object), and a
    pair is allowed when its verdict reaches ``threshold``; the assignment
    maximises the summed log likelihood of the pairs made (Hungarian
    method). Returns each row's column (None: unknown) and its confidence
    (:func:`certainty` of the verdict, lowered by the margin over the row's
    runner-up and over any other row that wanted the same object).
    """
    from scipy.optimize import linear_sum_assignment

    n, m = choice.shape
    labels: list[int | None] = [None] * n
    confidences = [0.0] * n
    if n == 0 or m == 0:
        return labels, confidences
    allowed = (verdicts >= threshold) & np.isfinite(choice)
    if allowed.any():
        floor = float(choice[allowed].min())
        gain = np.where(allowed, choice - floor + 1.0, 0.0)     # positive for allowed pairs, 0 otherwise
        rows, cols = linear_sum_assignment(gain, maximize=True)
        for i, j in zip(rows, cols):
            if allowed[i, j]:
                labels[i] = int(j)
    for i in range(n):
        if not np.isfinite(choice[i]).any():
            continue                                            # not seen in colour: confidence 0
        j = labels[i]
        if j is not None:
            v = verdicts[i, j]
            runner_up = np.max(np.delete(verdicts[i], j), initial=0.0)
            rival = np.max(np.delete(verdicts[:, j], i), initial=0.0)
            confidences[i] = min(certainty(v, threshold), 1.0 - runner_up / v, 1.0 - min(rival / v, 1.0))
        else:
            best = int(np.argmax(verdicts[i]))
            v = verdicts[i, best]
            if v < threshold:
                confidences[i] = certainty(v, threshold)
            else:                       # it lost its object to a likelier one: how clearly?
                winner = max(verdicts[k, best] for k in range(n) if labels[k] == best)
                confidences[i] = max(0.0, 1.0 - v / winner)
    return labels, [float(max(0.0, min(1.0, c))) for c in confidences]


def certainty(verdict: float, threshold: float) -> float:
    """How far a verdict likelihood lies from the unknown threshold, 0-1, in log likelihood.

    ``|ln(v / t)| / ln(1 / t)``: 0 at the threshold, 1 at v = 1 (certainly
    that object) and at v = t^2 (certainly none of them).
    """
    v = max(float(verdict), 1e-300)
    return float(min(1.0, abs(math.log(v / threshold)) / math.log(1.0 / threshold)))


def _rubbish(views, within: float) -> list[tuple[float, float]]:
    """Where unknown objects stand, one place per object seen in any view, unless a view knows it.

    An unknown sighting inside the footprint of a known object of another
    view is that object, split or merged differently in this view.
    """
    places: list[list[tuple[float, float]]] = []
    for _, objects, _, _ in views:
        for o in objects:
            if o.label is not None:
                continue
            group = next((g for g in places if math.dist(np.mean(g, axis=0), o.position) <= within), None)
            if group is None:
                places.append([o.position])
            else:
                group.append(o.position)
    knowns = [o.detail for _, objects, _, _ in views for o in objects if o.label is not None]
    out = []
    for group in places:
        xy = tuple(float(v) for v in np.mean(group, axis=0))
        if not any(_inside(k, xy, 0.01) for k in knowns):
            out.append(xy)
    return out


def _debris_areas(views) -> list[float]:
    """Debris regions seen by at least half of the views whose visible top holds them (their median areas)."""
    regions: list[list[DebrisRegion]] = []
    for _, _, debris, _ in views:
        for d in debris:
            group = next((g for g in regions if any(_overlap(d.box, e.box) for e in g)), None)
            if group is None:
                regions.append([d])
            else:
                group.append(d)
    out = []
    for group in regions:
        box = group[0].box
        centre = np.array([[(box[0] + box[2]) / 2, (box[1] + box[3]) / 2]])
        covering = sum(bool(table.detail.contains(centre)[0]) for table, _, _, _ in views)
        if 2 * len(group) >= max(1, covering):
            out.append(float(np.median([d.area for d in group])))
    return out


def _overlap(a, b) -> bool:
    return a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3]


def verdict(report: TidyReport) -> TidyVerdict:
    return TidyVerdict(report.tidy, report.score, [m.name for m in report.out_of_place], list(report.missing),
                       len(report.rubbish), report.debris_area, list(report.hidden), detail=report)


def table_offset(table: Table, memorised: MemorisedTable) -> float:
    """How far the top seen lies outside the memorised rectangle (m), or off its height.

    ``table`` must be detected with the memorised pose as reference, so its
    polygon is in the memorised frame. A part of the table that is not in
    view cannot show an offset: only what sticks out counts.
    """
    half = np.asarray(memorised.size, float) / 2
    poly = np.asarray(table.polygon, float)
    outside = np.maximum(np.abs(poly) - half, 0.0)
    sideways = float(np.hypot(outside[:, 0], outside[:, 1]).max()) if len(poly) else 0.0
    return max(sideways, abs(float(table.pose[2, 3]) - memorised.height))


def union_frame(pose: np.ndarray, polygons: Sequence[np.ndarray]) -> tuple[np.ndarray, tuple[float, float]]:
    """The table frame and size of the union of visible tops (polygons in the frame ``pose``).

    Origin at the centre of their minimum-area rectangle, x along its long
    side, the direction closer to the map's x (as ``perception.table``).
    """
    pts = np.concatenate([np.asarray(p, np.float32) for p in polygons])
    (cx, cy), (w, h), angle = cv2.minAreaRect(pts)
    theta = math.radians(angle) if w >= h else math.radians(angle + 90.0)
    out = pose @ _planar(cx, cy, theta)
    x = out[:3, 0]
    if x[0] < -1e-9 or (abs(x[0]) <= 1e-9 and x[1] < 0):
        out = out @ _planar(0.0, 0.0, math.pi)
    return out, (float(max(w, h)), float(min(w, h)))


@dataclass
class _Cluster:
    """One object of the table, as seen in several observations: (observation index, object)."""

    members: list[tuple[int, TableObject]] = field(default_factory=list)

    @property
    def position(self) -> tuple[float, float]:
        """Where the views see it, on average: what later views are associated by."""
        xy = np.mean([o.position for _, o in self.members], axis=0)
        return float(xy[0]), float(xy[1])

    @property
    def centre(self) -> tuple[float, float]:
        """Its place as learned: the members' positions averaged, each weighted by its footprint's
        area, as a view that shows more of the object places it better (from the table's end a box
        shows a strip of its near side, centred centimetres short of its centre: seed 24's tea box
        was learned 3.3 cm off). Association keeps the plain mean, so which views make one object
        is as before."""
        xy = np.average([o.position for _, o in self.members], axis=0,
                        weights=[_footprint_area(o) for _, o in self.members])
        return float(xy[0]), float(xy[1])

    @property
    def typical(self) -> TableObject:
        """The member whose footprint is the median one, moved to the cluster's position."""
        ranked = sorted(self.members, key=lambda m: m[1].size[0])
        member = ranked[len(ranked) // 2][1]
        return dataclasses.replace(member, position=np.asarray(self.position), yaw=self.yaw,
                                   yaw_period=self.yaw_period)

    @property
    def length(self) -> float:
        return float(np.median([o.size[0] for _, o in self.members]))

    @property
    def height(self) -> float:
        return float(np.median([o.size[2] for _, o in self.members]))

    @property
    def yaw_period(self) -> float:
        """The object's symmetry (:meth:`_symmetry`)."""
        return self._symmetry()[0]

    def _symmetry(self) -> tuple[float, list[TableObject] | None]:
        """The object's symmetry, and the views whose tops' headings give its yaw (None: the views the
        symmetry's own rule names, :attr:`yaw`).

        Its footprints' (:meth:`_footprint_period`), unless they call it round
        or square and either its tops agree on an oblong box's heading
        (:meth:`_tops_agree`) or the views that see the most of it see it
        oblong (:meth:`_longest`); or they call it round and its tops agree on
        a square box's. A tea box (7 x 12 cm, 7 cm tall) with its long side
        across the line of sight from the table's end has footprints of 13 x
        12 cm, its tall near side stretching them towards the camera: seed 7's,
        square in two views, was learned square, 89 deg off; its five tops
        agreed within 1.2 deg. Seed 42's, half hidden from the table's end, was
        a 7-8 cm square there and 12-13 cm long from beside the table. A 7 cm
        carton's tall sides make its footprints hardly longer than wide, and a
        cube seen corner-on smears round: of the 21 square boxes of the
        learning benchmark's seeds 0-49, 11 were learned round.
        """
        period = self._footprint_period()
        if period in (0.0, math.pi / 2):
            if self._tops_agree(math.pi):
                return math.pi, self._whole_tops()
            longest = self._longest()
            if (len(longest) >= 2 and all(o.yaw_period == math.pi for o in longest)
                    and _spread([o.box_yaw for o in longest], math.pi) <= YAW_NOISE):
                return math.pi, longest
        if period == 0.0 and self._tops_agree(math.pi / 2):
            return math.pi / 2, self._whole_tops()
        return period, None

    def _longest(self) -> list[TableObject]:
        """The views from another side that see the object clearly longer than most do, and so see more
        of it (the others see a part: an object in front hides the rest): their footprints at least
        LONGEST_SHARE of the longest and LONGEST_GAIN times the median one, their lines of sight
        HINT_SIGHTS from the others' at least. From the same side a longer footprint is a smear: seed
        2's cube was 13.8 and 11.2 cm long in two views from the table's end, 7.7-8.4 in three."""
        views = [o for _, o in self.members if o.yaw_period != TURN]
        if not views:
            return []
        longest = max(o.size[0] for o in views)
        median = float(np.median([o.size[0] for o in views]))
        chosen = [o for o in views if o.size[0] >= max(LONGEST_SHARE * longest, LONGEST_GAIN * median)]
        others = [o for o in views if all(o is not c for c in chosen)]
        if not others:
            return []
        sight = _circular_mean([o.sight for o in others], TURN)
        return chosen if all(abs(wrap_yaw(o.sight - sight, TURN)) >= HINT_SIGHTS for o in chosen) else []

    def _footprint_period(self) -> float:
        """The footprints' symmetry: a whole turn if the views show a handle (:meth:`_handle_views`);
        else the most seen, unless its yaw cannot be trusted (then 0, round).

        One view's handle among several is not enough: a block's corner once passed for one, and
        the block was turned 70 deg to face it.

        A round thing's footprint is often not quite round in one view (part
        of it hidden), so it is round if a third of the views saw it round,
        if the views that saw a heading disagree on it, or if it is hardly
        longer than wide (the catalogue's boxes are square, or 1.5 times
        longer than wide). But a cube seen corner-on looks round too, in
        some views (seed 34's in two of six: learned round, it was put back
        34 deg off), so more views seeing it square outvote those (a can's
        top rarely looks square: ``perception.heading``).
        """
        if self._handle_views():
            return TURN     # a handle seen, and seen alike: no round thing shows one (perception.heading)
        periods = [float(o.yaw_period) for _, o in self.members if o.yaw_period != TURN]
        round_, square = periods.count(0.0), periods.count(math.pi / 2)
        if not periods or (3 * round_ >= len(periods) and square <= round_):
            return 0.0
        period = max(set(periods), key=periods.count)
        headed = [o.yaw for o in self._headed(period)]
        if len(headed) > 1 and _spread(headed, period) > YAW_NOISE:
            return 0.0      # its yaw is not seen alike from two views: a round thing's partial footprint
        if period == math.pi and np.median([o.size[0] / max(o.size[1], 1e-6) for _, o in self.members]) < 1.3:
            return 0.0      # hardly longer than wide: the yaw of such a footprint is noise
        return period

    def _handle_views(self) -> list[tuple[float, TableObject]]:
        """The views that show a handle and their directions of it: two views' handles that agree (or
        the one view's there is), else the hints (``perception.heading``) of HINT_VIEWS views that agree
        and see it from lines of sight HINT_SIGHTS apart at least; none if the views do not make a mug.

        A handle that points at the camera is seen edge-on: seed 4's red mug showed 3-15 points of it
        in each of five views, too few (or on a top the handle rules skip) in all, and was learned a
        box turned 175 deg; the five hints agree within 7 deg, from the table's end and its side. The
        sides matter: what one corner of a box shows alike to views along one line of sight is not a
        handle.
        """
        handled = [(o.yaw, o) for _, o in self.members if o.yaw_period == TURN]
        if len(handled) >= min(2, len(self.members)) and _spread([y for y, _ in handled], TURN) <= YAW_NOISE:
            return handled
        hinted = [(o.handle_hint, o) for _, o in self.members if o.handle_hint is not None]
        if (len(hinted) >= HINT_VIEWS and _spread([y for y, _ in hinted], TURN) <= YAW_NOISE
                and _span([o.sight for _, o in hinted]) >= HINT_SIGHTS):
            return hinted
        return []

    def _tops_agree(self, period: float) -> bool:
        """Whether the views' tops agree on a box's heading modulo ``period`` that the line of sight
        does not explain.

        The top's rectangle (``box_yaw``) of a box has the box's heading from
        every side; a round top's lines up with the line of sight instead, so
        from views along one direction a can's agree too (seed 17's lemon
        can: within 1 deg over five views, each within 2 deg of its line of
        sight). So the tops must agree in the table frame, and either not
        line up with the lines of sight or agree three times better than
        their angles to them (seed 6's tall cup: 2.5 deg against 5.5; seed
        9's cube, whose nearer views saw it along a diagonal: 3.7 against 12).
        Modulo a half turn a square top's long side is the one noise makes
        longer: no cube's or carton's tops of 24 seeds agreed so, every
        oblong box's did (within 0.6-5.5 deg). All the whole tops must agree:
        letting a third of them disagree made six cubes and cartons oblong,
        a ball and a jar oblong boxes and a vase and a bottle square ones.
        """
        members = self._whole_tops()
        if len(members) < TOPS_VIEWS:
            return False
        spread = _spread([o.box_yaw for o in members], period)
        along = [o.box_yaw - o.sight for o in members]
        return spread <= TOPS_NOISE and (
            abs(_circular_mean(along, period)) > SIGHT_ALIGNED or 3 * spread < _spread(along, period))

    def _whole_tops(self) -> list[TableObject]:
        """The members whose top fills as much of its rectangle as a disc does at least: one filling
        less is a part of a top (a carton's corner seen alone), whose rectangle has no heading."""
        return [o for _, o in self.members if o.top_fill >= DISC]

    def _headed(self, period: float) -> list[TableObject]:
        """The members whose yaw means something modulo ``period``: not a round view's (its yaw is a
        placeholder 0), nor a square view's when the object is oblong (its yaw is modulo a quarter turn)."""
        return [o for _, o in self.members if o.yaw_period not in (0.0, TURN) and o.yaw_period >= period]

    @property
    def yaw(self) -> float:
        """Circular mean of the members' yaws modulo the object's symmetry (0 for round things), each
        weighted by its footprint's area, as :attr:`centre` is: a strip of a box's near side has the
        heading of that side, which may be its short one (seed 24's tea box: strips at 5 deg, the
        views that saw most of it at 43, as it stands; the even mean was 22, this 31).

        A mug's is that of the views that saw its handle (or a hint of it): the
        others' yaw is noise. A box known by its tops has its tops' heading.
        """
        period, members = self._symmetry()
        if members is not None:
            return _circular_mean([o.box_yaw for o in members], period, [_footprint_area(o) for o in members])
        if period <= 0:
            return 0.0
        if period == TURN:
            handled = self._handle_views()
            return _circular_mean([y for y, _ in handled], TURN, [_footprint_area(o) for _, o in handled])
        members = self._headed(period)
        return _circular_mean([o.yaw for o in members], period, [_footprint_area(o) for o in members])


def _footprint_area(obj: TableObject) -> float:
    """How much of an object a view shows, for weighting that view (m^2, never 0)."""
    return max(float(obj.size[0] * obj.size[1]), 1e-6)


YAW_NOISE = math.radians(20.0)     # yaws of one box's footprint seen from several views agree to within this
TOPS_VIEWS = 3                     # views of a box's tops it takes to know it by them (_Cluster._tops_agree)
TOPS_NOISE = math.radians(6.0)     # ... whose headings agree to within this (a cube's: 1-6 deg; cans': 1-30)
SIGHT_ALIGNED = math.radians(8.0)  # ... and, on average, are further than this from their lines of sight
LONGEST_SHARE = 0.8                # views of at least this share of the longest footprint see the most of it
LONGEST_GAIN = 1.3                 # ... when they are this many times the median footprint (_Cluster._longest)
HINT_VIEWS = 3                     # views whose handle hints agree that make a mug (_Cluster._handle_views)
HINT_SIGHTS = math.radians(45.0)   # ... seen from lines of sight at least this far apart


def _circular_mean(angles: Sequence[float], period: float, weights: Sequence[float] | None = None) -> float:
    """The (weighted) circular mean of angles modulo ``period``, in [-period / 2, period / 2]."""
    k = 2 * math.pi / period
    w = np.ones(len(angles)) if weights is None else np.asarray(weights, dtype=float)
    a = k * np.asarray(angles, dtype=float)
    return float(math.atan2(float(np.sum(w * np.sin(a))), float(np.sum(w * np.cos(a)))) / k)


def _span(angles: Sequence[float]) -> float:
    """The widest angle (rad, at most pi) between two of ``angles``."""
    return max((abs(wrap_yaw(a - b, 2 * math.pi)) for a in angles for b in angles), default=0.0)


def _spread(yaws: Sequence[float], period: float) -> float:
    """Circular standard deviation (rad) of angles modulo ``period``."""
    k = 2 * math.pi / period
    c = float(np.mean(np.cos(k * np.asarray(yaws))))
    s_ = float(np.mean(np.sin(k * np.asarray(yaws))))
    r = min(1.0, math.hypot(c, s_))
    return math.sqrt(-2.0 * math.log(max(r, 1e-12))) / k


def associate(clusters: list[_Cluster], index: int, found: Sequence[TableObject], within: float) -> None:
    """Add observation ``index``'s objects to the clusters they stand in (nearest pairs first).

    A detection joins a cluster closer than ``within``, or than half the
    longer side of the smaller of the two footprints: two things whose
    centres are that close would overlap, so they are one (a plate's rim
    seen from two sides gives centres centimetres apart).
    """
    pairs = sorted((math.dist(o.position, c.position), i, j) for i, o in enumerate(found)
                   for j, c in enumerate(clusters))
    taken_objects, taken_clusters = set(), set()
    for d, i, j in pairs:
        reach = max(within, 0.5 * min(found[i].size[0], clusters[j].length))
        if d > reach or i in taken_objects or j in taken_clusters:
            continue
        clusters[j].members.append((index, found[i]))
        taken_objects.add(i)
        taken_clusters.add(j)
    for i, o in enumerate(found):
        if i not in taken_objects:
            clusters.append(_Cluster([(index, o)]))


def partial(obj: TableObject, frame: Frame, margin: int = 2) -> bool:
    """Whether the object touches the border of the TOF or colour image (partly out of view)."""
    def touches(box, width, height):
        return box is not None and (box[0] <= margin or box[1] <= margin or box[2] >= width - margin
                                    or box[3] >= height - margin)
    return touches(obj.tof_box, frame.tof_intrinsics.width, frame.tof_intrinsics.height) or \
        touches(obj.color_box, frame.color_intrinsics.width, frame.color_intrinsics.height)


def unmerged(clusters: list[_Cluster], grow: float = 0.01) -> list[_Cluster]:
    """The clusters without the detections that span two others (objects merged in one view).

    Seen from one place, two objects can come out as one detection (the
    nearer one's shadow swallows the farther); seen from elsewhere they are
    two. A detection whose footprint (grown by ``grow``) holds the positions
    of two or more other clusters is such a merge, and is dropped; a cluster
    left without detections goes.
    """
    positions = [c.position for c in clusters]
    whole = []
    for j, cluster in enumerate(clusters):
        kept = [(k, o) for k, o in cluster.members
                if sum(_inside(o, p, grow) for i, p in enumerate(positions) if i != j) < 2]
        if kept:
            whole.append(_Cluster(kept))
    # The other way round, one object can come out as two detections in a view (a cup's near
    # wall and the far inside wall seen over its rim): a cluster seen less often than another
    # whose footprint holds its position is such a fragment.
    whole.sort(key=lambda c: -len(c.members))
    out: list[_Cluster] = []
    for cluster in whole:
        if not any(len(bigger.members) > len(cluster.members) and _inside(bigger.typical, cluster.position, grow)
                   for bigger in out):
            out.append(cluster)
    return out


def as_learned(seen: SceneObject, learned_period: float) -> SceneObject:
    """``seen`` as the box it was learned to be, when this view's footprint says less of its heading.

    A cube seen with a corner towards the camera smears into a round
    footprint (the TOF's mixed pixels behind the far corner), and from the
    near side its top's rim can even pass for a handle; an oblong box with
    its long side across the line of sight looks square (a tea box's tall
    near side stretches its footprint towards the camera), and its yaw
    modulo a quarter turn may be its short side's. Its top's rectangle
    still gives its heading. Not a box learned oblong and seen round: a can
    is now and then learned as an oblong one (partial footprints that
    agree), and given its top's random heading it was turned again every
    round (seed 14's coffee can).
    """
    if seen.detail is None:
        return seen
    if (learned_period == math.pi / 2 and seen.symmetry in (0.0, TURN)) or \
            (learned_period == math.pi and seen.symmetry == math.pi / 2):
        return dataclasses.replace(seen, yaw=wrap_yaw(seen.detail.box_yaw, learned_period),
                                   yaw_period=learned_period, shape="box")
    return seen


def _period(placement: Placement, seen: SceneObject) -> float:
    """The yaw symmetry to compare with: none if the object looks round now or looked round at learning.

    One view's footprint can hide part of a round thing (and look like a
    box); a box's rarely looks round. Comparing the yaw of a round thing
    would fail it at random. A mug's yaw (a whole turn's) is compared only
    when its handle is seen now too.
    """
    if placement.yaw_period == TURN:
        return TURN if seen.symmetry == TURN else 0.0
    return 0.0 if seen.symmetry in (0.0, TURN) else placement.yaw_period


def _on(xy, size: Sequence[float], margin: float = 0.02) -> bool:
    """Whether a table-frame point lies on a top of ``size`` (grown by ``margin``)."""
    return abs(xy[0]) <= size[0] / 2 + margin and abs(xy[1]) <= size[1] / 2 + margin


def _inside(obj: TableObject, point: tuple[float, float], grow: float) -> bool:
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    dx, dy = point[0] - obj.position[0], point[1] - obj.position[1]
    along, across = c * dx + s * dy, -s * dx + c * dy
    return abs(along) <= obj.size[0] / 2 + grow and abs(across) <= obj.size[1] / 2 + grow


def generated_names(clusters: Sequence[_Cluster], tables, balance) -> dict[int, str]:
    """Stable names from each object's colour and shape (``red_cylinder``, ``white_box_2``), by index.

    The colour is read in the white-balanced image (``balance``) of the view
    that shows the object largest.
    """
    out, used = {}, {}
    for k, cluster in enumerate(clusters):
        obs_index, obj = max(cluster.members, key=lambda m: len(m[1].points))
        color = balance(tables[obs_index][0].detail.color)
        stem = f"{colour_name(color, obj.color_mask)}_{shape_of(cluster.yaw_period)}"
        used[stem] = used.get(stem, 0) + 1
        out[k] = stem if used[stem] == 1 else f"{stem}_{used[stem]}"
    return out


_HUES = ((15, "red"), (40, "orange"), (70, "yellow"), (160, "green"), (195, "cyan"), (255, "blue"),
         (290, "purple"), (335, "pink"), (360, "red"))


def colour_name(rgb: np.ndarray, mask: np.ndarray) -> str:
    """A plain colour word for the masked pixels (their median colour)."""
    r, g, b = (float(v) / 255.0 for v in np.median(rgb[mask], axis=0))
    h, s, v = colorsys.rgb_to_hsv(r, g, b)
    if v < 0.2:
        return "black"
    if s < 0.2:
        return "white" if v > 0.7 else "grey"
    if 20 <= h * 360 < 45 and v < 0.6:
        return "brown"
    return next(name for top, name in _HUES if h * 360 < top)


def _image_u(observation: Observation, table_pose: np.ndarray, xy: tuple[float, float]) -> float:
    """Where a table-frame point appears across the observation's colour image (its u, left to right)."""
    frame = observation.detail
    point = table_pose @ np.array([xy[0], xy[1], 0.0, 1.0])
    local = np.linalg.inv(frame.color_pose) @ point
    return float(frame.color_intrinsics.fx * local[0] / max(local[2], 1e-6) + frame.color_intrinsics.cx)


def _planar(x: float, y: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:2, 3] = [x, y]
    return m


def _table(estimate: TableEstimate) -> Table:
    if not isinstance(estimate.detail, Table):
        raise PerceptionError(f"table estimate {estimate.name!r} carries no detected table (detail); "
                              f"detect it with detect_table first")
    return estimate.detail


def _detail(obj: SceneObject, observation: Observation) -> TableObject:
    detail = obj.detail
    if not isinstance(detail, TableObject):
        raise PerceptionError(f"object {obj.id} carries no detection (detail); detect it with detect_objects")
    if detail.meta.get("stamp") != observation.stamp:
        raise PerceptionError(f"object {obj.id} was detected in another observation (at "
                              f"{detail.meta.get('stamp')}, this one at {observation.stamp}): detect the "
                              f"objects of this observation first")
    return detail


# ----------------------------------------------------------------------------- pictures

def png(rgb: np.ndarray) -> bytes:
    """PNG bytes of an RGB image."""
    ok, data = cv2.imencode(".png", cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError("could not encode the image as PNG")
    return data.tobytes()


KNOWN, RUBBISH, DEBRIS, UNSURE = (40, 200, 60), (255, 140, 0), (230, 40, 230), (250, 230, 40)


def annotate(rgb: np.ndarray, objects: Sequence[SceneObject] = (), debris: Sequence[DebrisRegion] = (),
             title: str = "") -> bytes:
    """PNG of ``rgb`` with boxes and labels: known objects green, rubbish orange, debris magenta."""
    image = np.ascontiguousarray(rgb).copy()
    for o in objects:
        if o.color_box is None:
            continue
        if o.known:
            colour, text = KNOWN, o.label + ("" if o.in_place is None else (" ok" if o.in_place else " moved"))
        else:
            colour = RUBBISH
            text = "rubbish" + (f" {o.material}" if o.material else "")
        _box(image, o.color_box, colour, f"{o.id} {text}")
    for d in debris:
        if d.color_box is not None:
            _box(image, d.color_box, DEBRIS, d.id)
    if title:
        _label(image, title, (6, 6), (255, 255, 255), 0.6)
    return png(image)


def _box(image: np.ndarray, box: Sequence[int], colour, text: str) -> None:
    x0, y0, x1, y1 = (int(v) for v in box)
    cv2.rectangle(image, (x0, y0), (x1 - 1, y1 - 1), colour, 2)
    _label(image, text, (x0, max(0, y0 - 16)), colour, 0.4)


def _label(image: np.ndarray, text: str, corner: tuple[int, int], colour, scale: float) -> None:
    """Text on a dark band, so that it reads on any background."""
    (w, h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    x, y = corner
    cv2.rectangle(image, (x, y), (x + w + 4, y + h + base + 4), (20, 20, 20), -1)
    cv2.putText(image, text, (x + 2, y + h + 2), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv2.LINE_AA)


# ----------------------------------------------------------------------------- the head

class HeadModel:
    """The sensor head's kinematics (from the robot's URDF): where the TOF camera looks.

    :meth:`aim` finds the pan and tilt that put a point (in the base frame)
    on the TOF camera's optical axis, by Newton steps on the point's
    normalised image coordinates; the answer is clamped to the joints'
    limits, and ``error`` says how far off the axis the point then is.
    """

    PAN, TILT = "head_pan_joint", "head_tilt_joint"

    @cached_property
    def _model(self):
        import pinocchio as pin

        from hardware.robots import urdf_path

        model = pin.buildModelFromUrdf(str(urdf_path()))
        data = model.createData()
        frame = model.getFrameId("tof_optical_frame")
        idx = {j: model.joints[model.getJointId(j)].idx_q for j in (self.PAN, self.TILT)}
        limits = {j: (float(model.lowerPositionLimit[i]), float(model.upperPositionLimit[i])) for j, i in idx.items()}
        return pin, model, data, frame, idx, limits

    @property
    def limits(self) -> dict[str, tuple[float, float]]:
        return self._model[5]

    @cached_property
    def _rates(self) -> dict[str, tuple[float, float]]:
        from hardware.dynamixel.servomap import for_robot

        return {s.joint: (s.velocity_limit, s.acceleration_limit) for s in for_robot().group("head")}

    def shortest(self, step: np.ndarray, names: Sequence[str], margin: float = 0.8) -> float:
        """Seconds a cubic move by ``step`` (per joint of ``names``) needs within ``margin`` of the limits.

        A cubic's peak speed is 1.5 step / T and its peak acceleration 6 step / T^2.
        """
        needed = 0.05
        for name, delta in zip(names, np.abs(np.asarray(step, float))):
            velocity, acceleration = self._rates[name]
            needed = max(needed, 1.5 * delta / (margin * velocity), math.sqrt(6 * delta / (margin * acceleration)))
        return float(needed)

    def camera(self, pan: float, tilt: float) -> np.ndarray:
        """The TOF optical frame's pose (4x4) in the base frame at this head pose."""
        pin, model, data, frame, idx, _ = self._model
        q = pin.neutral(model)
        q[idx[self.PAN]], q[idx[self.TILT]] = pan, tilt
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[frame].homogeneous.copy()

    def aim(self, point: Sequence[float]) -> tuple[float, float, float]:
        """(pan, tilt, error): the head pose looking at ``point`` (base frame), error in radians."""
        target = np.append(np.asarray(point, float), 1.0)
        (pan_lo, pan_hi), (tilt_lo, tilt_hi) = self.limits[self.PAN], self.limits[self.TILT]

        def off(q):
            p = np.linalg.solve(self.camera(*q), target)[:3]
            return np.array([p[0] / p[2], p[1] / p[2]]) if p[2] > 1e-6 else np.array([np.inf, np.inf])

        # start from the geometry of a camera at the pan axis
        pan0 = math.atan2(target[1], target[0] + 0.06)
        tilt0 = math.atan2(1.1 - target[2], math.hypot(target[0] + 0.06, target[1]))
        q = np.array([np.clip(pan0, pan_lo, pan_hi), np.clip(tilt0, tilt_lo, tilt_hi)])
        for _ in range(8):
            e = off(q)
            if not np.isfinite(e).all() or np.abs(e).max() < 1e-5:
                break
            jac = np.empty((2, 2))
            for k in range(2):
                dq = np.zeros(2)
                dq[k] = 1e-5
                jac[:, k] = (off(q + dq) - e) / 1e-5
            q = q - np.linalg.lstsq(jac, e, rcond=None)[0]
            q = np.array([np.clip(q[0], pan_lo, pan_hi), np.clip(q[1], tilt_lo, tilt_hi)])
        e = off(q)
        error = float(math.atan(float(np.hypot(*e)))) if np.isfinite(e).all() else math.pi
        return float(q[0]), float(q[1]), error


def build(services: Any, config: Mapping[str, Any]) -> Perception:
    # One BLAS thread: perception's matrix work is many small products, and on this 2-core machine
    # BLAS's own threads made a frame 2.3x slower (104 vs 242 ms, benchmarks/perception_latency.py).
    # The limit holds for the process (the executive's), as long as the object lives.
    perception = Perception(services.knowledge, services)
    perception.blas_limit = threadpool_limits(limits=1, user_api="blas")
    return perception
