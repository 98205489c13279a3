"""End to end on simulated frames: the table, objects learned and recognised, debris found.

The simulator (``hardware.sim``) renders the sensor head's frames; its
ground truth is the answer key. Perception itself never sees the truth.
"""

import math

import numpy as np
import pytest

from hardware.sim import catalogue
from hardware.sim.scene import Scene
from hardware.sim.world import World

from perception.database import Database
from perception.debris import TableModel
from perception.frame import Frame
from perception.learning import learn_object
from perception.objects import extract_objects
from perception.recognition import Matching
from perception.scene import Models, perceive
from perception.table import detect_table
from perception.texture import Codebook

KNOWN = ("blue_block", "yellow_cup", "cola_can")


def _world(items, table="grey_table", location=1, seed=0, spills=()):
    spec = catalogue.item(table, catalogue.TableKind)
    scene = Scene(name="test", location=location, seed=seed)
    scene.add_table(table, (2.0, 0.0, 0.0))
    scene.base = (2.0 - spec.size[0] / 2 - 0.5, 0.0, 0.0)
    scene.joints = {"head_tilt_joint": 0.45}
    names = [scene.place(item, at, yaw) for item, at, yaw in items]
    for kind, at, radius in spills:
        scene.spill(kind, at, radius=radius, seed=7)
    return World(scene, seed=seed), names


def _frame(world):
    sensor = world.camera.capture()
    return sensor, Frame.of(sensor)


@pytest.fixture(scope="module")
def database(tmp_path_factory):
    db = Database(tmp_path_factory.mktemp("sim") / "perception.db")
    world, _ = _world([("crumpled_paper", (-0.2, 0.1), 0.0), ("tuna_can", (-0.1, -0.15), 0.0),
                       ("sock", (0.0, 0.15), 0.5)])
    gray = _frame(world)[1].color.mean(axis=2).astype(np.uint8)
    db.set_codebook(Codebook.learn(db.feature_config.sift.compute(gray, np.ones(gray.shape, bool)),
                                   size=64, seed=0))
    for name in KNOWN:
        world, (obj,) = _world([(name, (-0.2, 0.0), 0.0)])
        frames = []
        for yaw in np.linspace(0, 2 * np.pi, 4, endpoint=False):
            world.move_object(obj, (-0.2, 0.0), float(yaw))
            frames.append(_frame(world)[1])
        report = learn_object(db, name, frames)
        assert report.skipped == 0
    yield db
    db.close()


def test_rht_and_ransac_find_the_simulated_table():
    world, _ = _world([("cola_can", (-0.1, 0.0), 0.0)])
    _, frame = _frame(world)
    for method in ("rht", "ransac"):
        table = detect_table(frame.cloud, method)
        height = (table.plane.offset - table.plane.normal[0] * 2.0) / table.plane.normal[2]
        assert abs(height - 0.72) < 0.005, method
        assert np.degrees(table.plane.tilt((0, 0, 1))) < 0.5, method


def test_known_objects_are_recognised_under_another_light(database):
    # Learned at location 1, seen at location 4 (daylight tubes), turned and moved.
    items = [("cola_can", (-0.25, 0.15), 1.0), ("blue_block", (-0.25, -0.12), 0.4),
             ("yellow_cup", (-0.05, 0.02), 2.0), ("paper_cup", (0.05, -0.2), 0.0)]
    world, names = _world(items, location=4, seed=3)
    sensor, frame = _frame(world)
    scene = perceive(frame, Models.load(database, None, Matching()))
    labels = world.ground_truth().labels(sensor)
    seen = {}
    for s in scene.objects:
        ids, counts = np.unique(labels.tof[s.object.tof_mask], return_counts=True)
        truth = labels.entities[int(ids[np.argmax(counts)])].name
        seen[truth] = s.recognition
    assert set(seen) == set(names)
    for name in KNOWN:
        assert seen[name].best == name, (name, seen[name].ranking)
    # The rubbish cup is less like its best match than any known object is like its own.
    assert seen["paper_cup"].verdict < min(seen[n].verdict for n in KNOWN)


def test_debris_spill_is_found_on_a_learned_table():
    tidy, _ = _world([("cola_can", (0.0, 0.2), 0.0)], table="oak_table")
    _, clean = _frame(tidy)
    table = detect_table(clean.cloud)
    objects = extract_objects(clean.cloud, table, clean.registration, nir=clean.nir)
    model = TableModel.learn_from(clean.cloud, table, clean.registration, clean.color, clean.nir,
                                  clean.integration_time, objects)
    messy, _ = _world([("cola_can", (0.0, 0.2), 0.0)], table="oak_table", seed=1,
                      spills=[("coffee_grains", (-0.2, -0.1), 0.04)])
    sensor, frame = _frame(messy)
    table = detect_table(frame.cloud)
    objects = extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
    regions = model.detect(frame.cloud, table, frame.registration, frame.color, frame.nir,
                           frame.integration_time, objects)
    (name, (u0, v0, u1, v1)), = messy.ground_truth().debris_boxes(sensor, "color")
    best = max(regions, key=lambda r: _iou(r.color_box, (u0, v0, u1 + 1, v1 + 1)))
    assert _iou(best.color_box, (u0, v0, u1 + 1, v1 + 1)) > 0.5
    # Its table-frame box holds the spill's centre (the vacuum's target), 2 m down the room.
    x0, y0, x1, y1 = best.table_box
    corners = table.to_world(np.array([[x0, y0, 0.0], [x1, y1, 0.0]]))
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    assert lo[0] < 1.8 < hi[0] and lo[1] < -0.1 < hi[1]
    assert len(regions) <= 2


def _iou(a, b):
    ix = max(0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)


@pytest.mark.parametrize("yaw", [0.0, -0.5, 0.8])
def test_a_cube_is_found_where_it_stands_and_as_it_is_turned(yaw):
    """A 6 cm cube's centre (within 8 mm) and heading (within 5 deg, modulo its quarter turn) come out
    right although its visible points lean towards the camera and the TOF's mixed pixels float behind
    its far edge (from all its points the centre was up to 18 mm off)."""
    world, (name,) = _world([("blue_block", (-0.30, -0.05), yaw)])
    sensor, frame = _frame(world)
    table = detect_table(frame.cloud)
    (cube,) = extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
    truth = next(o for o in world.ground_truth().objects if o.name == name).pose
    centre = table.to_table(truth[:3, 3][None])[0, :2]
    assert np.hypot(*(cube.position - centre)) < 0.008, (cube.position, centre)
    turn = np.degrees(cube.yaw - yaw) % 90.0
    assert min(turn, 90.0 - turn) < 5.0, np.degrees(cube.yaw)


@pytest.mark.parametrize("tilt", [0.35, 0.6])
def test_a_can_behind_a_tall_cup_of_its_height_is_an_object_of_its_own(tilt):
    """A can 27 cm straight behind a cup as tall as it lies in the cup's shadow, yet is two objects:
    the shadow rule that joins a cup's far inner wall to its near wall reaches less than the cup's
    width behind it (without that limit the two came out as one in a tidy scene's views, and the
    robot learned one object between them)."""
    world, names = _world([("red_cup_tall", (-0.373, -0.150), -0.66), ("soda_can", (-0.100, -0.191), -0.14)])
    world.joints.set_positions({"head_tilt_joint": tilt})
    _, frame = _frame(world)
    table = detect_table(frame.cloud)
    found = extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
    truth = {o.name: table.to_table(o.pose[:3, 3][None])[0, :2] for o in world.ground_truth().objects}
    assert len(found) == 2, [o.position for o in found]
    for obj, name in zip(found, names):         # nearest first: the cup, then the can
        assert np.hypot(*(obj.position - truth[name])) < 0.015, (name, obj.position, truth[name])


def test_a_mug_faces_its_handle_and_a_can_or_carton_never_shows_one():
    """Turned round in 30 deg steps, a mug shows its handle (2.8 cm out, two TOF pixels) in at least
    half the views, and every view that shows one faces it within 10 deg over a whole turn; a can's and
    a carton's corners, and the mixed pixels behind them, are never taken for a handle."""
    errors = []
    for yaw in np.radians(np.arange(0, 360, 30)):
        world, (name,) = _world([("mug_white", (-0.1, 0.2), float(yaw))])
        sensor, frame = _frame(world)
        table = detect_table(frame.cloud)
        truth = next(o for o in world.ground_truth().objects if o.name == name).pose
        axis = table.to_table(np.vstack([truth[:3, 3], truth[:3, 3] + truth[:3, 0]]))
        mug = max(extract_objects(frame.cloud, table, frame.registration, nir=frame.nir),
                  key=lambda o: len(o.points))     # a fragment of its far wall may come apart
        facing = math.atan2(*(axis[1, :2] - axis[0, :2])[::-1])
        if mug.yaw_period == pytest.approx(2 * math.pi):
            errors.append(abs((mug.yaw - facing + math.pi) % (2 * math.pi) - math.pi))
    assert len(errors) >= 6 and max(errors) < math.radians(10), np.degrees(errors)
    for item in ("cola_can", "juice_carton"):
        for yaw in (0.0, 0.5, 1.0):
            world, _ = _world([(item, (-0.1, 0.2), yaw)])
            sensor, frame = _frame(world)
            table = detect_table(frame.cloud)
            periods = [o.yaw_period for o in extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)]
            assert 2 * math.pi not in periods, (item, yaw)


def test_the_table_seen_through_a_mugs_handle_is_not_part_of_the_mug():
    """Filling an object's enclosed holes takes in a plate's floor; through a mug's handle the camera
    sees the table far behind, and those pixels stretched the mug's footprint to 58 cm in 3 of 12 yaws
    (it was then 'in the way' of every spill, with no free spot big enough to set it aside)."""
    for yaw in np.radians(np.arange(0, 360, 30)):
        world, _ = _world([("pink_mug", (0.25, 0.09), float(yaw))])
        _, frame = _frame(world)
        table = detect_table(frame.cloud)
        (mug,) = extract_objects(frame.cloud, table, frame.registration, nir=frame.nir)
        assert mug.size[0] < 0.12, (np.degrees(yaw), mug.size)       # body 8 cm, handle 2.8 cm out
